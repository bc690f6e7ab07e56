"""The suite model: :class:`Suite` and :class:`GameEntry`, their validation, digest and JSON.

A suite fixes everything a sweep depends on but the seed (the package docstring says what the
shipped ones are for); its content has a digest, which results record.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Annotated, Any

from annotated_types import Ge, MaxLen

from practice_bench.agents.settings import check_value, shown
from practice_bench.games.registry import get_game
from practice_bench.schedule import Schedule

# The five methods every suite compares, in the paper's order.
ALL_METHODS = ("match_only", "extra_matches", "random_reward", "reward_prediction", "meta_gradient")


# A suite's seeds: integers >= 0, at most 10,000 of them (no study runs more).
SEEDS = Annotated[tuple[Annotated[int, Ge(0)], ...], MaxLen(10_000)]


class SuiteError(ValueError):
    """A suite name, file or content that is not allowed."""


def _mapping_as_dict(value: Any) -> dict[str, Any]:
    """JSON's fallback for nested mappings (an entry copied by dataclasses.replace holds frozen
    ones); anything else is not a JSON value."""
    if isinstance(value, Mapping):
        return dict(value)
    raise TypeError(f"{value!r} is not a JSON value")


def _frozen(mapping: Mapping[str, Any], what: str) -> Mapping[str, Any]:
    if not isinstance(mapping, Mapping) or not all(isinstance(key, str) for key in mapping):
        raise SuiteError(f"{what} must be a mapping with string keys, not {mapping!r}")
    try:
        json.dumps(dict(mapping), default=_mapping_as_dict)
    except (TypeError, ValueError):
        raise SuiteError(f"{what} must hold JSON values only, not {dict(mapping)!r}") from None
    return MappingProxyType(dict(mapping))


@dataclass(frozen=True)
class GameEntry:
    """One game of a suite: its schedule, learner and per-method options, and its score anchors.

    The anchors are the mean match return of a uniformly random player and of the game's scripted
    reference player in the schedule's match env on the suite's seeds, measured as
    :mod:`practice_bench.anchors` defines (``practice-bench anchors --suite NAME`` re-measures
    them); None in a suite that has not measured them.
    """

    schedule: Schedule
    learner: str | None = None  # a registered learner; None: the game's default
    learner_options: Mapping[str, Any] = field(default_factory=dict)
    method_options: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    random_score: float | None = None  # the uniformly random player's mean match return
    reference_score: float | None = None  # the scripted reference player's mean match return

    def __post_init__(self) -> None:
        if not isinstance(self.schedule, Schedule):
            raise SuiteError(f"schedule must be a Schedule, not {self.schedule!r}")
        if self.learner is not None and not isinstance(self.learner, str):
            raise SuiteError(f"learner must be a learner name or None, not {self.learner!r}")
        for name in ("random_score", "reference_score"):
            try:
                value = check_value(name, getattr(self, name), float | None)
            except ValueError as error:
                raise SuiteError(str(error)) from None
            object.__setattr__(self, name, value)
        object.__setattr__(
            self, "learner_options", _frozen(self.learner_options, "learner_options")
        )
        options = _frozen(self.method_options, "method_options")
        object.__setattr__(
            self,
            "method_options",
            MappingProxyType(
                {
                    method: _frozen(values, f"method_options[{method!r}]")
                    for method, values in options.items()
                }
            ),
        )

    @property
    def game(self) -> str:
        """The short game name, e.g. "pong"."""
        return get_game(self.schedule.match_env.game).name

    def to_dict(self) -> dict[str, Any]:
        return {
            "schedule": self.schedule.to_dict(),
            "learner": self.learner,
            "learner_options": _plain(self.learner_options),
            "method_options": {
                method: _plain(values) for method, values in self.method_options.items()
            },
            "random_score": self.random_score,
            "reference_score": self.reference_score,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> GameEntry:
        _check_keys(
            data,
            {"schedule"},
            {"learner", "learner_options", "method_options", "random_score", "reference_score"},
            "game",
        )
        return cls(
            schedule=Schedule.from_dict(data["schedule"]),
            learner=data.get("learner"),
            learner_options=data.get("learner_options", {}),
            method_options=data.get("method_options", {}),
            random_score=data.get("random_score"),
            reference_score=data.get("reference_score"),
        )


@dataclass(frozen=True)
class Suite:
    """A named, versioned benchmark spec; see the module docstring."""

    name: str
    version: int  # bumped whenever the content (games, methods, seeds) changes
    description: str
    games: Mapping[str, GameEntry]  # keyed by the short game name
    methods: tuple[str, ...]
    seeds: tuple[int, ...]
    overrides: Mapping[str, Any] = field(default_factory=dict)  # what with_overrides changed

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise SuiteError(f"suite name {self.name!r} must be a non-empty string")
        try:
            check_value("suite version", self.version, Annotated[int, Ge(1)])
        except ValueError as error:
            raise SuiteError(str(error)) from None
        games = dict(self.games)
        if not games:
            raise SuiteError(f"suite {self.name!r} has no games")
        for key, entry in games.items():
            if not isinstance(entry, GameEntry):
                raise SuiteError(f"suite {self.name!r}: game {key!r} must be a GameEntry")
            if key != entry.game:
                raise SuiteError(
                    f"suite {self.name!r}: the entry {key!r} schedules {entry.game!r}; key it so"
                )
        methods = tuple(self.methods)
        if not methods or len(set(methods)) != len(methods):
            raise SuiteError(
                f"suite {self.name!r}: methods {shown(methods)} must be distinct, >= 1"
            )
        seeds = tuple(self.seeds)
        try:
            check_value(
                "seeds", seeds, Annotated[tuple[Annotated[int, Ge(0)], ...], MaxLen(10_000)]
            )
        except ValueError as error:
            raise SuiteError(f"suite {self.name!r}: {error}") from None
        if not seeds:
            raise SuiteError(f"suite {self.name!r} has no seeds")
        if len(set(seeds)) != len(seeds):
            raise SuiteError(f"suite {self.name!r}: seeds {shown(seeds)} repeat")
        object.__setattr__(self, "games", MappingProxyType(games))
        object.__setattr__(self, "methods", methods)
        object.__setattr__(self, "seeds", seeds)
        object.__setattr__(self, "overrides", _frozen(self.overrides, "overrides"))

    def validate(self) -> Suite:
        """Check the whole suite, parts no sweep may run included: every method named (in
        ``methods`` and in each game's ``method_options``) is known, every method and learner
        option is one of its settings with a value of its type, every env argument builds the
        env. Raises SuiteError naming the game, the method or option and what is allowed;
        returns the suite."""
        from practice_bench.agents.learners import default_learner, get_learner
        from practice_bench.agents.methods.registry import get_method, make_options
        from practice_bench.agents.settings import nearest

        def known(method: str, where: str) -> Any:
            try:
                return get_method(method)
            except ValueError as error:
                from practice_bench.agents.methods.registry import METHODS

                hint = nearest(method, METHODS)
                raise SuiteError(f"suite {self.name!r}: {where}: {error}{hint}") from None

        for method in self.methods:
            known(method, "methods")
        for name, entry in self.games.items():
            game = entry.schedule.match_env.game
            try:
                entry.schedule.check_envs()
                learner = entry.learner or default_learner(game)
                get_learner(learner).make_config(entry.learner_options)
            except ValueError as error:
                raise SuiteError(f"suite {self.name!r}, game {name!r}: {error}") from None
            for method, values in entry.method_options.items():
                where = f"game {name!r}, method_options"
                found = known(method, where)
                try:
                    make_options(found, values, learner, game)
                except ValueError as error:
                    raise SuiteError(f"suite {self.name!r}, {where}: {error}") from None
        return self

    def content(self) -> dict[str, Any]:
        """What runs depend on: the part the digest covers."""
        return {
            "games": {name: entry.to_dict() for name, entry in self.games.items()},
            "methods": list(self.methods),
            "seeds": list(self.seeds),
        }

    @property
    def digest(self) -> str:
        canonical = json.dumps(self.content(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(canonical.encode()).hexdigest()[:16]

    def identity(self) -> dict[str, Any]:
        """What results record of the suite, and what a results directory must match."""
        return {
            "name": self.name,
            "version": self.version,
            "digest": self.digest,
            "overrides": _plain(self.overrides),
        }

    def describe(self) -> str:
        extra = f" with overrides {json.dumps(_plain(self.overrides))}" if self.overrides else ""
        return f"suite {self.name!r} v{self.version} (digest {self.digest}){extra}"

    def entry(self, game: str) -> GameEntry:
        """The entry of ``game`` (short name or env id); errors name the suite's games."""
        name = get_game(game).name  # raises, naming the registered games
        if name not in self.games:
            raise SuiteError(
                f"suite {self.name!r} has no game {name!r}; its games: {', '.join(self.games)}"
            )
        return self.games[name]

    def with_overrides(
        self, matches: int | None = None, learner_options: Mapping[str, Any] | None = None
    ) -> Suite:
        """A copy with every game's matches or learner options changed (another benchmark, so
        another digest; a method's options make a variant of the method instead: runner.Variant)."""
        overrides: dict[str, Any] = {}
        if matches is not None:
            overrides["matches"] = matches
        if learner_options:
            overrides["learner_options"] = dict(learner_options)
        if not overrides:
            return self
        games = {}
        for name, entry in self.games.items():
            games[name] = dataclasses.replace(
                entry,
                schedule=entry.schedule
                if matches is None
                else entry.schedule.replace(matches=matches),
                learner_options={**entry.learner_options, **(learner_options or {})},
                method_options={m: dict(v) for m, v in entry.method_options.items()},
            )
        return Suite(
            self.name,
            self.version,
            self.description,
            games,
            self.methods,
            self.seeds,
            {**self.overrides, **overrides},
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "version": self.version,
            "description": self.description,
            **self.content(),
            "overrides": _plain(self.overrides),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Suite:
        _check_keys(
            data,
            {"name", "version", "games", "methods", "seeds"},
            {"description", "overrides"},
            "suite",
        )
        if not isinstance(data["games"], Mapping):
            raise SuiteError(f"suite games must be an object keyed by game, not {data['games']!r}")
        for key in ("methods", "seeds"):
            if not isinstance(data[key], list):
                raise SuiteError(f"suite {key} must be a JSON list, not {data[key]!r}")
        return cls(
            name=data["name"],
            version=data["version"],
            description=data.get("description", ""),
            games={name: GameEntry.from_dict(entry) for name, entry in data["games"].items()},
            methods=tuple(data["methods"]),
            seeds=tuple(data["seeds"]),
            overrides=data.get("overrides", {}),
        )

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> Suite:
        try:
            data = json.loads(text)
        except json.JSONDecodeError as error:
            raise SuiteError(f"a suite file must be JSON: {error}") from None
        if not isinstance(data, Mapping):
            raise SuiteError("a suite file must hold one JSON object")
        if "identity" in data and "suite" in data:  # the suite.json a results directory keeps
            suite = cls.from_dict(data["suite"])
            identity = data["identity"]
            found = {"name": suite.name, "version": suite.version, "digest": suite.digest}
            if not isinstance(identity, Mapping) or any(
                identity.get(key) != value for key, value in found.items()
            ):
                raise SuiteError(
                    f"a results directory's suite record whose identity {identity!r} does not "
                    f"match its suite ({found}): the record was changed after its runs"
                )
            return suite
        return cls.from_dict(data)


def _plain(value: Any) -> Any:
    """Mappings and tuples as the plain dicts and lists JSON gives back."""
    return json.loads(json.dumps(value, default=dict))


def _check_keys(data: Any, required: set[str], optional: set[str], what: str) -> None:
    if not isinstance(data, Mapping):
        raise SuiteError(f"a {what} must be a JSON object, not {data!r}")
    unknown, missing = sorted(set(data) - required - optional), sorted(required - set(data))
    if unknown or missing:
        raise SuiteError(
            f"{what} keys: unknown {unknown}, missing {missing}; "
            f"expected {sorted(required | optional)}"
        )
