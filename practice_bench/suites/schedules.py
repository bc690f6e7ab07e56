"""The paper's schedules, the one place its numbers are written, and the pieces of a schedule
every shipped suite starts from (features observations, the corridor's entry, the practice
rewards' scale).
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from practice_bench.games.registry import get_game
from practice_bench.schedule import Budget, EnvConfig, Schedule

from .model import GameEntry, SuiteError

SCHEDULED = ("corridor", "pong", "pacman")  # the games paper_schedule knows


# Our choice of run lengths (the paper's text does not say): Pong matches run to 21 points,
# PacMan's end within 200 steps, so PacMan gets more of them for a comparable number of steps.
PONG_MATCHES, PACMAN_MATCHES = 2_000, 10_000


def paper_schedule(game: str, matches: int | None = None) -> Schedule:
    """The paper's schedule for ``game``: corridor, pong or pacman.

    * Corridor: the match env and the practice env are the same world (practice without
      extrinsic reward), 3 practice episodes before every match, 200 matches (the paper's figure).
    * Pong (pixels, as the paper): "The agent practices in this modified practice environment
      for 3000 time steps after every match" — 3,000 steps of the wall env after each match.
    * PacMan (pixels): "Each practice episode lasts 100 time steps, and there are 3 practice
      episodes after every match" — the ghost-free maze, 3 episodes of 100 steps; matches end at
      200 steps, on being caught or on clearing the maze.

    The paper does not give the Atari runs' number of matches; ``matches`` defaults to
    PONG_MATCHES and PACMAN_MATCHES (ours). With A2C the budgets hold per env copy.
    """
    spec = get_game(game)
    if spec.name == "corridor":
        return Schedule(
            match_env=EnvConfig("corridor", {"variant": "match"}),
            practice_env=EnvConfig("corridor", {"variant": "practice"}),
            matches=200 if matches is None else matches,
            practice_before=Budget(3, "episodes"),
        )
    if spec.name == "pong":
        return Schedule(
            match_env=EnvConfig("pong", {"variant": "match", "obs_type": "pixels"}),
            practice_env=EnvConfig("pong", {"variant": "practice", "obs_type": "pixels"}),
            matches=PONG_MATCHES if matches is None else matches,
            practice_after=Budget(3000, "steps"),
        )
    if spec.name == "pacman":
        return Schedule(
            match_env=EnvConfig("pacman", {"variant": "match", "obs_type": "pixels"}),
            practice_env=EnvConfig("pacman", {"variant": "practice", "obs_type": "pixels"}),
            matches=PACMAN_MATCHES if matches is None else matches,
            practice_after=Budget(3, "episodes"),
        )
    raise SuiteError(f"no paper schedule for {spec.env_id!r}; schedules exist for: {SCHEDULED}")


def _corridor(matches: int) -> GameEntry:
    """The paper's corridor schedule (3 practice episodes before every match), REINFORCE."""
    return GameEntry(paper_schedule("corridor", matches), learner="reinforce")


# The practice rewards of meta_gradient and of its untrained twin random_reward come from a tanh
# network, in [-1, 1] a step; scaled by 0.01 they sit on the scale of the (clipped, and in PacMan
# scaled) match rewards, so a practice update pushes no harder than a match update. Unscaled, the
# quick suite v4's PacMan practice collapsed every seed to the random player's level
# (docs/study/log/2026-12-21-quick-v5.md). The repro study chose 0.01 on Pong's tuning seeds
# 100-109.
PRACTICE_REWARD_SCALE = 0.01


SCALED_PRACTICE_REWARDS: Mapping[str, Mapping[str, Any]] = MappingProxyType(
    {
        "meta_gradient": {"reward_scale": PRACTICE_REWARD_SCALE},
        "random_reward": {"reward_scale": PRACTICE_REWARD_SCALE},
    }
)


def _features(schedule: Schedule, obs_type: str = "features", **budgets: Any) -> Schedule:
    """``schedule`` on features observations (or another ``obs_type`` of its game's: PacMan's
    "directions"), with some budgets changed."""
    return schedule.replace(
        match_env=EnvConfig(
            schedule.match_env.game, {**schedule.match_env.kwargs, "obs_type": obs_type}
        ),
        practice_env=EnvConfig(
            schedule.practice_env.game, {**schedule.practice_env.kwargs, "obs_type": obs_type}
        ),
        **budgets,
    )
