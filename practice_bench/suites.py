"""Suites: frozen, versioned, JSON-serialisable benchmark specs (smoke, quick, paper, repro).

A :class:`Suite` fixes everything a sweep depends on but the seed: for each game its schedule
(match and practice envs with their kwargs, the budgets), the learner and its options, and each
method's options; plus the methods and the seeds a plain ``practice-bench run --suite NAME`` runs.

=========  =====================================================================================
suite      what it is for
=========  =====================================================================================
smoke      seconds per run, for tests: a few matches of every game, A2C on 2 envs
quick      a CPU: features observations, budgets for the whole suite (3 games x 5 methods x
           5 seeds) on 2 cores with ``--workers 2`` (``make bench``; docs/harness/suites.md has
           its time)
paper      the paper's setting: pixels, its schedules and replay buffers, 10 seeds (a GPU or a
           cluster)
repro      the reproduction study's frozen settings (docs/study/index.md): features, the
           paper's practice budgets, the settings tuned on seeds 100-109, 7 methods (the five and
           the zero_reward and oracle_reward controls), evaluation seeds 0-9; days on 2 cores,
           resumable
=========  =====================================================================================

**Versions.** A suite's *content* (games, methods, seeds; not its description) has a digest, the
first 16 hex digits of the SHA-256 of its canonical JSON. :data:`RELEASED` records the digest of
each suite's current version, and tests/harness/test_suites.py fails when the content changes
without a version bump. Results record the suite's name, version and digest (and the env ids,
versioned, in every schedule), and a results directory refuses a sweep of another suite or
version.

**Overrides.** ``practice-bench run --matches N --method-option ... --learner-option ...`` runs a
suite with overrides: :meth:`Suite.with_overrides` returns a copy whose content, and so digest,
differs, and which records the overrides, so such results are never mixed with the plain suite's.

A suite can also be read from a JSON file (``--suite my_suite.json``) in the format of
``Suite.to_json()`` (``practice-bench list --suite quick`` prints one).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Annotated, Any

from annotated_types import Ge, MaxLen

from practice_bench.agents.settings import check_value, shown
from practice_bench.games.registry import get_game
from practice_bench.schedule import Budget, EnvConfig, Schedule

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
        from practice_bench.agents.methods.registry import get_method, make_options
        from practice_bench.agents.registry import default_learner, get_learner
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


# --- the paper's schedules ---------------------------------------------------------------------
# The one place the paper's numbers are written; the shipped suites below start from them.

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


# --- the shipped suites ------------------------------------------------------------------------
# Each builder is the one place its suite's numbers live. Changing one changes the digest: bump
# the version and record the new digest in RELEASED (the test says which).

# Each game's (random_score, reference_score) in each shipped suite: the mean match return of a
# uniformly random player and of the game's scripted reference player in the suite's match env on
# its seeds, measured as practice_bench.anchors defines (`practice-bench anchors --suite NAME`
# re-measures them; tests/harness/test_anchors.py checks them).
ANCHORS: Mapping[str, Mapping[str, tuple[float, float]]] = MappingProxyType(
    {
        "smoke": {"corridor": (0.58, 3.38), "pong": (-0.8, 0.7), "pacman": (-484.33, 365.4)},
        "quick": {
            "corridor": (0.57, 3.35),
            "pong": (-18.82, 17.44),
            "pacman": (-477.33, 726.03),
        },
        "paper": {
            "corridor": (0.56, 3.34),
            "pong": (-18.96, 17.56),
            "pacman": (-477.23, 729.29),
        },
        "repro": {
            "corridor": (0.56, 3.34),
            "pong": (-18.96, 17.56),
            "pacman": (-477.23, 729.29),
        },
    }
)


def _anchored(suite: str, games: Mapping[str, GameEntry]) -> dict[str, GameEntry]:
    """``games`` with the anchors ANCHORS records for ``suite``."""
    anchors = ANCHORS[suite]
    return {
        name: dataclasses.replace(
            entry, random_score=anchors[name][0], reference_score=anchors[name][1]
        )
        for name, entry in games.items()
    }


def _corridor(matches: int) -> GameEntry:
    """The paper's corridor schedule (3 practice episodes before every match), REINFORCE."""
    return GameEntry(paper_schedule("corridor", matches), learner="reinforce")


def _smoke() -> Suite:
    """Tiny budgets so that a run takes seconds: for tests of the harness and of every method."""
    a2c = {"num_envs": 2, "n_steps": 5}
    small_buffer = {"buffer_size": 64, "batch_size": 16}
    return Suite(
        name="smoke",
        # 2: the games' ids became *_v1 (PettingZoo agent names); 3: score anchors.
        version=3,
        description="seconds per run, for tests: every game and method on tiny budgets",
        games=_anchored(
            "smoke",
            {
                "corridor": _corridor(6),
                "pong": GameEntry(
                    Schedule(
                        match_env=EnvConfig(
                            "pong", {"variant": "match", "obs_type": "features", "points_to_win": 1}
                        ),
                        practice_env=EnvConfig(
                            "pong",
                            {"variant": "practice", "obs_type": "features", "max_cycles": 40},
                        ),
                        matches=3,
                        practice_after=Budget(40, "steps"),
                    ),
                    learner="a2c",
                    learner_options=a2c,
                    method_options={"meta_gradient": small_buffer},
                ),
                "pacman": GameEntry(
                    Schedule(
                        match_env=EnvConfig(
                            "pacman",
                            {
                                "variant": "match",
                                "obs_type": "features",
                                "layout": "small",
                                "max_cycles": 30,
                            },
                        ),
                        practice_env=EnvConfig(
                            "pacman",
                            {
                                "variant": "practice",
                                "obs_type": "features",
                                "layout": "small",
                                "max_cycles": 20,
                            },
                        ),
                        matches=3,
                        practice_after=Budget(1, "episodes"),
                    ),
                    learner="a2c",
                    learner_options=a2c,
                    method_options={"meta_gradient": small_buffer},
                ),
            },
        ),
        methods=ALL_METHODS,
        seeds=(0, 1),
    )


# The quick suite's budgets, in one place because they are calibrated on the 2-core machine: the
# whole suite of version 3 finished within 60 minutes with --workers 2 (version 4's PacMan
# learner makes more updates a match and takes longer), and match_only must clearly learn in
# every game. First estimates, from A2C match_only on features with baselines' defaults (16
# envs): Pong (21 points) rises from -19 to about +5 in 640 matches, PacMan (medium maze) from
# -476 to about -440 by 5,000 matches and little more in the next 5,000.
QUICK_BUDGETS: Mapping[str, Mapping[str, int]] = MappingProxyType(
    {
        "corridor": {"matches": 200},  # the paper's corridor run: seconds per run
        "pong": {"matches": 640, "practice_steps": 1000},  # the paper: 3,000 steps per match
        "pacman": {"matches": 5000, "practice_episodes": 1},  # the paper: 3 episodes of 100
    }
)


# The quick suite's learner settings where they depart from baselines' A2C, each chosen on tuning
# seeds 100-109 (docs/study/log/2026-12-16-pacman-tuning.md has every setting tried and its
# figure): PacMan's grid centred on pacman and cropped, 2 env copies, rewards scaled by 1/100
# before the paper's clip, 2e-3, λ-returns over 32-step windows with 4 clipped passes on each,
# entropy bonus 0.002; since version 6 a trunk of two 3x3 conv layers (16 channels) over the grid
# before one 64-unit layer, the only setting tried whose every tuning seed left the early-death
# plateau.
# Every method learns with them.
QUICK_LEARNER_OPTIONS: Mapping[str, Mapping[str, Any]] = MappingProxyType(
    {
        "pacman": {
            "entropy_coefficient": 0.002,
            "gae_lambda": 0.95,
            "grid_centre": 3,
            "grid_conv": [16, 16],
            "grid_window": [5, 9],
            "hidden_sizes": [64],
            "learning_rate": 0.002,
            "match_epochs": 4,
            "n_steps": 32,
            "num_envs": 2,
            "reward_scale": 0.01,
        },
    }
)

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


def _features(schedule: Schedule, **budgets: Any) -> Schedule:
    """``schedule`` on features observations, with some budgets changed."""
    return schedule.replace(
        match_env=EnvConfig(
            schedule.match_env.game, {**schedule.match_env.kwargs, "obs_type": "features"}
        ),
        practice_env=EnvConfig(
            schedule.practice_env.game, {**schedule.practice_env.kwargs, "obs_type": "features"}
        ),
        **budgets,
    )


def _quick() -> Suite:
    """The paper's schedules on features, with shorter runs and less practice per match."""
    pong, pacman = QUICK_BUDGETS["pong"], QUICK_BUDGETS["pacman"]
    return Suite(
        name="quick",
        # 2: the games' ids became *_v1 (PettingZoo agent names); 3: score anchors; 4: PacMan's
        # A2C settings (QUICK_LEARNER_OPTIONS); 5: meta_gradient's and random_reward's practice
        # rewards scaled to the match rewards (SCALED_PRACTICE_REWARDS), in Pong and PacMan;
        # 6: PacMan's A2C has a conv trunk over the feature grid (QUICK_LEARNER_OPTIONS).
        version=6,
        description="a CPU: features, budgets for make bench on 2 cores with --workers 2",
        games=_anchored(
            "quick",
            {
                "corridor": _corridor(QUICK_BUDGETS["corridor"]["matches"]),
                "pong": GameEntry(
                    _features(
                        paper_schedule("pong"),
                        matches=pong["matches"],
                        practice_after=Budget(pong["practice_steps"], "steps"),
                    ),
                    learner="a2c",
                    method_options=SCALED_PRACTICE_REWARDS,
                ),
                "pacman": GameEntry(
                    _features(
                        paper_schedule("pacman"),
                        matches=pacman["matches"],
                        practice_after=Budget(pacman["practice_episodes"], "episodes"),
                    ),
                    learner="a2c",
                    learner_options=QUICK_LEARNER_OPTIONS["pacman"],
                    method_options=SCALED_PRACTICE_REWARDS,
                ),
            },
        ),
        methods=ALL_METHODS,
        seeds=(0, 1, 2, 3, 4),
    )


def _paper() -> Suite:
    """The paper's setting: its schedules (paper_schedule: pixels, 3,000 practice steps
    after every Pong match, 3 practice episodes of 100 steps after every PacMan match), A2C with
    baselines' defaults, the Appendix's replay buffers for the meta-gradient, 10 seeds."""
    return Suite(
        name="paper",
        # 2: the games' ids became *_v1 (PettingZoo agent names); 3: score anchors.
        version=3,
        description="the paper's setting: pixels, its schedules and buffers, 10 seeds (a GPU)",
        games=_anchored(
            "paper",
            {
                "corridor": GameEntry(paper_schedule("corridor"), learner="reinforce"),
                "pong": GameEntry(
                    paper_schedule("pong"),
                    learner="a2c",
                    method_options={"meta_gradient": {"buffer_size": 12000, "batch_size": 1000}},
                ),
                "pacman": GameEntry(
                    paper_schedule("pacman"),
                    learner="a2c",
                    method_options={"meta_gradient": {"buffer_size": 4000, "batch_size": 1000}},
                ),
            },
        ),
        methods=ALL_METHODS,
        seeds=tuple(range(10)),
    )


# The reproduction study's settings, each chosen on tuning seeds (docs/study/index.md,
# which has the tables): Pong's learning rate is match_only's best of 3.5e-4, 7e-4 and 1.4e-3
# (seeds 100-104) and every method learns at it; the practice rewards of meta_gradient and of its
# untrained twin random_reward are scaled to the size of the match values (seeds 100-109);
# PacMan's A2C is issue 15's best match_only setting (seeds 100-102), and its practice rewards
# take Pong's scale, untuned; the corridor's REINFORCE is the paper's learner taken literally.
REPRO_LEARNER_OPTIONS: Mapping[str, Mapping[str, Any]] = MappingProxyType(
    {
        "pong": {"learning_rate": 0.0014},
        "pacman": {
            "grid_centre": 3,
            "grid_window": [5, 9],
            "learning_rate": 0.002,
            "n_steps": 10,
            "num_envs": 2,
            "reward_scale": 0.01,
        },
        "corridor": {"entropy_coefficient": 0.0, "scale_observations": False},
    }
)
REPRO_METHODS = (*ALL_METHODS, "zero_reward", "oracle_reward")


def _repro() -> Suite:
    """The quick suite's games on features with the paper's practice budgets (3,000 Pong steps
    and 3 PacMan episodes after every match) and the study's tuned settings
    (REPRO_LEARNER_OPTIONS, SCALED_PRACTICE_REWARDS)."""
    matches = {game: budgets["matches"] for game, budgets in QUICK_BUDGETS.items()}
    return Suite(
        name="repro",
        version=1,
        description=(
            "the reproduction study, frozen: features, the paper's practice budgets, settings "
            "tuned on seeds 100-109, evaluation seeds 0-9 (days on 2 cores; resumable)"
        ),
        games=_anchored(
            "repro",
            {
                "corridor": GameEntry(
                    paper_schedule("corridor", matches["corridor"]),
                    learner="reinforce",
                    learner_options=REPRO_LEARNER_OPTIONS["corridor"],
                ),
                "pong": GameEntry(
                    _features(paper_schedule("pong"), matches=matches["pong"]),
                    learner="a2c",
                    learner_options=REPRO_LEARNER_OPTIONS["pong"],
                    method_options=SCALED_PRACTICE_REWARDS,
                ),
                "pacman": GameEntry(
                    _features(paper_schedule("pacman"), matches=matches["pacman"]),
                    learner="a2c",
                    learner_options=REPRO_LEARNER_OPTIONS["pacman"],
                    method_options=SCALED_PRACTICE_REWARDS,
                ),
            },
        ),
        methods=REPRO_METHODS,
        seeds=tuple(range(10)),
    )


_BUILDERS: dict[str, Callable[[], Suite]] = {
    "smoke": _smoke,
    "quick": _quick,
    "paper": _paper,
    "repro": _repro,
}
# The digest of each shipped suite's current version (tests fail when content and digest differ).
RELEASED: Mapping[str, tuple[int, str]] = MappingProxyType(
    {
        "smoke": (3, "2658eb8d39e141d4"),
        "quick": (6, "0ede8a5e0352e708"),
        "paper": (3, "f971ec96a8d9ce9a"),
        "repro": (1, "9d4478152d4abb4b"),
    }
)


def known_suites() -> tuple[str, ...]:
    return tuple(_BUILDERS)


@functools.cache
def _shipped(name: str) -> Suite:
    return _BUILDERS[name]()


def get_suite(name: str | Path) -> Suite:
    """A shipped suite by name, or a suite from a JSON file (a path ending in .json), which is
    validated whole (:meth:`Suite.validate`; the shipped ones are, by the tests)."""
    text = str(name)
    if text in _BUILDERS:
        return _shipped(text)
    if text.endswith(".json"):
        path = Path(text)
        try:
            return Suite.from_json(path.read_text()).validate()
        except OSError as error:
            raise SuiteError(f"cannot read suite file {text!r}: {error.strerror}") from None
        except ValueError as error:  # SuiteError, or a ScheduleError from a schedule in it
            raise SuiteError(f"suite file {text!r}: {error}") from None
    raise SuiteError(
        f"unknown suite {text!r}; known suites: {', '.join(known_suites())} (or a .json file)"
    )


def shipped_suites() -> Iterable[Suite]:
    return (get_suite(name) for name in known_suites())
