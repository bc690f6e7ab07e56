"""The conventions other libraries rely on: image layouts, numeric infos, Gymnasium's wrappers.

The libraries themselves run in tests/examples (behind the ``examples`` marker); these tests hold
the games to what those libraries assume, with nothing but Gymnasium and PettingZoo.
"""

from __future__ import annotations

import numbers

import gymnasium
import numpy as np
import pytest
from gymnasium.wrappers import FrameStackObservation
from gymnasium.wrappers.vector import RecordEpisodeStatistics

import practice_bench.games  # noqa: F401  (registers the Gymnasium ids)
from practice_bench.games import GAMES, learner_vector_env
from practice_bench.games.pacman.observation import PACMAN_CHANNEL

CASES = [
    pytest.param(spec, dict(config), id=f"{spec.env_id}-" + "-".join(map(str, config.values())))
    for spec in GAMES.values()
    for config in spec.configurations
]


@pytest.mark.parametrize(
    ("game", "kwargs", "shape"),
    [
        ("pong", {}, (84, 84, 1)),
        ("pong", {"variant": "practice"}, (84, 84, 1)),
        ("pacman", {}, (42, 75, 1)),
        ("pacman", {"layout": "small"}, (42, 75, 1)),
    ],
)
def test_pixels_are_images_with_the_channel_last(game: str, kwargs: dict, shape: tuple) -> None:
    space = GAMES[game].load().raw_env(**kwargs).observation_space(GAMES[game].learner_agent)
    assert space.shape == shape and space.dtype == np.uint8
    assert (space.low == 0).all() and (space.high == 255).all()
    sb3 = pytest.importorskip("stable_baselines3.common.preprocessing")
    assert sb3.is_image_space(space)  # what SB3's CnnPolicy asks of a space


def test_pacmans_feature_grid_has_its_channels_last() -> None:
    env = GAMES["pacman"].load().raw_env(obs_type="features")
    env.reset(seed=0)
    grid = env.observe("pacman_0")
    assert grid.shape == (env.layout.height, env.layout.width, 7)
    np.testing.assert_array_equal(grid[..., 0], env.layout.walls)  # channel 0: the walls
    assert grid[..., 3].sum() == 1.0  # channel 3: pacman, at one cell
    row, column = divmod(env.game_state.pacman, env.layout.width)
    assert PACMAN_CHANNEL == 3 and grid[row, column, PACMAN_CHANNEL] == 1.0


def test_gymnasiums_frame_stack_adds_a_leading_axis_to_the_image() -> None:
    env = FrameStackObservation(gymnasium.make("practice_bench/PongMatch-v1"), stack_size=4)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (4, 84, 84, 1) and env.observation_space.contains(obs)


def _is_numeric(value: object) -> bool:
    if isinstance(value, np.ndarray):
        return value.dtype.kind in "biuf"
    return isinstance(value, numbers.Number | np.bool_)


@pytest.mark.parametrize(("spec", "config"), CASES)
def test_every_info_value_is_a_number_or_a_numeric_array(spec, config: dict) -> None:
    # TorchRL's PettingZooWrapper turns infos into tensors, and a string breaks it.
    env = spec.load().raw_env(**config, max_cycles=60)
    rng = np.random.default_rng(0)
    seen = episodes = 0
    while seen < 200:  # a few episodes, ends included
        env.reset(seed=episodes)
        episodes += 1
        while env.agents:
            agent = env.agent_selection
            for name, value in env.infos[agent].items():
                assert _is_numeric(value), f"{spec.env_id} info {name!r} = {value!r}"
            seen += 1
            done = env.terminations[agent] or env.truncations[agent]
            env.step(None if done else int(rng.integers(env.action_space(agent).n)))


def test_pacmans_outcome_is_an_int_with_documented_names() -> None:
    module = GAMES["pacman"].load()
    assert [(o.name, int(o)) for o in module.Outcome] == [
        ("PLAYING", 0),
        ("CLEARED", 1),
        ("CAUGHT", 2),
    ]
    assert all(f"{int(o)} {o.name.lower()}" in module.__doc__ for o in module.Outcome)


def test_record_episode_statistics_wraps_the_vector_view_of_a_two_sided_match() -> None:
    # The row: the vector view's infos must leave "episode" to the wrapper.
    vec = RecordEpisodeStatistics(
        learner_vector_env("pong", num_envs=2, obs_type="features", points_to_win=1)
    )
    vec.reset(seed=0)
    episodes = 0
    for _ in range(2000):
        _, _, terminations, truncations, infos = vec.step(np.zeros(2, dtype=np.int64))
        if "episode" in infos:
            done = infos["_episode"]
            assert ((terminations | truncations) == done).all()
            assert (np.abs(infos["episode"]["r"][done]) == 1.0).all()  # one point, won or lost
            episodes += int(done.sum())
        if episodes >= 2:
            break
    assert episodes >= 2


def test_the_pettingzoo_pin_admits_the_versions_that_pass() -> None:
    # 1.27 and 1.28 pass this whole test suite (1.28 checked in a separate environment).
    from importlib.metadata import requires, version

    from packaging.requirements import Requirement

    (pin,) = [
        Requirement(line)
        for line in requires("practice-bench") or []
        if line.startswith("pettingzoo")
    ]
    assert {"1.27.0", "1.28.0"} <= set(pin.specifier.filter(["1.26.1", "1.27.0", "1.28.0"]))
    assert version("pettingzoo") in pin.specifier
