"""The registry: every game folder is registered, loads, and is in PettingZoo's registry too."""

from __future__ import annotations

from pathlib import Path

import pettingzoo
import pytest

from practice_bench.games import GAMES, get_game

GAMES_DIR = Path(__file__).resolve().parents[2] / "games"


def test_every_game_folder_is_registered() -> None:
    folders = {init.parent.name for init in GAMES_DIR.glob("*/__init__.py")}
    assert folders == set(GAMES), "each folder under games/ is a game and must be in GAMES"


@pytest.mark.parametrize("name", list(GAMES))
def test_game_module_has_the_pettingzoo_shape(name: str) -> None:
    spec = GAMES[name]
    module = spec.load()
    for attribute in ("env", "raw_env", "parallel_env", "default_policies"):
        assert callable(getattr(module, attribute)), f"{spec.module_name}.{attribute}"
    assert module.__doc__ and len(module.__doc__) > 500, "the module docstring is the manual"
    assert get_game(name) is get_game(spec.env_id) is get_game(module) is spec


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
