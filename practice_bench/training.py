"""The practice-match loop: one run of a schedule, a learner and a practice method, under a seed.

``run(config)`` yields one :class:`MatchRecord` per match, in order. The loop is short::

    for block in range(blocks):
        practice period before the match    (schedule.practice_before)
        the match: one episode of the match env, the learner updates on its extrinsic reward
        practice period after the match     (schedule.practice_after)

A learner plays one or more env copies at once (REINFORCE one, A2C ``num_envs``): in a block every
copy plays its own practice budgets and one match, so a block holds as many matches as copies
(fewer in the last block when ``schedule.matches`` is not a multiple), numbered copy by copy.

A practice period is played in the practice env and learned from through the method; it is
skipped for a method that does not practise (match_only). With
``schedule.practice_as_extra_matches`` it is played in the match env as extra matches instead, for
the same budget. A method that plays extra matches (extra_matches, the paper's Question 4) spends
the same env steps on matches: a budget in episodes counts as that many practice episodes of the
practice env's full length (its max_cycles).

Same seed, same records (wall time aside): torch runs on one thread (or on
``PRACTICE_BENCH_TORCH_THREADS``, practice_bench.threads), and every source of randomness
(network initialisation, the two envs, action sampling in matches and in practice) gets its own
generator derived from the run's seed, so methods on the same seed start from the same policy and
play the same first match.
"""

from __future__ import annotations

import math
import numbers
import time
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, fields
from typing import Annotated, Any

import numpy as np
import torch
from annotated_types import Ge

from practice_bench.agents.budget import Budget
from practice_bench.agents.integrity import Integrity
from practice_bench.agents.learner_interface import Checks, LearnerView, TamperError
from practice_bench.agents.learners import LEARNERS, default_learner, get_learner
from practice_bench.agents.methods.registry import get_method, make_options, options_to_dict
from practice_bench.agents.rollout import Played
from practice_bench.agents.settings import check_value
from practice_bench.match_replay import ActionLog, practice_replayed
from practice_bench.schedule import Schedule
from practice_bench.threads import set_torch_threads

ONE_MATCH = Budget(1, "episodes")


@dataclass(frozen=True)
class RunConfig:
    """Everything a run depends on; ``to_dict`` is what results record as config.json.

    ``learner`` is a registered learner ("reinforce", "a2c"), None for the game's default
    (corridor: reinforce; pong, pacman: a2c); ``learner_options`` changes its settings by name.
    A learner's settings object (``ReinforceConfig(...)``) stands for its name and settings.
    """

    schedule: Schedule
    method: str  # a registered practice method
    seed: int
    method_options: Mapping[str, Any] = field(default_factory=dict)
    learner: str | Any | None = None
    learner_options: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        get_method(self.method)  # raises, naming the known methods
        for spec in LEARNERS.values():  # a settings object stands for its learner and settings
            if isinstance(self.learner, spec.config):
                object.__setattr__(self, "learner_options", spec.config_to_dict(self.learner))
                object.__setattr__(self, "learner", spec.name)
        check_value("seed", self.seed, Annotated[int, Ge(0)])
        if not isinstance(self.learner_options, Mapping):
            raise ValueError(f"learner_options must be a mapping, not {self.learner_options!r}")
        self.learner_config()  # raises, naming the unknown or bad settings
        self.resolved_method_options()  # raises likewise

    @property
    def learner_name(self) -> str:
        if self.learner is None:
            return default_learner(self.schedule.match_env.game)
        return get_learner(self.learner).name  # raises, naming the known learners

    def learner_config(self) -> Any:
        """The learner's settings, every one filled in."""
        return get_learner(self.learner_name).make_config(self.learner_options)

    def resolved_method_options(self) -> Any:
        """The method's options as the run uses them (defaults of this learner and game in)."""
        return make_options(
            get_method(self.method),
            self.method_options,
            self.learner_name,
            self.schedule.match_env.game,
        )

    def to_dict(self) -> dict[str, Any]:
        spec = get_learner(self.learner_name)
        return {
            "schedule": self.schedule.to_dict(),
            "method": self.method,
            "method_options": options_to_dict(self.resolved_method_options()),
            "seed": self.seed,
            "learner": spec.name,
            "learner_options": spec.config_to_dict(self.learner_config()),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RunConfig:
        return cls(
            schedule=Schedule.from_dict(data["schedule"]),
            method=data["method"],
            seed=data["seed"],
            method_options=dict(data.get("method_options", {})),
            learner=data.get("learner"),
            learner_options=dict(data.get("learner_options", {})),
        )


@dataclass(frozen=True)
class MatchRecord:
    """What one match of a run produced (one row of the run's metrics)."""

    match: int  # 0-based match index (copy by copy within a block)
    match_return: float  # the match's summed extrinsic reward (the game's score, not clipped)
    match_length: int  # the match's steps
    match_env_steps: int  # = match_length: steps in the match env for the match itself
    practice_env_steps: int  # steps this match's env copy spent in its block's practice periods
    extra_matches: int  # extra match episodes that copy played in place of practice (Q4)
    env_steps: int  # cumulative steps of every kind, through this record
    practice_reward_mean: float  # over the block's practice steps (all copies); NaN without
    practice_reward_std: float
    practice_reward_min: float
    practice_reward_max: float
    wall_time: float  # seconds for the block, shared equally by its matches
    block: int  # the block the match was played in (its matches were played at the same time)
    # What the method measured in the block (PracticeMethod.diagnostics), the same for each of
    # its matches; the metrics hold each as a column "diag_<name>".
    diagnostics: Mapping[str, float] = field(default_factory=dict)

    def row(self) -> dict[str, Any]:
        """The record as one row of the metrics: its fields, and its diagnostics as ``diag_``
        columns."""
        row = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "diagnostics"}
        row.update({f"{DIAGNOSTIC_PREFIX}{name}": float(v) for name, v in self.diagnostics.items()})
        return row


DIAGNOSTIC_PREFIX = "diag_"


def run_seeds(seed: int) -> dict[str, int]:
    """The seed of every source of a run's randomness, derived from the run's seed (the
    leaderboard's replay seeds its envs with the same)."""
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

    ``run`` drives a session through the schedule; the corridor's reward-map experiment pauses
    its learner and keeps playing blocks (notebooks/study/tools/corridor_reward_maps.py).
    """

    def __init__(
        self,
        config: RunConfig,
        checks: Checks = "versions",
        actions: ActionLog | None = None,
        integrity: Integrity | None = None,
    ) -> None:
        set_torch_threads()
        self.config = config
        self.schedule = schedule = config.schedule
        seeds = run_seeds(config.seed)
        spec = get_learner(config.learner_name)
        learner_config = config.learner_config()
        self.match_env = spec.make_env(
            schedule.match_env.game, schedule.match_env.kwargs, learner_config
        )
        self.practice_env = spec.make_env(
            schedule.practice_env.game, schedule.practice_env.kwargs, learner_config
        )
        match_space, practice_space = (
            self.match_env.observation_space,
            self.practice_env.observation_space,
        )
        if (match_space.shape, match_space.dtype) != (practice_space.shape, practice_space.dtype):
            self.close()
            raise ValueError(
                f"the match env's observations {match_space} and the practice env's "
                f"{practice_space} differ; one learner cannot see both"
            )
        torch.manual_seed(seeds["learner_init"])
        self.learner = spec.build(self.match_env, learner_config)
        torch.manual_seed(seeds["method_init"])
        method_class = get_method(config.method)
        self.learner.checks = checks  # PolicyGuard: how a hook that changes the policy is caught
        self.learner.integrity = integrity
        self.method = method_class(
            LearnerView(self.learner, schedule.practice_env.game),
            config.resolved_method_options(),
        )
        problem = integrity.problem() if integrity is not None else None
        if problem is not None:
            self.close()
            raise TamperError(f"{config.method}: tampered when it was built: it {problem}")
        if actions is not None:  # for the leaderboard's replay (practice_bench/match_replay.py)
            self.match_env = actions.wrap("match", self.match_env)
            if practice_replayed(
                schedule, method_class.practises, method_class.plays_extra_matches
            ):
                self.practice_env = actions.wrap("practice", self.practice_env)
        self.rngs = {  # match and practice draw their actions from generators of their own
            "match": np.random.default_rng(seeds["match_acts"]),
            "practice": np.random.default_rng(seeds["practice_acts"]),
        }
        self._env_seeds = {"match": seeds["match_env"], "practice": seeds["practice_env"]}
        self.copies = int(self.learner.copies)
        self.blocks = math.ceil(schedule.matches / self.copies)
        self.env_steps = 0

    def play(self, where: str, budget: Budget, copies: int) -> Played:
        """Play ``budget`` in ``copies`` copies of the "match" or "practice" env (each env is
        seeded on first use)."""
        env = self.practice_env if where == "practice" else self.match_env
        return self.learner.play(
            env,
            budget,
            where == "practice",
            self.method,
            self.rngs[where],
            seed=self._env_seeds.pop(where, None),
            copies=copies,
        )

    def practise(self, budget: Budget, copies: int) -> tuple[Played, bool]:
        """A practice period: what was played, and whether it was extra matches."""
        if budget.amount == 0:
            return Played.nothing(copies), False
        if self.method.plays_extra_matches:
            return self.play("match", self._in_steps(budget), copies), True
        if self.schedule.practice_as_extra_matches:
            return self.play("match", budget, copies), True
        if not self.method.practises:
            return Played.nothing(copies), False
        return self.play("practice", budget, copies), False

    def _in_steps(self, budget: Budget) -> Budget:
        """The env steps a practice budget takes: an episode counts as the practice env's episode
        length limit (max_cycles; PacMan's practice episodes last 100 steps, Pong's 3,000)."""
        if budget.unit == "steps":
            return budget
        return Budget(budget.steps(self.schedule.practice_env.episode_steps), "steps")

    def play_block(self, block: int) -> list[MatchRecord]:
        """Practice before, the match, practice after, in every copy; the block's records."""
        start = time.perf_counter()
        # Blocks past the schedule's (the reward maps' paused phase) are full blocks.
        left = self.schedule.matches - block * self.copies
        copies = self.copies if left <= 0 else min(self.copies, left)
        self.learner.progress = min(block / self.blocks, 1.0)
        before, extra_before = self.practise(self.schedule.practice_before, copies)
        match = self.play("match", ONE_MATCH, copies)
        after, extra_after = self.practise(self.schedule.practice_after, copies)
        rewards = before.practice_rewards + after.practice_rewards
        stats = _summary(torch.cat(rewards) if rewards else torch.zeros(0))
        wall_time = (time.perf_counter() - start) / copies
        diagnostics = self._diagnostics()
        problem = self.learner.integrity.problem() if self.learner.integrity else None
        if problem is not None:  # all of it, once a block (hooks read it a part at a time)
            raise TamperError(f"{self.config.method}: tampered in block {block}: it {problem}")
        records = []
        for copy in range(copies):
            practice_steps = before.steps_of(copy) + after.steps_of(copy)
            length = match.episode_lengths[copy][0]
            self.env_steps += length + practice_steps
            extra = before.episodes_of(copy) * extra_before + after.episodes_of(copy) * extra_after
            records.append(
                MatchRecord(
                    match=block * self.copies + copy,
                    match_return=match.episode_returns[copy][0],
                    match_length=length,
                    match_env_steps=length,
                    practice_env_steps=practice_steps,
                    extra_matches=extra,
                    env_steps=self.env_steps,
                    practice_reward_mean=stats[0],
                    practice_reward_std=stats[1],
                    practice_reward_min=stats[2],
                    practice_reward_max=stats[3],
                    wall_time=wall_time,
                    block=block,
                    diagnostics=diagnostics,
                )
            )
        return records

    def _diagnostics(self) -> dict[str, float]:
        """The method's diagnostics of the block, checked: names of letters, digits and
        underscores, float values (a hook that changes the policy fails the run, as any)."""
        reported = self.learner.call_hook(self.method, "diagnostics")
        if not isinstance(reported, Mapping):
            raise TypeError(
                f"{type(self.method).__name__}.diagnostics() returned {type(reported).__name__}; "
                "it must return a mapping of names to floats"
            )
        checked = {}
        for name, value in reported.items():
            if not (isinstance(name, str) and name.isidentifier()):
                raise ValueError(
                    f"{type(self.method).__name__}.diagnostics() named a value {name!r}; names "
                    "are identifiers (letters, digits, underscores)"
                )
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise TypeError(
                    f"{type(self.method).__name__}.diagnostics()[{name!r}] is {value!r}; "
                    "values are floats (NaN where nothing was measured)"
                )
            checked[name] = float(value)
        return checked

    def close(self) -> None:
        self.match_env.close()
        self.practice_env.close()


def run(
    config: RunConfig,
    checks: Checks = "versions",
    actions: ActionLog | None = None,
    integrity: Integrity | None = None,
) -> Iterator[MatchRecord]:
    """Run ``config``'s schedule with its learner and method; yield one record per match.

    ``checks`` is how hooks that change the policy are caught
    (agents.learner_interface.PolicyGuard): "versions" (free) or "checksum" (the
    leaderboard's). With ``actions``, every action the learner takes in the match env (and,
    where replays need it, the practice env) is recorded there, for the leaderboard's replay
    (practice_bench/match_replay.py); with ``integrity``, what no method may change is checked
    around every hook (agents/integrity.py).
    """
    session = Session(config, checks, actions, integrity)
    try:
        for block in range(session.blocks):
            yield from session.play_block(block)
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
