"""The game registry: each game's versioned name, mapped to the module that builds it.

A game module (``practice_bench.games.pong_v1``) follows PettingZoo's shape and adds what the
benchmark needs; :class:`GameModule` says exactly what, and every module is checked against it
when the registry loads it. The version in the name changes whenever dynamics, rewards or spaces
change, and every result records it. A :class:`GameSpec` also answers what the harness asks
before it builds anything: an env's episode limit (``episode_steps``) and whether its arguments
are valid (``check_kwargs``).

A game is registered by one :class:`GameSpec`: the built-in games are :data:`BUILT_IN_GAMES`,
another package's game is registered with :func:`register_game`, and either way the spec is the
one place its names come from: ``GAMES``, PettingZoo's registry (``pettingzoo.make``) and
Gymnasium's (one learner-view id per variant). ``examples/new_game.py`` is the template.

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
from typing import Any, Protocol

import gymnasium
import pettingzoo
from pettingzoo import AECEnv, ParallelEnv

from .aec_env import VARIANTS, CycleAECEnv, ScriptedPolicy, check_choice


class GameModule(Protocol):
    """What a game module provides: PettingZoo's module shape, and the players the benchmark needs.

    A module may also provide ``oracle_reward(obs, next_obs)``, the game's oracle practice reward
    (the ``oracle_reward`` control method uses it where it exists); its docstring is the game's
    manual. The registry checks the members below when it loads a module (:meth:`GameSpec.load`).
    """

    # The unwrapped AEC env class; the registry reads resolve_max_cycles and data_files from it.
    raw_env: type[CycleAECEnv]

    def env(self, **kwargs: Any) -> AECEnv:
        """The AEC env with PettingZoo's wrappers (``base.module_constructors`` makes it)."""
        ...

    def parallel_env(self, **kwargs: Any) -> ParallelEnv:
        """The same env through PettingZoo's parallel API."""
        ...

    def default_policies(self, aec: Any) -> Mapping[str, ScriptedPolicy]:
        """The scripted policies that drive every agent of ``aec`` but the learner, by agent."""
        ...

    def reference_policy(self) -> ScriptedPolicy:
        """The game's scripted reference player for the learner agent (a score anchor)."""
        ...


def protocol_members(protocol: type) -> tuple[str, ...]:
    """The public attributes and methods a ``typing.Protocol`` declares, in declaration order."""
    methods = [name for name, value in vars(protocol).items() if callable(value)]
    names = [*getattr(protocol, "__annotations__", {}), *methods]
    return tuple(dict.fromkeys(name for name in names if not name.startswith("_")))


GAME_MODULE_MEMBERS = protocol_members(GameModule)


def check_game_module(module: ModuleType) -> None:
    """Raise a TypeError naming the first :class:`GameModule` member ``module`` lacks."""
    for name in GAME_MODULE_MEMBERS:
        value = getattr(module, name, None)
        if value is None:
            raise TypeError(
                f"game module {module.__name__!r} has no {name!r}; a game module provides "
                f"{', '.join(GAME_MODULE_MEMBERS)} (practice_bench.games.registry.GameModule)"
            )
        if not callable(value):
            raise TypeError(f"{module.__name__}.{name} is {value!r}, which is not callable")
    raw_env = module.raw_env
    if not (isinstance(raw_env, type) and issubclass(raw_env, CycleAECEnv)):
        raise TypeError(
            f"{module.__name__}.raw_env must be a subclass of practice_bench.games.aec_env."
            f"CycleAECEnv (the registry asks it for max_cycles and data files), not {raw_env!r}"
        )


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
    # The game module's import path; None for a built-in game: practice_bench.games.<name>_v<N>.
    module: str | None = None

    @property
    def env_id(self) -> str:
        """The versioned module name, e.g. "pong_v1"."""
        return f"{self.name}_v{self.version}"

    @property
    def module_name(self) -> str:
        """The import path of the game module, e.g. "practice_bench.games.pong_v1"."""
        return self.module or f"practice_bench.games.{self.env_id}"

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
        """Import the game module and check it against :class:`GameModule`."""
        module = importlib.import_module(self.module_name)
        check_game_module(module)
        return module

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


# tests/games/test_registry.py checks that every game folder has an entry here.
#: Each built-in game's one entry; ``import practice_bench.games`` registers them all.
BUILT_IN_GAMES: tuple[GameSpec, ...] = (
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
            for obs_type in ("pixels", "features", "directions")
        ),
        retired={
            0: "agent renamed pacman -> pacman_0; pixel observations (42, 75) -> (42, 75, 1); "
            "features channels last, (7, 11, 20) -> (11, 20, 7) on 'medium'; info 'outcome' "
            "an int (0 playing, 1 cleared, 2 caught) instead of a string",
        },
    ),
)

#: Every registered game by short name, filled by :func:`register_game`.
GAMES: dict[str, GameSpec] = {}


def register_game(spec: GameSpec) -> GameSpec:
    """Register a game: put ``spec`` in :data:`GAMES` and its ids in PettingZoo's registry (AEC
    and parallel) and Gymnasium's (the learner view of each variant).

    Registering the same spec again changes nothing; another spec under a registered name is a
    ValueError. The module is imported and checked only when first loaded, so that registering
    costs no import.
    """
    from .learner_view import LearnerEntryPoint  # late: the learner view imports this registry

    registered = GAMES.get(spec.name)
    if registered is not None and registered != spec:
        raise ValueError(
            f"a game named {spec.name!r} is registered already ({registered.module_name}); "
            "choose another name"
        )
    GAMES[spec.name] = spec
    for api, constructor in (("aec", "env"), ("parallel", "parallel_env")):
        if spec.pettingzoo_id not in _pettingzoo_registry(api):
            pettingzoo.register(api, spec.pettingzoo_id, f"{spec.module_name}:{constructor}")
    for variant in VARIANTS:
        env_id = spec.gymnasium_id(variant)
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point=LearnerEntryPoint(spec.name, variant))
    return spec


def unregister_game(name: str) -> GameSpec:
    """Undo :func:`register_game`: remove the game from GAMES and its PettingZoo and Gymnasium
    ids from their registries (for tests and notebooks that register a game for a while)."""
    spec = GAMES.pop(name)
    for api in ("aec", "parallel"):
        _pettingzoo_registry(api).pop(spec.pettingzoo_id, None)
    for variant in VARIANTS:
        gymnasium.registry.pop(spec.gymnasium_id(variant), None)
    return spec


def _pettingzoo_registry(api: str) -> dict[str, Any]:
    return pettingzoo.aec_registry if api == "aec" else pettingzoo.parallel_registry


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
