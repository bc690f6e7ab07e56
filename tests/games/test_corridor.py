"""The corridor's rules, timing, episode lengths, seeding and arguments."""

from __future__ import annotations

import numpy as np
import pytest

from practice_bench.games import corridor_v1, learner_env
from practice_bench.games.corridor import BIN_X, LEFT, RIGHT, CorridorState, next_state
from practice_bench.games.corridor.state import AGENT

SHUTTLE = [RIGHT] * 7 + [LEFT] * 7  # carry the trash to the bin, walk back to the pile


def play(actions: list[int], **kwargs) -> tuple[list[np.ndarray], list[float], list[dict]]:
    env = learner_env("corridor", **kwargs)
    obs, info = env.reset(seed=0)
    observations, rewards, infos = [obs], [], [info]
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        observations.append(obs)
        rewards.append(reward)
        infos.append(info)
        if terminated or truncated:
            break
    return observations, rewards, infos


def test_the_agent_starts_at_the_pile_holding_trash() -> None:
    observations, _, _ = play([])
    assert observations[0].tolist() == [0.0, 1.0]


def test_reward_only_when_trash_reaches_the_bin_in_a_match() -> None:
    observations, rewards, infos = play(SHUTTLE + [RIGHT] * 8)
    assert rewards[6] == 1.0 and observations[7].tolist() == [7.0, 1.0]
    assert sum(rewards[:6]) == 0 and sum(rewards[7:14]) == 0
    assert rewards[20] == 1.0  # the second delivery: back at X=0 on step 14, at the bin on 21
    assert sum(rewards) == 2.0 and infos[-1]["deliveries"] == 2


def test_trash_is_dropped_the_step_after_the_bin_even_when_staying() -> None:
    state, delivered = next_state(CorridorState(6, True), RIGHT)
    assert (state.x, state.has_trash, delivered) == (7, True, True)
    stayed, delivered_again = next_state(state, RIGHT)  # pushing against the wall at X=7
    assert (stayed.x, stayed.has_trash, delivered_again) == (7, False, False)
    left, _ = next_state(state, LEFT)
    assert (left.x, left.has_trash) == (6, False)


def test_trash_is_picked_up_the_step_after_returning_to_the_pile() -> None:
    state, _ = next_state(CorridorState(1, False), LEFT)
    assert (state.x, state.has_trash) == (0, False)  # (0, no trash) is observed for one step
    moved, _ = next_state(state, RIGHT)
    assert (moved.x, moved.has_trash) == (1, True)
    stayed, _ = next_state(state, LEFT)
    assert (stayed.x, stayed.has_trash) == (0, True)


def test_walking_into_the_bin_without_trash_earns_nothing() -> None:
    state, delivered = next_state(CorridorState(BIN_X - 1, False), RIGHT)
    assert state.x == BIN_X and not delivered


def test_practice_has_the_same_dynamics_and_no_reward() -> None:
    match_obs, match_rewards, _ = play(SHUTTLE * 4, variant="match")
    practice_obs, practice_rewards, infos = play(SHUTTLE * 4, variant="practice")
    assert [o.tolist() for o in match_obs] == [o.tolist() for o in practice_obs]
    assert sum(match_rewards) >= 3 and sum(practice_rewards) == 0
    assert infos[-1]["deliveries"] == sum(match_rewards)  # practice still counts deliveries


def test_episode_lengths_are_uniform_in_45_to_50_and_terminate() -> None:
    env = corridor_v1.raw_env()
    lengths = []
    env.reset(seed=3)
    for _ in range(600):
        steps = 0
        while not env.terminations["cleaner_0"]:
            env.step(RIGHT)
            steps += 1
        assert not env.truncations["cleaner_0"]
        lengths.append(steps)
        env.reset()
    counts = np.bincount(lengths, minlength=51)[45:]
    assert set(lengths) == set(range(45, 51))
    assert counts.min() > 70  # 100 expected per length


def test_length_arguments_and_max_cycles_change_the_episode() -> None:
    env = corridor_v1.raw_env(min_length=3, max_length=3)
    env.reset(seed=0)
    for _ in range(3):
        env.step(RIGHT)
    assert env.terminations["cleaner_0"] and env.infos["cleaner_0"]["episode_length"] == 3
    capped = corridor_v1.raw_env(max_cycles=10)
    capped.reset(seed=0)
    for _ in range(10):
        capped.step(RIGHT)
    assert capped.truncations["cleaner_0"] and not capped.terminations["cleaner_0"]


def test_same_seed_same_lengths() -> None:
    def lengths(seed: int) -> list[int]:
        env = corridor_v1.raw_env()
        env.reset(seed=seed)
        drawn = [env.game.length]
        for _ in range(20):
            env.reset()
            drawn.append(env.game.length)
        return drawn

    assert lengths(5) == lengths(5)
    assert lengths(5) != lengths(6)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"variant": "scrimmage"}, r"variant='scrimmage' is not allowed; choose one of \['match'"),
        ({"min_length": 0}, "min_length=0 is not allowed; it must be an integer >= 1"),
        ({"max_length": 40}, "max_length=40 is not allowed; it must be an integer >= 45"),
    ],
)
def test_bad_arguments_are_named(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        corridor_v1.raw_env(**kwargs)


def test_actions_out_of_range_name_the_allowed_ones() -> None:
    env = corridor_v1.env()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"allowed actions: 0 \(left\), 1 \(right\)"):
        env.step(2)


def test_frames_show_the_agent_and_the_variant() -> None:
    env = corridor_v1.raw_env(render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    env.step(RIGHT)
    moved = env.render()
    assert first.shape == (48, 256, 3) and first.dtype == np.uint8
    assert not np.array_equal(first, moved)
    practice = corridor_v1.raw_env(variant="practice", render_mode="rgb_array")
    practice.reset(seed=0)
    assert not np.array_equal(first, practice.render())


# -- the reference player ------------------------------------------------------------------------


def best_deliveries(length: int) -> int:
    """The most deliveries any policy makes in an episode of ``length`` steps, by dynamic
    programming over every state and step left (the rules are deterministic)."""
    states = [CorridorState(x, trash) for x in range(BIN_X + 1) for trash in (False, True)]
    best = dict.fromkeys(((s.x, s.has_trash) for s in states), 0)  # 0 steps left
    for _ in range(length):
        best = {
            (s.x, s.has_trash): max(
                delivered + best[(after.x, after.has_trash)]
                for after, delivered in (next_state(s, action) for action in (LEFT, RIGHT))
            )
            for s in states
        }
    return best[(0, True)]


def shuttle_return(length: int) -> float:
    env = learner_env("corridor", min_length=length, max_length=length)
    env.reset(seed=0)
    shuttle = corridor_v1.reference_policy()
    shuttle.reset(np.random.default_rng(0))
    total, done = 0.0, False
    while not done:
        _, reward, terminated, truncated, _ = env.step(shuttle(env.aec.game_state, env.agent))
        total += reward
        done = terminated or truncated
    return total


def test_the_shuttle_is_optimal_and_expects_3_33_deliveries() -> None:
    """Exact enumeration of the episode lengths 45..50 (each equally likely): the shuttle makes
    as many deliveries as the best policy at every length, 10/3 on average."""
    lengths = range(45, 51)
    returns = [shuttle_return(length) for length in lengths]
    assert returns == [best_deliveries(length) for length in lengths] == [3, 3, 3, 3, 4, 4]
    assert np.mean(returns) == pytest.approx(10 / 3)
    assert [shuttle_return(length) for length in (7, 20, 21, 35)] == [1, 1, 2, 3]


def test_the_shuttle_plays_only_the_cleaner() -> None:
    with pytest.raises(ValueError, match=f"the shuttle plays {AGENT!r}"):
        corridor_v1.Shuttle()(CorridorState(0, True), "nobody")
