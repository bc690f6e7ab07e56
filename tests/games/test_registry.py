"""The registry: every game folder is registered, loads, is checked against GameModule, is in
PettingZoo's registry too, and refuses retired versions by naming the current one; a game from
another package registers with register_game (the template, examples/new_game.py)."""

from __future__ import annotations

import importlib
import re
import sys
import types
from collections.abc import Iterator
from pathlib import Path

import gymnasium
import pettingzoo
import pytest
from pettingzoo.env_registry.exceptions import VersionNotFound
from pettingzoo.utils.deprecated_module import DeprecatedEnv

from examples import new_game
from practice_bench.games import (
    BUILT_IN_GAMES,
    GAMES,
    GameSpec,
    get_game,
    register_game,
    unregister_game,
)
from practice_bench.games.registry import GAME_MODULE_MEMBERS

GAMES_DIR = Path(__file__).resolve().parents[2] / "games"
MEMBERS = ("raw_env", "env", "parallel_env", "default_policies", "reference_policy")


def test_every_game_folder_is_registered() -> None:
    folders = {init.parent.name for init in GAMES_DIR.glob("*/__init__.py")}
    built_in = {spec.name for spec in BUILT_IN_GAMES}
    assert folders == built_in, "each folder under games/ is a game and must be in BUILT_IN_GAMES"
    assert built_in <= set(GAMES), "importing practice_bench.games registers every built-in game"


def test_the_game_module_protocol_names_what_the_harness_reads() -> None:
    assert GAME_MODULE_MEMBERS == MEMBERS


@pytest.mark.parametrize("name", list(GAMES))
def test_game_module_has_the_pettingzoo_shape(name: str) -> None:
    spec = GAMES[name]
    module = spec.load()
    for attribute in MEMBERS:
        assert callable(getattr(module, attribute)), f"{spec.module_name}.{attribute}"
    assert module.__doc__ and len(module.__doc__) > 500, "the module docstring is the manual"
    assert get_game(name) is get_game(spec.env_id) is get_game(module) is spec


INCOMPLETE = "tests_games_incomplete_game"  # the module name the copies below import as


@pytest.fixture
def game_module_without(request: pytest.FixtureRequest) -> Iterator[types.ModuleType]:
    """A copy of the template's module lacking one member (``request.param``), importable."""
    module = types.ModuleType(INCOMPLETE)
    module.__dict__.update(
        {name: value for name, value in vars(new_game).items() if name != request.param}
    )
    module.__name__ = INCOMPLETE
    sys.modules[INCOMPLETE] = module
    yield module
    del sys.modules[INCOMPLETE]


@pytest.mark.parametrize("game_module_without", MEMBERS, indirect=True)
def test_loading_a_module_without_a_member_names_it(game_module_without) -> None:
    spec = GameSpec("broken", 0, "left_0", "a module missing a member", module=INCOMPLETE)
    missing = next(name for name in MEMBERS if not hasattr(game_module_without, name))
    with pytest.raises(TypeError, match=f"has no {missing!r}; a game module provides"):
        spec.load()


@pytest.mark.parametrize("game_module_without", ["nothing"], indirect=True)
def test_loading_a_module_whose_raw_env_is_not_a_cycle_env_names_it(game_module_without) -> None:
    spec = GameSpec("broken", 0, "left_0", "raw_env is a function", module=INCOMPLETE)
    assert spec.load() is game_module_without  # the complete copy loads
    game_module_without.raw_env = game_module_without.env
    with pytest.raises(TypeError, match=r"raw_env must be a subclass of .*CycleAECEnv"):
        spec.load()
    game_module_without.raw_env = None
    with pytest.raises(TypeError, match="has no 'raw_env'"):
        spec.load()


@pytest.fixture
def duel() -> Iterator[GameSpec]:
    """The template game, registered as another package registers its game, and removed after."""
    yield register_game(new_game.SPEC)
    unregister_game(new_game.SPEC.name)


def test_a_registered_game_is_in_every_registry_and_leaves_none_behind(duel: GameSpec) -> None:
    assert get_game("duel") is get_game("duel_v0") is get_game(new_game) is duel
    aec = pettingzoo.make("aec", "practice_bench/duel-v0", target=2)
    aec.reset(seed=0)
    assert aec.agents == ["left_0", "right_0"]
    parallel = pettingzoo.make("parallel", "practice_bench/duel-v0")
    assert set(parallel.reset(seed=0)[0]) == {"left_0", "right_0"}
    learner = gymnasium.make("practice_bench/DuelPractice-v0", obs_type="pixels")
    assert learner.reset(seed=0)[0].shape == (8, 16, 1)
    assert register_game(new_game.SPEC) is duel  # registering it again changes nothing
    unregister_game("duel")
    assert "duel" not in GAMES
    assert "practice_bench/duel-v0" not in pettingzoo.aec_registry
    assert "practice_bench/duel-v0" not in pettingzoo.parallel_registry
    assert not [env_id for env_id in gymnasium.registry if env_id.startswith("practice_bench/Duel")]
    register_game(duel)  # for the fixture to remove


def test_another_game_under_a_registered_name_is_refused() -> None:
    impostor = GameSpec("pong", 2, "player_0", "not Pong", module="examples.new_game")
    with pytest.raises(ValueError, match="a game named 'pong' is registered already"):
        register_game(impostor)
    assert GAMES["pong"].version == 1


def test_the_template_plays_through_pettingzoo_and_gymnasium(duel: GameSpec) -> None:
    result = new_game.main(episodes=2, seed=0)
    assert result["pettingzoo_score"] >= new_game.DEFAULT_TARGET  # the reference player wins
    # The reference player's return is the target less the start: every point of the way is won.
    assert all(9.0 <= total <= 10.0 for total in result["reference_returns"])
    assert new_game.main(episodes=2, seed=0) == result  # registering twice is harmless


@pytest.mark.parametrize("name", list(GAMES))
def test_pettingzoo_make_builds_both_apis(name: str) -> None:
    spec = GAMES[name]
    aec = pettingzoo.make("aec", spec.pettingzoo_id, **dict(spec.configurations[-1]))
    aec.reset(seed=0)
    assert aec.agents
    par = pettingzoo.make("parallel", spec.pettingzoo_id, **dict(spec.configurations[-1]))
    observations, _ = par.reset(seed=0)
    assert set(observations) == set(par.agents)


def test_unknown_game_lists_the_known_ones() -> None:
    with pytest.raises(ValueError, match="unknown game 'chess'; known games:") as error:
        get_game("chess")
    for name in GAMES:
        assert name in str(error.value)


@pytest.mark.parametrize(
    ("name", "kwargs"),
    [(name, dict(kwargs)) for name, spec in GAMES.items() for kwargs in (*spec.configurations, {})]
    + [
        ("pong", {"variant": "practice", "max_cycles": 17}),
        ("pong", {"opponent": "agent", "max_cycles": None}),
        ("pacman", {"variant": "practice", "max_cycles": 7, "obs_type": "features"}),
        ("pacman", {"layout": "small", "num_ghosts": 1}),
        ("corridor", {"min_length": 3, "max_length": 9}),
        ("corridor", {"max_length": 60, "max_cycles": 12}),
    ],
)
def test_episode_steps_is_the_max_cycles_of_the_env_it_describes(name: str, kwargs: dict) -> None:
    spec = GAMES[name]
    env = spec.load().raw_env(**kwargs)
    assert spec.episode_steps(kwargs) == env.max_cycles
    assert type(spec.episode_steps(kwargs)) is int
    env.close()


def test_episode_steps_follows_the_arguments_it_depends_on() -> None:
    assert GAMES["pong"].episode_steps({}) == 27_000
    assert GAMES["pong"].episode_steps({"variant": "practice"}) == 3_000
    assert GAMES["pacman"].episode_steps({"variant": "practice"}) == 100
    assert GAMES["corridor"].episode_steps({"max_length": 60}) == 60
    assert GAMES["corridor"].episode_steps({"max_cycles": 5}) == 5


def test_episode_steps_builds_no_env(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*args: object) -> None:
        raise AssertionError("episode_steps built an env")

    # Building a PacMan env loads its layout first; episode_steps must not get that far.
    monkeypatch.setattr("practice_bench.games.pacman.env.load_layout", refuse)
    assert GAMES["pacman"].episode_steps({"variant": "practice"}) == 100
    with pytest.raises(AssertionError, match="built an env"):
        GAMES["pacman"].load().raw_env(variant="practice")


@pytest.mark.parametrize("name", list(GAMES))
def test_check_kwargs_accepts_every_registered_configuration(name: str) -> None:
    spec = GAMES[name]
    for kwargs in spec.configurations:
        spec.check_kwargs(kwargs)


@pytest.mark.parametrize("name", list(GAMES))
def test_check_kwargs_names_an_unknown_argument_and_lists_the_allowed_ones(name: str) -> None:
    spec = GAMES[name]
    with pytest.raises(ValueError, match=rf"{spec.env_id} has no argument 'speed'") as error:
        spec.check_kwargs({"variant": "match", "speed": 2})
    for allowed in ("variant", "max_cycles", "render_mode"):
        assert allowed in str(error.value)


@pytest.mark.parametrize(
    ("name", "kwargs", "named"),
    [
        ("pong", {"variant": "friendly"}, "variant='friendly'"),
        ("pong", {"variant": "practice", "opponent": "cpu"}, "opponent='cpu'"),
        ("pacman", {"num_ghosts": 9}, "num_ghosts=9"),
        ("pacman", {"layout": 3}, "layout=3"),  # a TypeError in the env, a ValueError here
        ("corridor", {"max_cycles": 0}, "max_cycles=0"),
        ("corridor", {"min_length": 10, "max_length": 5}, "max_length=5"),
    ],
)
def test_check_kwargs_names_the_game_and_the_bad_value(name: str, kwargs: dict, named: str) -> None:
    spec = GAMES[name]
    with pytest.raises(ValueError, match="bad arguments for") as error:
        spec.check_kwargs(kwargs)
    assert spec.env_id in str(error.value) and named in str(error.value)


@pytest.mark.parametrize("name", list(GAMES))
def test_a_retired_version_is_refused_naming_the_current_one(name: str) -> None:
    spec = GAMES[name]
    assert spec.version == 1 and set(spec.retired) == {0}
    for old in (f"{name}_v0", f"practice_bench/{name}-v0"):
        with pytest.raises(ValueError, match=f"{name}_v0 is retired; use {name}_v1") as error:
            get_game(old)
        assert spec.retired[0] in str(error.value)  # and says what changed
    # The module name still imports, PettingZoo's way: its constructors raise DeprecatedEnv.
    retired = getattr(importlib.import_module("practice_bench.games"), f"{name}_v0")
    for constructor in (retired.env, retired.raw_env, retired.parallel_env):
        with pytest.raises(DeprecatedEnv, match=f"use {name}_v1"):
            constructor()
    # PettingZoo's registry names the version it has.
    with pytest.raises(VersionNotFound, match="Available version: v1"):
        pettingzoo.make("aec", f"practice_bench/{name}-v0")


def test_names_that_never_existed_are_plain_attribute_errors() -> None:
    games = importlib.import_module("practice_bench.games")
    for missing in ("pong_v7", "chess_v0", "practice_bench/pong-v0"):
        with pytest.raises(AttributeError):
            getattr(games, missing)
    assert getattr(games, "pong_v7", None) is None  # getattr's default still works
    with pytest.raises(ValueError, match="unknown game 'pong_v7'"):
        get_game("pong_v7")


def test_learner_agents_follow_pettingzoos_naming() -> None:
    assert {name: spec.learner_agent for name, spec in GAMES.items()} == {
        "pong": "player_0",
        "corridor": "cleaner_0",
        "pacman": "pacman_0",
    }
    for spec in GAMES.values():
        for config in spec.configurations:
            agents = spec.load().raw_env(**config).possible_agents
            assert all(re.fullmatch(r"[a-z]+_[0-9]+", agent) for agent in agents), agents
