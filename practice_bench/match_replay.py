"""Trusted replay: every match of a run played again from its recorded actions, outside it.

A leaderboard runs a submission's method in the learner's own process, so that process can say
anything about its matches. What it cannot fake is the game: the run records every action its
learner took in the match env (and in the practice env where a practice period is counted in
episodes, whose lengths the actions decide), copy by copy (:class:`ActionLog`), and the driver,
in a process that never imports a submission, plays the schedule again in fresh envs seeded as
the run's were (:func:`replay_run`): the same blocks, the same practice periods and matches, the
same resets as the learner's own loop (A2C resets a copy the step its episode ends and at the
start of every period; REINFORCE at the start of every episode), with the recorded actions. The
replayed records must equal the run's in every match's return, length and env-step count, or the
run is tampered with (:class:`ReplayMismatch`). What the replay cannot tell is where the actions
came from: that the learner's policy chose them is what the checks around every hook guard
(agents/learner_interface.py), and what review is for.

Observations are never drawn (``LearnerEnv.advance``), so a replay costs the rules alone:
tens of thousands of steps a second, a few per cent of scoring a method that learns.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

WHERE = ("match", "practice")
COMPARED = (
    "match",
    "match_return",
    "match_length",
    "match_env_steps",
    "practice_env_steps",
    "extra_matches",
    "env_steps",
    "block",
)


class ReplayMismatch(ValueError):
    """A run whose records its recorded actions do not reproduce: the message says where."""


# --- in the run's process --------------------------------------------------------------------


class _Recorded:
    """A learner env whose every step's action is appended to ``log`` (other calls pass on)."""

    def __init__(self, env: Any, log: bytearray) -> None:
        self._env = env
        self._log = log

    def step(self, action: Any) -> Any:
        self._log.append(int(action))
        return self._env.step(action)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._env, name)


class ActionLog:
    """The actions a run's learner took, per env ("match", "practice") and env copy, as bytes
    (every game has fewer than 256 actions)."""

    def __init__(self) -> None:
        self.streams: dict[str, list[bytearray]] = {where: [] for where in WHERE}

    def record(self, where: str, env: Any) -> None:
        """Record every step of ``env`` (the learner's: A2C's EnvCopies or REINFORCE's env)."""
        from practice_bench.agents.env_copies import EnvCopies

        streams = self.streams[where]
        if isinstance(env, EnvCopies):
            for index, copy in enumerate(env.envs):
                streams.append(bytearray())
                env.envs[index] = _Recorded(copy, streams[-1])
            return
        raise TypeError(f"cannot record the actions of a {type(env).__name__}")

    def wrap(self, where: str, env: Any) -> Any:
        """``env`` with its actions recorded: the same object for EnvCopies (its copies are
        wrapped), a wrapper for a single learner env."""
        from practice_bench.agents.env_copies import EnvCopies

        if isinstance(env, EnvCopies):
            self.record(where, env)
            return env
        self.streams[where].append(bytearray())
        return _Recorded(env, self.streams[where][-1])

    def as_bytes(self) -> dict[str, list[bytes]]:
        return {
            where: [bytes(stream) for stream in streams] for where, streams in self.streams.items()
        }


def actions_frame(actions: Mapping[str, Sequence[bytes]]) -> Any:
    """Recorded actions as a table: a row per env copy (where, copy, actions as bytes)."""
    import pandas as pd

    rows = [
        {"where": where, "copy": copy, "actions": bytes(stream)}
        for where in WHERE
        for copy, stream in enumerate(actions.get(where, ()))
    ]
    return pd.DataFrame(rows, columns=["where", "copy", "actions"]).astype(
        {"where": "string", "copy": "int64"}
    )


def frame_actions(frame: Any) -> dict[str, list[bytes]]:
    """:func:`actions_frame`'s table as recorded actions again."""
    actions: dict[str, list[bytes]] = {where: [] for where in WHERE}
    for where in WHERE:
        rows = frame[frame["where"] == where].sort_values("copy")
        if list(rows["copy"]) != list(range(len(rows))):
            raise ReplayMismatch(f"the {where} env copies of the recorded actions are not 0..n-1")
        actions[where] = [bytes(stream) for stream in rows["actions"]]
    return actions


# --- what the driver knows of a run ---------------------------------------------------------


@dataclass(frozen=True)
class Play:
    """One call of a learner's ``play``: in which env, for what budget, counted how."""

    where: str  # "match" or "practice"
    amount: int
    unit: str  # "episodes" or "steps"
    extra: bool  # extra matches played in place of practice (counted in extra_matches)


def practice_replayed(schedule: Any, practises: bool, plays_extra_matches: bool) -> bool:
    """Whether the practice env's actions are replayed: where a practice period in it is counted
    in episodes (its steps then depend on the actions); a period of steps is its budget."""
    if plays_extra_matches or schedule.practice_as_extra_matches or not practises:
        return False
    return any(
        budget.amount and budget.unit == "episodes"
        for budget in (schedule.practice_before, schedule.practice_after)
    )


def _practice_play(
    budget: Any, schedule: Any, practises: bool, plays_extra_matches: bool
) -> Play | None:
    """What training.Session.practise plays for ``budget`` (None: nothing)."""
    if budget.amount == 0:
        return None
    if plays_extra_matches:
        return Play("match", budget.steps(schedule.practice_env.episode_steps), "steps", True)
    if schedule.practice_as_extra_matches:
        return Play("match", budget.amount, budget.unit, True)
    if not practises:
        return None
    return Play("practice", budget.amount, budget.unit, False)


class _Stream:
    """One env copy's replay: a fresh learner env, its recorded actions, a cursor."""

    def __init__(self, env: Any, actions: np.ndarray, seed: int | None, autoreset: bool) -> None:
        self.env = env
        self.actions = actions
        self.position = 0
        self.seed = seed  # the first reset's
        self.autoreset = autoreset
        self.n_actions = int(env.action_space.n)

    def play(self, play: Play, where: str) -> list[tuple[float, int]]:
        """Play ``play`` as the learner's loop does; each episode begun (return, length)."""
        self.env.reset(seed=self.seed)
        self.seed = None
        episodes: list[tuple[float, int]] = []
        left = play.amount
        running_return, running_length = 0.0, 0
        while True:
            if self.position >= len(self.actions):
                raise ReplayMismatch(
                    f"the {where} env's recorded actions end after {self.position:,} steps, "
                    "before the schedule's matches and practice did"
                )
            action = int(self.actions[self.position])
            if action >= self.n_actions:
                raise ReplayMismatch(
                    f"the {where} env's recorded action {self.position:,} is {action}, not one "
                    f"of the game's {self.n_actions}"
                )
            self.position += 1
            reward, terminated, truncated = self.env.advance(action)
            running_return += reward
            running_length += 1
            ended = terminated or truncated
            left -= 1 if play.unit == "steps" else int(ended)
            spent = left == 0
            if ended or spent:
                episodes.append((running_return, running_length))
                running_return, running_length = 0.0, 0
            if ended and (self.autoreset or not spent):
                self.env.reset()
            if spent:
                return episodes


def replay_run(
    config: Mapping[str, Any],
    practises: bool,
    plays_extra_matches: bool,
    streams: Mapping[str, Sequence[bytes]],
) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """The run's records as its recorded actions make them (COMPARED's fields), and what the
    replay did (steps, seconds). ``config`` is the run's RunConfig.to_dict(); ``practises`` and
    ``plays_extra_matches`` its method's flags. Raises ReplayMismatch where the actions do not
    make a run of the schedule."""
    from practice_bench.agents.learners import get_learner
    from practice_bench.games import learner_env
    from practice_bench.schedule import Schedule
    from practice_bench.training import run_seeds

    started = time.process_time()
    schedule = Schedule.from_dict(config["schedule"])
    spec = get_learner(config["learner"])
    learner_config = spec.make_config(config["learner_options"])
    copies = int(getattr(learner_config, "num_envs", 1))
    autoreset = spec.name == "a2c"  # EnvCopies resets a copy the step its episode ends
    seeds = run_seeds(int(config["seed"]))
    wanted = {
        "match": copies,
        "practice": copies if practice_replayed(schedule, practises, plays_extra_matches) else 0,
    }
    replays: dict[str, list[_Stream]] = {}
    for where in WHERE:
        recorded = list(streams.get(where, ()))
        if len(recorded) != wanted[where]:
            raise ReplayMismatch(
                f"the run recorded the actions of {len(recorded)} {where} env copies, not the "
                f"{wanted[where]} this schedule and learner play"
            )
        env_config = schedule.match_env if where == "match" else schedule.practice_env
        replays[where] = [
            _Stream(
                learner_env(env_config.game, **env_config.kwargs),
                np.frombuffer(actions, dtype=np.uint8),
                seeds[f"{where}_env"] + index if spec.name == "a2c" else seeds[f"{where}_env"],
                autoreset,
            )
            for index, actions in enumerate(recorded)
        ]
    before = _practice_play(schedule.practice_before, schedule, practises, plays_extra_matches)
    after = _practice_play(schedule.practice_after, schedule, practises, plays_extra_matches)
    records: list[dict[str, Any]] = []
    env_steps = steps = 0
    try:
        for block in range(math.ceil(schedule.matches / copies)):
            playing = min(copies, schedule.matches - block * copies)
            practice_steps, extra = [0] * playing, [0] * playing
            match: list[tuple[float, int]] = []
            for play in (before, Play("match", 1, "episodes", False), after):
                if play is None:
                    continue
                if play.where == "practice" and not replays["practice"]:
                    for copy in range(playing):  # a period of steps takes exactly its budget
                        practice_steps[copy] += play.amount
                    continue
                for copy in range(playing):
                    episodes = replays[play.where][copy].play(play, play.where)
                    steps += sum(length for _, length in episodes)
                    if play.where == "match" and not play.extra:
                        match.append(episodes[0])
                    else:
                        practice_steps[copy] += sum(length for _, length in episodes)
                        extra[copy] += len(episodes) if play.extra else 0
            for copy, (match_return, match_length) in enumerate(match):
                env_steps += match_length + practice_steps[copy]
                records.append(
                    {
                        "match": block * copies + copy,
                        "match_return": match_return,
                        "match_length": match_length,
                        "match_env_steps": match_length,
                        "practice_env_steps": practice_steps[copy],
                        "extra_matches": extra[copy],
                        "env_steps": env_steps,
                        "block": block,
                    }
                )
    finally:
        for streams_of in replays.values():
            for stream in streams_of:
                stream.env.close()
    for where, streams_of in replays.items():
        for index, stream in enumerate(streams_of):
            if stream.position != len(stream.actions):
                raise ReplayMismatch(
                    f"the {where} env copy {index} recorded {len(stream.actions):,} actions, but "
                    f"the schedule's matches and practice took {stream.position:,}"
                )
    return records, {"steps": steps, "seconds": round(time.process_time() - started, 3)}


def first_mismatch(
    claimed: Sequence[Mapping[str, Any]], replayed: Sequence[Mapping[str, Any]]
) -> str | None:
    """Where the run's records and the replay's first differ, as the run's failure says it."""
    if len(claimed) != len(replayed):
        return f"the run has {len(claimed)} matches, its replay {len(replayed)}"
    for mine, again in zip(claimed, replayed, strict=True):
        for column in COMPARED:
            if mine[column] != again[column]:
                what = column.replace("_", " ")
                return (
                    f"match {again['match']}'s {what} differs on replay: the run says "
                    f"{mine[column]!r}, the replay {again[column]!r}"
                )
    return None


def check_run(
    config: Mapping[str, Any],
    practises: bool,
    plays_extra_matches: bool,
    streams: Mapping[str, Sequence[bytes]],
    records: Sequence[Mapping[str, Any]],
) -> dict[str, Any]:
    """Replay a run and compare; what the replay did, or ReplayMismatch naming the first
    difference ("tampered: ..." is the caller's to add)."""
    replayed, facts = replay_run(config, practises, plays_extra_matches, streams)
    difference = first_mismatch(records, replayed)
    if difference is not None:
        raise ReplayMismatch(difference)
    return facts
