"""PettingZoo's own test utilities on every registered game and configuration, and on the game
author's template (examples/new_game.py), as a game registered from another package.

Registering a game (and listing its configurations in its GameSpec) is enough to have it tested.
"""

from __future__ import annotations

import functools
import types
from typing import Any

import pytest
from gymnasium.spaces import Discrete
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import api_test, max_cycles_test, parallel_api_test, render_test, seed_test

from examples import new_game
from practice_bench.games import GAMES, learner_env

# PettingZoo's api_test only warns about agent names that are not <descriptor>_<number>; here the
# warning fails the test (pong_v0's "player" and "opponent" did not pass).
NAMING_WARNING = "error:We recommend agents to be named in the format <descriptor>_<number>"

CASES = [
    pytest.param(spec, dict(config), id=f"{spec.env_id}-" + "-".join(map(str, config.values())))
    for spec in (*GAMES.values(), new_game.SPEC)
    for config in spec.configurations
]


@pytest.mark.filterwarnings(NAMING_WARNING)
@pytest.mark.parametrize(("spec", "config"), CASES)
def test_api(spec: Any, config: dict) -> None:
    api_test(spec.load().env(**config), num_cycles=300)


class PlainNamesDuel(new_game.DuelEnv):
    """The template game with v0-style agent names ("left", "right")."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.possible_agents = ["left", "right"]
        self.observation_spaces = {
            name: new_game.observation_space("features") for name in ("left", "right")
        }
        self.action_spaces = {name: Discrete(2) for name in ("left", "right")}


@pytest.mark.filterwarnings(NAMING_WARNING)
def test_the_naming_filter_fails_an_env_with_plain_agent_names() -> None:
    # The filter above turns api_test's warning into an error; the same env named well passes.
    with pytest.raises(UserWarning, match="<descriptor>_<number>"):
        api_test(PlainNamesDuel(), num_cycles=10)
    api_test(new_game.DuelEnv(), num_cycles=10)


@pytest.mark.parametrize(("spec", "config"), CASES)
def test_parallel_api(spec: Any, config: dict) -> None:
    parallel_api_test(spec.load().parallel_env(**config), num_cycles=300)


@pytest.mark.parametrize(("spec", "config"), CASES)
def test_seed(spec: Any, config: dict) -> None:
    seed_test(functools.partial(spec.load().env, **config), num_cycles=300)


@pytest.mark.parametrize(("spec", "config"), CASES)
def test_max_cycles(spec: Any, config: dict) -> None:
    module = spec.load()
    configured = types.SimpleNamespace(
        env=functools.partial(module.env, **config),
        parallel_env=functools.partial(module.parallel_env, **config),
    )
    max_cycles_test(configured)


@pytest.mark.parametrize(("spec", "config"), CASES)
def test_render(spec: Any, config: dict) -> None:
    render_test(functools.partial(spec.load().env, **config))


@pytest.mark.parametrize(("spec", "config"), CASES)
def test_learner_env_passes_gymnasium_check_env(spec: Any, config: dict) -> None:
    check_env(learner_env(spec, **config), skip_render_check=True)
