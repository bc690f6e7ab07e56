"""Every example trains a few thousand steps, and each ecosystem library takes the games as is.

These need the heavy libraries of the ``examples`` extra (``make test-examples`` installs them and
runs ``pytest -m examples``); each test skips, naming the library, where one is missing. They are
``slow`` too, so that ``make test`` (``-m "not slow"``) never runs them.
"""

from __future__ import annotations

import pytest

pytestmark = [pytest.mark.examples, pytest.mark.slow]


def need(module: str, extra: str = "examples") -> None:
    pytest.importorskip(module, reason=f"{module} is not installed (pip install '.[{extra}]')")


def test_sb3_mlp_policy_trains_on_the_feature_view() -> None:
    need("stable_baselines3")
    from examples import sb3_learner_view

    result = sb3_learner_view.main("mlp", steps=2048)
    assert result["timesteps"] == 2048 and result["observation_shape"] == (6,)
    assert result["episodes"] > 0  # matches to 3 points end within the run
    again = sb3_learner_view.main("mlp", steps=2048)
    other = sb3_learner_view.main("mlp", steps=2048, seed=1)
    assert again == result and other != result  # the seed fixes the run, and matters


def test_sb3_cnn_policy_takes_the_pixels_as_they_are() -> None:
    need("stable_baselines3")
    from examples import sb3_learner_view

    result = sb3_learner_view.main("cnn", steps=1024)
    # (84, 84, 1) frames, stacked on the last axis to (84, 84, 4), moved first by SB3 for NatureCNN.
    assert result["timesteps"] == 1024 and result["observation_shape"] == (4, 84, 84)
    with pytest.raises(ValueError, match="policy='rnn' is not allowed"):
        sb3_learner_view.main("rnn", steps=1)


def test_cleanrl_style_ppo_trains_on_the_padded_and_indicated_pacman_match() -> None:
    need("supersuit")
    from examples import cleanrl_ppo_supersuit

    result = cleanrl_ppo_supersuit.main(steps=3072)
    assert result["agent_steps"] == 3072 and result["actions"] == 5  # ghosts padded to pacman's 5
    assert result["observation_shape"] == (11, 20, 9)  # 7 channels + "pacman" and "ghost"
    assert result["episodes"] > 0
    assert cleanrl_ppo_supersuit.main(steps=3072) == result
    assert cleanrl_ppo_supersuit.main(steps=3072, seed=1) != result


def test_supersuit_needs_the_padding_for_a_match_and_stacks_channels_last() -> None:
    need("supersuit")
    import supersuit

    from practice_bench.games import pacman_v1

    with pytest.raises(AssertionError, match="action spaces not consistent"):
        supersuit.pettingzoo_env_to_vec_env_v1(pacman_v1.parallel_env(obs_type="features"))
    stacked = supersuit.frame_stack_v1(pacman_v1.parallel_env(obs_type="features"), 4)
    assert stacked.observation_space("pacman_0").shape == (11, 20, 28)  # 4 frames of 7 channels
    observations, _ = stacked.reset(seed=0)
    assert observations["ghost_1"].shape == (11, 20, 28)
    pixels = supersuit.frame_stack_v1(pacman_v1.parallel_env(), 4)
    assert pixels.observation_space("pacman_0").shape == (42, 75, 4)


def test_self_play_refreshes_the_opponent_from_the_learner() -> None:
    need("stable_baselines3")
    from examples import selfplay_pong

    result = selfplay_pong.main(steps=2048, refresh=512)
    assert result["timesteps"] == 2048 and result["episodes"] > 0
    assert result["snapshots"] == 4  # one every 512 steps
    assert selfplay_pong.main(steps=2048, refresh=1024)["snapshots"] == 2


def test_rllib_trains_a_policy_per_paddle_through_pettingzoo_env() -> None:
    need("ray.rllib", "rllib")
    need("tree", "rllib")  # dm-tree: what ray[default] lacks and ray[rllib] brings
    from examples import rllib_pettingzoo

    result = rllib_pettingzoo.main(iterations=2, batch=1000)
    assert result["env_steps"] == 2000 and result["policies"] == ["player_0", "player_1"]


def test_torchrl_groups_the_agents_by_name_and_takes_every_info() -> None:
    need("torchrl")
    from examples import torchrl_pettingzoo

    result = torchrl_pettingzoo.main(steps=2000)
    assert result["env_steps"] == 2000
    assert result["groups"] == {"pacman": ["pacman_0"], "ghost": ["ghost_0", "ghost_1"]}
    assert result["episodes"] > 0
    spec = torchrl_pettingzoo.make_env().observation_spec
    assert spec["pacman", "info", "outcome"].dtype.is_floating_point  # a number, not a string


def test_benchmarl_runs_mappo_on_the_custom_task() -> None:
    need("benchmarl")
    from examples import benchmarl_task

    result = benchmarl_task.main(steps=2000)
    assert result["frames"] == 2000 and result["iterations"] == 2
    assert result["groups"] == {"pacman": ["pacman_0"], "ghost": ["ghost_0", "ghost_1"]}
