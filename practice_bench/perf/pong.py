"""Pong speed: pong_v1's decisions per second against ALE Pong-v5 and cooperative_pong_v6.

A *decision* is one action of the learning agent, with everything the env does until the learner
acts again (the CPU's move, ``frame_skip`` physics frames, the observation), resets included, all
under uniformly random actions. For ALE Pong-v5 it is one ``step`` (4 emulator frames, grayscale
210 x 160 observations, v5's default sticky actions). For the two-agent AEC cooperative_pong_v6 it
is one *cycle*: paddle_0's step plus paddle_1's random step, after which its world moves once;
that is what a learner of one paddle sees through a learner view, and the same thing a pong_v1
decision is. All envs are measured unwrapped, in alternating rounds of one run, so that the
ratios hold even on a noisy machine.
"""

from __future__ import annotations

import time
import warnings
from typing import Any

import numpy as np

from . import Figure, at_least, benchmark
from .timing import interleaved_rates

ALE_ID = "ALE/Pong-v5"
PIXELS_OVER_ALE_TARGET = 3.0
PIXELS_OVER_COOP_TARGET = 10.0
FEATURES_TARGET = 30_000.0


class CyclesOfAEC:
    """A two-agent AEC env seen by its first agent as a Gymnasium-style env; the other agents
    play uniformly random actions. ``step`` is one cycle."""

    def __init__(self, aec: Any, seed: int = 0) -> None:
        self.aec = aec
        self.learner = aec.possible_agents[0]
        self.action_space = aec.action_space(self.learner)
        self._rng = np.random.default_rng(seed)

    def reset(self, seed: int | None = None) -> tuple[Any, dict[str, Any]]:
        self.aec.reset(seed=seed)
        return self.aec.observe(self.learner), {}

    def step(self, action: int) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        aec = self.aec
        aec.step(action)
        while aec.agents and aec.agent_selection != self.learner:
            other = aec.agent_selection
            done = aec.terminations[other] or aec.truncations[other]
            aec.step(None if done else int(self._rng.integers(aec.action_space(other).n)))
        if not aec.agents:
            return None, 0.0, True, False, {}
        learner = self.learner
        return (
            aec.observe(learner),
            float(aec.rewards[learner]),
            aec.terminations[learner],
            aec.truncations[learner],
            aec.infos[learner],
        )

    def close(self) -> None:
        self.aec.close()


def make_cooperative_pong() -> CyclesOfAEC:
    from pettingzoo.butterfly import cooperative_pong_v6

    return CyclesOfAEC(cooperative_pong_v6.raw_env())


def make_ale_pong() -> Any:
    import ale_py
    import gymnasium

    gymnasium.register_envs(ale_py)
    return gymnasium.make(ALE_ID, frameskip=4, obs_type="grayscale").unwrapped


def bare_pymunk_steps_per_second(seconds: float) -> float:
    """Physics frames per second of a fresh pong_v1 space with nothing around it: the floor."""
    from practice_bench.games.pong import PongConfig, PongGame
    from practice_bench.games.pong.constants import COURT_HEIGHT, COURT_WIDTH, DT

    config = PongConfig(
        variant="practice", opponent=None, obs_type="features", frame_skip=4, points_to_win=None
    )
    game = PongGame(config, np.random.default_rng(0))
    step, ball = game.space.step, game.ball
    frames = 0
    start = time.perf_counter()
    deadline = start + seconds
    now = start
    while now < deadline:
        # Put the ball back in play now and then: a ball gone for good would make it too easy.
        ball.position = (COURT_WIDTH / 2, COURT_HEIGHT / 2)
        ball.velocity = (90.0, 40.0)
        for _ in range(60):
            step(DT)
        frames += 60
        now = time.perf_counter()
    return frames / (now - start)


@benchmark("pong")
def pong_speed(seconds: float) -> list[Figure]:
    from practice_bench.games import learner_env

    makers: dict[str, Any] = {
        "pong_pixels": lambda: learner_env("pong", obs_type="pixels"),
        "pong_features": lambda: learner_env("pong", obs_type="features"),
    }
    notes: dict[str, str] = {}
    for name, make, needs in (
        ("ale_pong", make_ale_pong, "ale-py (pip install -e '.[compare]')"),
        ("coop_pong", make_cooperative_pong, "pettingzoo[butterfly] (pygame)"),
    ):
        try:
            make().close()
        except ImportError as error:
            notes[name] = f"not measured: needs {needs} ({error})"
        else:
            makers[name] = make
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # cooperative_pong warns on every reset without render_mode
        rates = interleaved_rates(makers, seconds)
    pixels = rates["pong_pixels"]
    features = rates["pong_features"]
    ale = rates.get("ale_pong")
    coop = rates.get("coop_pong")
    bare = bare_pymunk_steps_per_second(seconds / 2)
    unit = "steps/s"
    return [
        Figure("pong_pixels_steps_per_s", pixels, unit, note="learner_env, obs_type='pixels'"),
        at_least("pong_features_steps_per_s", features, FEATURES_TARGET, unit, "decisions/s"),
        Figure("ale_pong_steps_per_s", ale, unit, note=notes.get("ale_pong", ALE_ID)),
        Figure(
            "coop_pong_steps_per_s",
            coop,
            unit,
            note=notes.get("coop_pong", "cooperative_pong_v6 cycles"),
        ),
        at_least(
            "pong_pixels_over_ale",
            None if ale is None else pixels / ale,
            PIXELS_OVER_ALE_TARGET,
            "ratio",
            "x ALE Pong-v5",
        ),
        at_least(
            "pong_pixels_over_coop",
            None if coop is None else pixels / coop,
            PIXELS_OVER_COOP_TARGET,
            "ratio",
            "x cooperative_pong_v6",
        ),
        Figure("pong_bare_pymunk_steps_per_s", bare, unit, note="one pong_v1 space, no env"),
        Figure(
            "pong_features_decision_in_pymunk_steps",
            bare / features,
            "ratio",
            note="cost of one features decision in bare physics frames (4 per decision)",
        ),
    ]
