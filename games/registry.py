"""The game registry: each game's versioned name, mapped to the module that builds it.

A game module (``practice_bench.games.pong_v1``) follows PettingZoo's shape: ``env(**kwargs)``,
``raw_env(**kwargs)``, ``parallel_env(**kwargs)``, plus ``default_policies(raw_env)`` returning the
scripted policies that drive every agent but the learner. The version in the name changes whenever
dynamics, rewards or spaces change, and every result records it. A :class:`GameSpec` also answers
what the harness asks before it builds anything: an env's episode limit (``episode_steps``) and
whether its arguments are valid (``check_kwargs``).

Retired versions are refused, not emulated: ``get_game("pong_v0")`` raises a ValueError naming
``pong_v1`` and what changed, and so does every constructor of ``practice_bench.games.pong_v0``
(PettingZoo's convention for a superseded env module); results record env ids, so a v0 result is
never mistaken for a v1 one.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

from .base import VARIANTS, check_choice


@dataclass(frozen=True)
class GameSpec:
    """One registered game."""

    name: str  # short name used on the command line and in results, e.g. "pong"
    version: int  # bumped whenever dynamics, rewards or spaces change
    learner_agent: str  # the agent a single-agent learner controls by default
    summary: str  # one line for `practice-bench list`
    # The argument combinations the generated compliance tests cover (variant, opponent, obs_type).
    configurations: tuple[Mapping[str, Any], ...] = field(default=({},))
    # Each retired version, with what the next version changed (for the error that refuses it).
    retired: Mapping[int, str] = field(default_factory=dict)

    @property
    def env_id(self) -> str:
        """The versioned module name, e.g. "pong_v1"."""
        return f"{self.name}_v{self.version}"

    @property
    def module_name(self) -> str:
        return f"practice_bench.games.{self.env_id}"

    @property
    def pettingzoo_id(self) -> str:
        """The id in PettingZoo's registry, e.g. "practice_bench/pong-v1"."""
        return f"practice_bench/{self.name}-v{self.version}"

    def gymnasium_id(self, variant: str) -> str:
        """The Gymnasium id of the learner view of one variant, e.g. "practice_bench/PongMatch-v1".

        Gymnasium's ``namespace/EnvName-vN`` form; the variant is part of the name because a
        match and its practice are different tasks (practice has no reward).
        """
        check_choice("variant", variant, VARIANTS)
        return f"practice_bench/{self.name.capitalize()}{variant.capitalize()}-v{self.version}"

    def load(self) -> ModuleType:
        return importlib.import_module(self.module_name)

    def retired_ids(self) -> dict[str, int]:
        """Every name of every retired version ("pong_v0", "practice_bench/pong-v0"), by version."""
        names: dict[str, int] = {}
        for version in self.retired:
            names[f"{self.name}_v{version}"] = version
            names[f"practice_bench/{self.name}-v{version}"] = version
        return names

    def retired_message(self, version: int) -> str:
        """Why ``<name>_v<version>`` is refused, naming the version that replaced it."""
        changes = "; ".join(
            f"v{later}: {self.retired[later - 1]}"
            for later in range(version + 1, self.version + 1)
            if later - 1 in self.retired
        )
        return (
            f"{self.name}_v{version} is retired; use {self.env_id} (or the short name "
            f"{self.name!r}) instead. What changed: {changes}"
        )

    def episode_steps(self, kwargs: Mapping[str, Any]) -> int:
        """The ``max_cycles`` of an env built with ``kwargs``, computed without building it.

        The env's constructor computes its default with the same function, so the two agree; the
        kwargs are not validated here (:meth:`check_kwargs` does that).
        """
        return int(self.load().raw_env.resolve_max_cycles(kwargs))

    def data_files(self, kwargs: Mapping[str, Any]) -> dict[str, Path]:
        """The files an env built with ``kwargs`` reads (PacMan's layout), by argument."""
        return dict(self.load().raw_env.data_files(kwargs))

    def check_kwargs(self, kwargs: Mapping[str, Any]) -> None:
        """Build the raw env once with ``kwargs`` and close it, so that a bad argument fails now.

        Raises ``ValueError`` naming the game and the bad argument; an unknown keyword also lists
        the arguments the game takes.
        """
        raw_env = self.load().raw_env
        try:
            env = raw_env(**kwargs)
        except TypeError as error:
            allowed = list(inspect.signature(raw_env).parameters)
            unknown = [name for name in kwargs if name not in allowed]
            if unknown:
                raise ValueError(
                    f"{self.env_id} has no argument {', '.join(map(repr, unknown))}; "
                    f"its arguments are {allowed}"
                ) from None
            raise ValueError(f"bad arguments for {self.env_id}: {error}") from None
        except ValueError as error:
            raise ValueError(f"bad arguments for {self.env_id}: {error}") from None
        env.close()


# Each game adds its GameSpec here; tests/games/test_registry.py checks every game folder is listed.
_SPECS: list[GameSpec] = [
    GameSpec(
        name="pong",
        version=1,
        learner_agent="player_0",
        summary="Atari-like Pong on pymunk: a match against a scripted CPU, or practice off a wall",
        configurations=tuple(
            {**sides, "obs_type": obs_type}
            for sides in (
                {"variant": "match", "opponent": "cpu"},
                {"variant": "match", "opponent": "agent"},
                {"variant": "practice"},
            )
            for obs_type in ("pixels", "features")
        ),
        retired={
            0: "agents renamed player -> player_0, opponent -> player_1; pixel observations "
            "(84, 84) -> (84, 84, 1)",
        },
    ),
    GameSpec(
        name="corridor",
        version=1,
        learner_agent="cleaner_0",
        summary="the paper's 8-cell trash corridor: carry trash from X=0 to the bin at X=7",
        configurations=({"variant": "match"}, {"variant": "practice"}),
        retired={0: "agent renamed cleaner -> cleaner_0"},
    ),
    GameSpec(
        name="pacman",
        version=1,
        learner_agent="pacman_0",
        summary="Berkeley-rules PacMan: pacman vs ghost agents; practice maze without ghosts",
        configurations=tuple(
            {"variant": variant, "obs_type": obs_type}
            for variant in ("match", "practice")
            for obs_type in ("pixels", "features")
        ),
        retired={
            0: "agent renamed pacman -> pacman_0; pixel observations (42, 75) -> (42, 75, 1); "
            "features channels last, (7, 11, 20) -> (11, 20, 7) on 'medium'; info 'outcome' "
            "an int (0 playing, 1 cleared, 2 caught) instead of a string",
        },
    ),
]

GAMES: dict[str, GameSpec] = {spec.name: spec for spec in _SPECS}


def known_games() -> str:
    return ", ".join(f"{name} ({spec.env_id})" for name, spec in GAMES.items())


def get_game(game: str | ModuleType | GameSpec) -> GameSpec:
    """Look a game up by short name ("pong"), versioned id ("pong_v1"), PettingZoo id or module.

    Raises ``ValueError`` naming the known games when the name is not registered, and naming the
    current version when it is a retired one ("pong_v0").
    """
    if isinstance(game, GameSpec):
        return game
    if isinstance(game, ModuleType):
        for spec in GAMES.values():
            if spec.module_name == game.__name__:
                return spec
        raise ValueError(
            f"module {game.__name__!r} is not a registered game; known: {known_games()}"
        )
    for spec in GAMES.values():
        if game in (spec.name, spec.env_id, spec.pettingzoo_id):
            return spec
        retired = spec.retired_ids()
        if isinstance(game, str) and game in retired:
            raise ValueError(spec.retired_message(retired[game]))
    raise ValueError(f"unknown game {game!r}; known games: {known_games()}")
