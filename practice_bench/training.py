"""The practice-match loop: one run of a schedule, a learner and a practice method, under a seed.

``run(config)`` yields one :class:`MatchRecord` per match, in order. The loop itself is short::

    for match in range(schedule.matches):
        practice period before the match    (schedule.practice_before)
        the match: one episode of the match env, the learner updates on its extrinsic reward
        practice period after the match     (schedule.practice_after)

A practice period is played in the practice env and learned from through the method; it is
skipped for a method that does not practise (match_only); with
``schedule.practice_as_extra_matches`` it is played in the match env as extra matches instead.

Same seed, same records (wall time aside): torch runs on one thread, and every source of
randomness (network initialisation, the two envs, action sampling in matches and in practice)
gets its own generator derived from the run's seed, so methods on the same seed start from the
same policy and play the same first match.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch

from practice_bench.agents.methods import get_method, make_options, options_to_dict
from practice_bench.agents.reinforce import Played, Reinforce, ReinforceConfig
from practice_bench.games import learner_env
from practice_bench.schedule import Budget, Schedule

ONE_MATCH = Budget(1, "episodes")


@dataclass(frozen=True)
class RunConfig:
    """Everything a run depends on; ``to_dict`` is what results record as config.json."""

    schedule: Schedule
    method: str  # a registered practice method
    seed: int
    method_options: Mapping[str, Any] = field(default_factory=dict)
    learner: ReinforceConfig = field(default_factory=ReinforceConfig)

    def __post_init__(self) -> None:
        method = get_method(self.method)  # raises, naming the known methods
        make_options(method, self.method_options)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed={self.seed!r} is not allowed; it must be an integer >= 0")

    def to_dict(self) -> dict[str, Any]:
        return {
            "schedule": self.schedule.to_dict(),
            "method": self.method,
            "method_options": options_to_dict(
                make_options(get_method(self.method), self.method_options)
            ),
            "seed": self.seed,
            "learner": {"name": "reinforce", **dataclasses.asdict(self.learner)},
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RunConfig:
        learner = dict(data["learner"])
        learner.pop("name", None)
        for key in ("hidden_sizes", "adam_betas"):
            if key in learner:
                learner[key] = tuple(learner[key])
        return cls(
            schedule=Schedule.from_dict(data["schedule"]),
            method=data["method"],
            seed=data["seed"],
            method_options=dict(data.get("method_options", {})),
            learner=ReinforceConfig(**learner),
        )


@dataclass(frozen=True)
class MatchRecord:
    """What one match of a run produced (one row of the run's metrics)."""

    match: int  # 0-based match index
    match_return: float  # the match's summed extrinsic reward
    match_length: int  # the match's steps
    match_env_steps: int  # = match_length: steps in the match env for the match itself
    practice_env_steps: int  # steps spent in this match's practice periods (or extra matches)
    extra_matches: int  # extra match episodes played in place of practice (Question 4)
    env_steps: int  # cumulative steps of every kind, through the end of this match's block
    practice_reward_mean: float  # over this block's practice steps; NaN without practice
    practice_reward_std: float
    practice_reward_min: float
    practice_reward_max: float
    wall_time: float  # seconds for this match's block


def _seeds(seed: int) -> dict[str, int]:
    names = (
        "learner_init",
        "method_init",
        "match_env",
        "practice_env",
        "match_acts",
        "practice_acts",
    )
    children = np.random.SeedSequence(seed).spawn(len(names))
    return {
        name: int(child.generate_state(1)[0]) for name, child in zip(names, children, strict=True)
    }


class Session:
    """A run in progress: its two envs, the learner and the method, played block by block.

    ``run`` drives a session through the schedule; the reward-map procedure pauses its learner
    and keeps playing blocks (practice_bench/reward_maps.py).
    """

    def __init__(self, config: RunConfig) -> None:
        torch.set_num_threads(1)
        self.config = config
        self.schedule = schedule = config.schedule
        seeds = _seeds(config.seed)
        self.match_env = learner_env(schedule.match_env.game, **schedule.match_env.kwargs)
        self.practice_env = learner_env(schedule.practice_env.game, **schedule.practice_env.kwargs)
        space = self.match_env.observation_space
        torch.manual_seed(seeds["learner_init"])
        self.learner = Reinforce(
            int(np.prod(space.shape)),
            int(self.match_env.action_space.n),
            config.learner,
            (space.low, space.high),
        )
        torch.manual_seed(seeds["method_init"])
        method_class = get_method(config.method)
        self.method = method_class(self.learner, make_options(method_class, config.method_options))
        self.rngs = {  # match and practice draw their actions from generators of their own
            "match": np.random.default_rng(seeds["match_acts"]),
            "practice": np.random.default_rng(seeds["practice_acts"]),
        }
        self._env_seeds = {"match": seeds["match_env"], "practice": seeds["practice_env"]}
        self.env_steps = 0

    def play(self, where: str, budget: Budget) -> Played:
        """Play ``budget`` in the "match" or "practice" env (each env is seeded on first use)."""
        env = self.practice_env if where == "practice" else self.match_env
        return self.learner.play(
            env,
            budget,
            where == "practice",
            self.method,
            self.rngs[where],
            seed=self._env_seeds.pop(where, None),
        )

    def practise(self, budget: Budget) -> tuple[Played, int]:
        """A practice period: what was played, and how many of its episodes were extra matches."""
        if budget.amount == 0:
            return Played([], []), 0
        if self.schedule.practice_as_extra_matches:
            extra = self.play("match", budget)
            return extra, len(extra.episodes)
        if not self.method.practises:
            return Played([], []), 0
        return self.play("practice", budget), 0

    def play_block(self, match_index: int) -> MatchRecord:
        """Practice before, the match, practice after; the match's record."""
        start = time.perf_counter()
        before, extra_before = self.practise(self.schedule.practice_before)
        match = self.play("match", ONE_MATCH).episodes[0]
        after, extra_after = self.practise(self.schedule.practice_after)
        practice_steps = before.steps + after.steps
        self.env_steps += match.steps + practice_steps
        rewards = before.practice_rewards + after.practice_rewards
        stats = _summary(torch.cat(rewards) if rewards else torch.zeros(0))
        return MatchRecord(
            match=match_index,
            match_return=match.episode_returns[0],
            match_length=match.steps,
            match_env_steps=match.steps,
            practice_env_steps=practice_steps,
            extra_matches=extra_before + extra_after,
            env_steps=self.env_steps,
            practice_reward_mean=stats[0],
            practice_reward_std=stats[1],
            practice_reward_min=stats[2],
            practice_reward_max=stats[3],
            wall_time=time.perf_counter() - start,
        )

    def close(self) -> None:
        self.match_env.close()
        self.practice_env.close()


def run(config: RunConfig) -> Iterator[MatchRecord]:
    """Run ``config``'s schedule with REINFORCE and its method; yield one record per match."""
    session = Session(config)
    try:
        for match_index in range(config.schedule.matches):
            yield session.play_block(match_index)
    finally:
        session.close()


def _summary(rewards: torch.Tensor) -> tuple[float, float, float, float]:
    if rewards.numel() == 0:
        return (float("nan"),) * 4
    values = rewards.double()
    return (
        values.mean().item(),
        values.std(unbiased=False).item(),
        values.min().item(),
        values.max().item(),
    )
