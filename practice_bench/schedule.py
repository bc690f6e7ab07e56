"""The practice-match schedule: which envs, how much practice around each match, how many matches.

A :class:`Schedule` is a plain, frozen, validated value that every game, learner and method runs
under, and that results record (``to_dict`` / ``from_dict`` round-trip through JSON)::

    Schedule(
        match_env=EnvConfig("corridor", {"variant": "match"}),
        practice_env=EnvConfig("corridor", {"variant": "practice"}),
        matches=200,
        practice_before=Budget(3, "episodes"),  # the paper's corridor: 3 episodes before a match
    )

Semantics (the training loop follows them exactly):

* A *match* is one episode of the match env. Match ``i`` is the block: practice before it, the
  match, practice after it.
* A practice period of ``Budget(n, "episodes")`` plays ``n`` whole episodes; of
  ``Budget(n, "steps")`` exactly ``n`` env steps, the last episode cut (truncated) when the
  budget runs out. Every practice period starts a fresh episode; none spans two periods.
* ``practice_as_extra_matches`` (the paper's Question 4): the practice periods are spent in the
  match env instead, with extrinsic reward, for the same budget; the practice env is not used.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Literal

from practice_bench.games.registry import get_game

UNITS = ("steps", "episodes")
_JSON_SCALARS = (str, int, float, bool, type(None))


class ScheduleError(ValueError):
    """A schedule (or its JSON) names something that does not exist or a value not allowed."""


@dataclass(frozen=True)
class EnvConfig:
    """A registered game and the keyword arguments its env is built with."""

    game: str  # normalised to the versioned env id, e.g. "corridor_v0", so results carry it
    kwargs: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        try:
            spec = get_game(self.game)
        except ValueError as error:
            raise ScheduleError(str(error)) from None
        if not isinstance(self.kwargs, Mapping):
            raise ScheduleError(
                f"env kwargs for {self.game!r} must be a mapping, not {self.kwargs!r}"
            )
        for key, value in self.kwargs.items():
            if not isinstance(key, str) or not isinstance(value, _JSON_SCALARS):
                raise ScheduleError(
                    f"env kwarg {key!r}={value!r} for {spec.env_id}: keys must be strings and "
                    "values JSON scalars (str, int, float, bool, None)"
                )
        if "render_mode" in self.kwargs:
            raise ScheduleError("render_mode is not a schedule setting; envs in runs do not draw")
        object.__setattr__(self, "game", spec.env_id)
        object.__setattr__(self, "kwargs", MappingProxyType(dict(self.kwargs)))
        _check_env_builds(spec.env_id, dict(self.kwargs))

    def to_dict(self) -> dict[str, Any]:
        return {"game": self.game, "kwargs": dict(self.kwargs)}


def _check_env_builds(env_id: str, kwargs: dict[str, Any]) -> None:
    """Build the env once so that a bad argument fails here, with its name, not mid-run."""
    module = get_game(env_id).load()
    try:
        env = module.raw_env(**kwargs)
    except TypeError as error:
        raise ScheduleError(f"bad kwargs {kwargs} for {env_id}: {error}") from None
    except ValueError as error:
        raise ScheduleError(f"bad kwargs for {env_id}: {error}") from None
    env.close()


@dataclass(frozen=True)
class Budget:
    """A budget of ``amount`` env steps or whole episodes (for practice, 0: none)."""

    amount: int = 0
    unit: Literal["steps", "episodes"] = "episodes"

    def __post_init__(self) -> None:
        amount = self.amount
        if isinstance(amount, bool) or not isinstance(amount, int) or amount < 0:
            raise ScheduleError(
                f"budget amount={amount!r} is not allowed; it must be an integer >= 0"
            )
        if self.unit not in UNITS:
            raise ScheduleError(f"budget unit={self.unit!r} is not allowed; choose one of {UNITS}")

    def to_dict(self) -> dict[str, Any]:
        return {"amount": self.amount, "unit": self.unit}


@dataclass(frozen=True)
class Schedule:
    """Matches, and the practice around each; see the module docstring for the exact semantics."""

    match_env: EnvConfig
    practice_env: EnvConfig
    matches: int  # how many matches (match episodes) a run plays, >= 1
    practice_before: Budget = field(default_factory=Budget)  # before every match
    practice_after: Budget = field(default_factory=Budget)  # after every match
    practice_as_extra_matches: bool = False  # spend the practice budgets on matches instead

    def __post_init__(self) -> None:
        for name in ("match_env", "practice_env"):
            if not isinstance(getattr(self, name), EnvConfig):
                raise ScheduleError(f"{name} must be an EnvConfig, not {getattr(self, name)!r}")
        for name in ("practice_before", "practice_after"):
            if not isinstance(getattr(self, name), Budget):
                raise ScheduleError(f"{name} must be a Budget, not {getattr(self, name)!r}")
        matches = self.matches
        if isinstance(matches, bool) or not isinstance(matches, int) or matches < 1:
            raise ScheduleError(
                f"matches={matches!r} is not allowed; a schedule needs an integer >= 1"
            )
        if not isinstance(self.practice_as_extra_matches, bool):
            raise ScheduleError(
                f"practice_as_extra_matches={self.practice_as_extra_matches!r} must be a bool"
            )

    @property
    def practises(self) -> bool:
        """Whether any practice period has a non-zero budget."""
        return self.practice_before.amount > 0 or self.practice_after.amount > 0

    def replace(self, **changes: Any) -> Schedule:
        """A copy with some fields changed (validated again)."""
        fields = {name: getattr(self, name) for name in self.__dataclass_fields__}
        unknown = sorted(set(changes) - set(fields))
        if unknown:
            raise ScheduleError(f"unknown schedule fields {unknown}; fields: {sorted(fields)}")
        return Schedule(**{**fields, **changes})

    def to_dict(self) -> dict[str, Any]:
        return {
            "match_env": self.match_env.to_dict(),
            "practice_env": self.practice_env.to_dict(),
            "matches": self.matches,
            "practice_before": self.practice_before.to_dict(),
            "practice_after": self.practice_after.to_dict(),
            "practice_as_extra_matches": self.practice_as_extra_matches,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Schedule:
        """The schedule a ``to_dict`` (or its JSON) describes; unknown or missing keys raise."""
        if not isinstance(data, Mapping):
            raise ScheduleError(f"a schedule must be a JSON object, not {data!r}")
        expected = {
            "match_env",
            "practice_env",
            "matches",
            "practice_before",
            "practice_after",
            "practice_as_extra_matches",
        }
        unknown, missing = (
            sorted(set(data) - expected),
            sorted({"match_env", "practice_env", "matches"} - set(data)),
        )
        if unknown or missing:
            raise ScheduleError(
                f"schedule keys: unknown {unknown}, missing {missing}; expected {sorted(expected)}"
            )
        try:
            return cls(
                match_env=EnvConfig(**data["match_env"]),
                practice_env=EnvConfig(**data["practice_env"]),
                matches=data["matches"],
                practice_before=Budget(**data.get("practice_before", {})),
                practice_after=Budget(**data.get("practice_after", {})),
                practice_as_extra_matches=data.get("practice_as_extra_matches", False),
            )
        except TypeError as error:
            raise ScheduleError(f"malformed schedule {dict(data)}: {error}") from None

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> Schedule:
        return cls.from_dict(json.loads(text))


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
    env_id = get_game(game).env_id
    if env_id == "corridor_v0":
        return Schedule(
            match_env=EnvConfig("corridor", {"variant": "match"}),
            practice_env=EnvConfig("corridor", {"variant": "practice"}),
            matches=200 if matches is None else matches,
            practice_before=Budget(3, "episodes"),
        )
    if env_id == "pong_v0":
        return Schedule(
            match_env=EnvConfig("pong", {"variant": "match", "obs_type": "pixels"}),
            practice_env=EnvConfig("pong", {"variant": "practice", "obs_type": "pixels"}),
            matches=PONG_MATCHES if matches is None else matches,
            practice_after=Budget(3000, "steps"),
        )
    if env_id == "pacman_v0":
        return Schedule(
            match_env=EnvConfig("pacman", {"variant": "match", "obs_type": "pixels"}),
            practice_env=EnvConfig("pacman", {"variant": "practice", "obs_type": "pixels"}),
            matches=PACMAN_MATCHES if matches is None else matches,
            practice_after=Budget(3, "episodes"),
        )
    raise ScheduleError(f"no paper schedule for {env_id!r}; schedules exist for: {SCHEDULED}")


SCHEDULED = ("corridor", "pong", "pacman")  # the games paper_schedule knows
# Our choice of run lengths (the paper's text does not say): Pong matches run to 21 points,
# PacMan's end within 200 steps, so PacMan gets more of them for a comparable number of steps.
PONG_MATCHES, PACMAN_MATCHES = 2_000, 10_000
