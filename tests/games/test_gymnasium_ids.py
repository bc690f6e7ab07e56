"""The learner views in Gymnasium's registry: make, make_vec and the "module:id" form."""

from __future__ import annotations

import importlib
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import practice_bench.games
from practice_bench.games import GAMES, LearnerEnv, learner_env

IDS = [
    pytest.param(spec, variant, id=spec.gymnasium_id(variant))
    for spec in GAMES.values()
    for variant in ("match", "practice")
]


def test_the_ids_follow_gymnasiums_naming() -> None:
    assert GAMES["pong"].gymnasium_id("match") == "practice_bench/PongMatch-v1"
    assert GAMES["pacman"].gymnasium_id("practice") == "practice_bench/PacmanPractice-v1"
    assert GAMES["corridor"].gymnasium_id("match") == "practice_bench/CorridorMatch-v1"
    ours = sorted(env_id for env_id in gymnasium.registry if env_id.startswith("practice_bench/"))
    assert ours == sorted(
        spec.gymnasium_id(v) for spec in GAMES.values() for v in ("match", "practice")
    )
    with pytest.raises(ValueError, match="variant='friendly' is not allowed"):
        GAMES["pong"].gymnasium_id("friendly")


@pytest.mark.parametrize(("spec", "variant"), IDS)
def test_make_builds_the_learner_view_of_that_variant(spec, variant: str) -> None:
    env = gymnasium.make(spec.gymnasium_id(variant))
    assert isinstance(env.unwrapped, LearnerEnv) and env.unwrapped.game_kwargs["variant"] == variant
    direct = learner_env(spec.name, variant=variant)
    assert env.observation_space == direct.observation_space
    assert env.action_space == direct.action_space
    first, _ = env.reset(seed=3)
    np.testing.assert_array_equal(first, direct.reset(seed=3)[0])
    # What make builds passes Gymnasium's own checker, render modes included (make gave it a spec).
    check_env(gymnasium.make(spec.gymnasium_id(variant)).unwrapped)


def test_make_passes_the_game_and_learner_arguments_on() -> None:
    env = gymnasium.make("practice_bench/PongMatch-v1", obs_type="features", points_to_win=1)
    assert env.observation_space.shape == (6,)
    env.reset(seed=0)
    rewards = []
    done = False
    while not done:
        _, reward, terminated, truncated, _ = env.step(0)
        rewards.append(reward)
        done = terminated or truncated
    assert terminated and abs(sum(rewards)) == 1.0  # one point ends it
    other_side = gymnasium.make("practice_bench/PongMatch-v1", opponent="agent", agent="player_1")
    assert other_side.unwrapped.agent == "player_1"
    frame = gymnasium.make("practice_bench/CorridorMatch-v1", render_mode="rgb_array")
    frame.reset(seed=0)
    assert frame.render().shape == (48, 256, 3)


def test_the_id_fixes_the_variant() -> None:
    with pytest.raises(ValueError, match="its id fixes the variant") as error:
        gymnasium.make("practice_bench/PongMatch-v1", variant="practice")
    assert "practice_bench/PongPractice-v1" in str(error.value)


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_make_vec_steps_copies(mode: str) -> None:
    vec = gymnasium.make_vec(
        "practice_bench/PacmanMatch-v1", num_envs=2, vectorization_mode=mode, obs_type="features"
    )
    try:
        obs, _ = vec.reset(seed=0)
        assert obs.shape == (2, 11, 20, 7)
        ended = 0
        for _ in range(120):
            obs, rewards, terminations, truncations, infos = vec.step(np.zeros(2, dtype=np.int64))
            ended += int((terminations | truncations).sum())
        assert ended > 0 and rewards.shape == (2,)
        assert infos["outcome"].dtype.kind == "i"  # numbers stack into arrays
    finally:
        vec.close()


def test_the_module_prefix_registers_before_making() -> None:
    # Scripts that take only an id (CleanRL's) can name the package that registers it.
    env = gymnasium.make("practice_bench.games:practice_bench/CorridorPractice-v1")
    assert env.unwrapped.game_kwargs["variant"] == "practice"


def test_registering_again_changes_nothing_and_warns_nothing() -> None:
    before = {env_id: gymnasium.spec(env_id) for env_id in gymnasium.registry}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        importlib.reload(practice_bench.games)
        for spec in practice_bench.games.BUILT_IN_GAMES:
            practice_bench.games.register_game(spec)
    assert {env_id: gymnasium.spec(env_id) for env_id in gymnasium.registry} == before
