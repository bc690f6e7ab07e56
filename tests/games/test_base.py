"""The shared AEC adapter and learner view, on the template game with hand-checkable rules
(examples/new_game.py), and on the corridor, whose rewards and episode lengths vary, for
Gymnasium's vector wrappers."""

from __future__ import annotations

import functools
import types

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from gymnasium.wrappers.vector import RecordEpisodeStatistics
from pettingzoo.test import api_test, max_cycles_test, parallel_api_test, seed_test

from examples import new_game
from examples.new_game import SPEC, CoinPolicy
from practice_bench.games import learner_env, learner_vector_env
from practice_bench.games.corridor import LEFT, RIGHT


def test_the_template_game_passes_pettingzoo_tests() -> None:
    api_test(new_game.env(), num_cycles=200)
    parallel_api_test(new_game.parallel_env(), num_cycles=200)
    seed_test(new_game.env, num_cycles=100)
    # A game that cannot end within max_cycles_test's four cycles, as that test requires.
    endless = types.SimpleNamespace(
        env=functools.partial(new_game.env, target=10**6),
        parallel_env=functools.partial(new_game.parallel_env, target=10**6),
    )
    max_cycles_test(endless)


def test_rewards_arrive_after_the_cycle_and_accumulate_per_agent() -> None:
    env = new_game.raw_env(target=100)
    env.reset(seed=1)
    env.step(1)  # left acts: nothing is assigned until the cycle completes
    assert env.rewards == {"left_0": 0.0, "right_0": 0.0}
    assert env.agent_selection == "right_0"
    env.step(0)  # right acts: the cycle completes, left gains 1
    assert env.rewards == {"left_0": 1.0, "right_0": -1.0}
    assert env._cumulative_rewards == {"left_0": 1.0, "right_0": -1.0}
    assert env.last()[1] == 1.0  # it is left's turn, and it reads its reward
    env.step(1)
    assert env._cumulative_rewards["left_0"] == 0.0  # reset once left acted
    assert env._cumulative_rewards["right_0"] == -1.0  # right has not acted since


def test_public_accessors_read_the_cumulative_reward_and_the_game_state() -> None:
    env = new_game.raw_env(target=100, max_cycles=9)
    env.reset(seed=1)
    env.step(1)
    env.step(0)
    assert env.cumulative_reward("left_0") == env.last()[1] == 1.0
    assert env.cumulative_reward("right_0") == -1.0
    assert env.game_state is env.game.state and env.game_state.cycle == 1
    assert learner_env(SPEC, max_cycles=9).max_cycles == 9


def test_termination_then_dead_steps_remove_every_agent() -> None:
    env = new_game.raw_env(target=1)
    env.reset(seed=0)
    start = env.game.state.score
    env.step(1)
    env.step(0)
    assert env.game.state.score == start + 1
    assert all(env.terminations.values()) and not any(env.truncations.values())
    with pytest.raises(ValueError, match="only valid action is None"):
        env.step(1)
    env.step(None)
    env.step(None)
    assert env.agents == []


def test_max_cycles_truncates_exactly() -> None:
    env = new_game.raw_env(target=10**6, max_cycles=7)
    env.reset(seed=0)
    for _ in range(6):
        env.step(0)
        env.step(0)
    assert not any(env.truncations.values())
    env.step(0)
    env.step(0)
    assert all(env.truncations.values()) and not any(env.terminations.values())


@pytest.mark.parametrize("action", [2, -1, 0.5, "1", None])
def test_bad_actions_name_the_value_and_the_allowed_ones(action: object) -> None:
    for env in (new_game.raw_env(), new_game.env()):
        env.reset(seed=0)
        with pytest.raises(
            ValueError, match=r"out of range; allowed actions: 0 \(zero\), 1 \(one\)"
        ):
            env.step(action)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"max_cycles": 0}, "max_cycles=0"), ({"render_mode": "ansi"}, "render_mode='ansi'")],
)
def test_bad_constructor_arguments(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        new_game.raw_env(**kwargs)


def test_learner_env_passes_check_env_and_reads_cycle_rewards() -> None:
    env = learner_env(SPEC, target=5)
    check_env(env)
    env = learner_env(SPEC, policies={"right_0": CoinPolicy(p=0.0)}, target=3)
    env.reset(seed=0)
    _, reward, *_ = env.step(1)
    assert reward == 1.0  # the opponent always plays 0, so every 1 scores


def test_learner_env_replays_under_a_seed_and_policies_draw_from_it() -> None:
    def trace(seed: int) -> list[float]:
        env = learner_env(SPEC, target=10**6)
        env.reset(seed=seed)
        return [env.step(1)[1] for _ in range(40)]

    assert trace(3) == trace(3)
    assert trace(3) != trace(4)


def test_learner_env_rejects_unknown_agents_and_policies() -> None:
    with pytest.raises(ValueError, match="agent 'nobody' is not in this env"):
        learner_env(SPEC, agent="nobody")
    with pytest.raises(ValueError, match="not another agent"):
        learner_env(SPEC, policies={"left_0": CoinPolicy()})


def test_learner_env_can_play_the_other_side() -> None:
    env = learner_env(SPEC, agent="right_0", policies={"left_0": CoinPolicy(p=1.0)}, target=10**6)
    env.reset(seed=0)
    assert env.step(0)[1] == -1.0  # left always plays 1; right playing 0 loses a point


def test_vector_env_autoresets_in_the_same_step() -> None:
    vec = learner_vector_env(SPEC, num_envs=3, policies={"right_0": CoinPolicy(p=0.0)}, target=2)
    assert isinstance(vec, SyncVectorEnv)
    assert vec.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    obs, _ = vec.reset(seed=10)
    assert obs.shape == (3, 2)
    finished = np.zeros(3, dtype=bool)
    for _ in range(3):
        obs, rewards, terminations, truncations, infos = vec.step(np.ones(3, dtype=np.int64))
        assert (rewards == 1.0).all()
        if "_final_obs" in infos:
            done = infos["_final_obs"]
            finished |= done
            final_obs = np.stack(infos["final_obs"][done])  # Gymnasium keeps one obs per copy
            assert (final_obs[:, 0] >= 2).all()  # the last obs shows the target
            assert (infos["final_info"]["score"][done] >= 2).all()
            assert (obs[done][:, 1] == 0).all()  # the returned obs starts a new episode
            assert (terminations == done).all() and not truncations.any()
    assert finished.all()


def test_vector_env_copies_get_their_own_policies() -> None:
    policy = CoinPolicy(p=0.0)
    vec = learner_vector_env(SPEC, num_envs=2, policies={"right_0": policy})
    copies = [copy.policies["right_0"] for copy in vec.envs]
    assert policy not in copies and copies[0] is not copies[1]


def test_gymnasiums_episode_statistics_wrapper_reports_the_summed_rewards() -> None:
    vec = RecordEpisodeStatistics(learner_vector_env("corridor", num_envs=2))
    obs, _ = vec.reset(seed=3)
    returns, lengths, episodes = np.zeros(2), np.zeros(2, dtype=np.int64), 0
    while episodes < 4:
        # Carry the trash right to the bin, walk back left: a delivery every 14 steps.
        actions = np.where(obs[:, 1] == 1.0, RIGHT, LEFT)
        obs, rewards, terminations, truncations, infos = vec.step(actions)
        returns += rewards
        lengths += 1
        if "episode" in infos:
            done = infos["_episode"]
            assert ((terminations | truncations) == done).all()
            np.testing.assert_array_equal(infos["episode"]["r"][done], returns[done])
            np.testing.assert_array_equal(infos["episode"]["l"][done], lengths[done])
            lengths_drawn = infos["final_info"]["episode_length"][done]
            np.testing.assert_array_equal(infos["episode"]["l"][done], lengths_drawn)
            assert (returns[done] >= 3).all()
            returns[done], lengths[done] = 0.0, 0
            episodes += int(done.sum())


def test_vector_env_seeds_each_env_differently_and_reproducibly() -> None:
    def run(seed: int) -> np.ndarray:
        vec = learner_vector_env(SPEC, num_envs=4, target=10**6)
        vec.reset(seed=seed)
        return np.stack([vec.step(np.ones(4, dtype=np.int64))[1] for _ in range(30)])

    first = run(5)
    np.testing.assert_array_equal(first, run(5))
    assert not all(np.array_equal(first[:, 0], first[:, i]) for i in range(1, 4))


def test_vector_env_rejects_bad_sizes() -> None:
    with pytest.raises(ValueError, match="num_envs=0"):
        learner_vector_env(SPEC, num_envs=0)


def test_rgb_array_render_returns_the_game_frame() -> None:
    env = new_game.raw_env(render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (4, 4, 3) and frame.dtype == np.uint8
