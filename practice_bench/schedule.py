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

Constructing a schedule checks its own values; whether each env's kwargs build an env is checked
once, by :meth:`Schedule.check_envs`, when a sweep is planned (building envs costs time).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Annotated, Any

from annotated_types import Ge, Le

from practice_bench.agents.budget import Budget
from practice_bench.agents.settings import check_fields
from practice_bench.games.registry import get_game

_JSON_SCALARS = (str, int, float, bool, type(None))
MAX_MATCHES = 10_000_000  # the paper suite plays 10,000


class ScheduleError(ValueError):
    """A schedule (or its JSON) names something that does not exist or a value not allowed."""


@dataclass(frozen=True)
class EnvConfig:
    """A registered game and the keyword arguments its env is built with."""

    game: str  # normalised to the versioned env id, e.g. "corridor_v1", so results carry it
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

    def check(self) -> None:
        """Build the env once, so that a bad argument fails now, with its name, not mid-run."""
        try:
            get_game(self.game).check_kwargs(self.kwargs)
        except ValueError as error:
            raise ScheduleError(str(error)) from None

    @property
    def episode_steps(self) -> int:
        """The env's episode step limit (its max_cycles), without building it."""
        return get_game(self.game).episode_steps(self.kwargs)

    def to_dict(self) -> dict[str, Any]:
        return {"game": self.game, "kwargs": dict(self.kwargs)}


@dataclass(frozen=True)
class Schedule:
    """Matches, and the practice around each; see the module docstring for the exact semantics."""

    match_env: EnvConfig
    practice_env: EnvConfig
    # How many matches (match episodes) a run plays; the bound is a typo's, no study's.
    matches: Annotated[int, Ge(1), Le(MAX_MATCHES)]
    practice_before: Budget = field(default_factory=Budget)  # before every match
    practice_after: Budget = field(default_factory=Budget)  # after every match
    practice_as_extra_matches: bool = False  # spend the practice budgets on matches instead

    def __post_init__(self) -> None:
        try:
            check_fields(self)
        except ValueError as error:
            raise ScheduleError(str(error)) from None

    def check_envs(self) -> None:
        """Build the match env and the practice env once each (:meth:`EnvConfig.check`)."""
        self.match_env.check()
        self.practice_env.check()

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
        except (TypeError, ValueError) as error:
            raise ScheduleError(f"malformed schedule {dict(data)}: {error}") from None

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> Schedule:
        return cls.from_dict(json.loads(text))
