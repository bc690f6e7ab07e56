"""pong_v1's dynamics on the pymunk space: returns, reflections, scoring, bounds, determinism."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from practice_bench.games import pong_v1
from practice_bench.games.pong import constants, rules
from practice_bench.games.pong.constants import (
    BALL_RADIUS,
    COURT_HEIGHT,
    COURT_WIDTH,
    MAX_BALL_SPEED,
    PADDLE_MAX_Y,
    PADDLE_MIN_Y,
    PLAYER_X,
    SERVE_SPEED,
)
from practice_bench.games.pong.rules import PongGame

STAY = constants.STAY


def play_until(env: pong_v1.raw_env, done: Callable[[PongGame], bool], limit: int = 200) -> None:
    """Step every agent with "stay" until ``done(game)``; fail after ``limit`` cycles."""
    for _ in range(limit):
        for _agent in env.possible_agents:
            env.step(STAY)
        if done(env.game):
            return
    raise AssertionError("the awaited event did not happen")


def returned_velocity(offset: float) -> tuple[float, float]:
    """The ball's velocity after a flat ball meets the still player paddle at ``offset``."""
    env = pong_v1.raw_env(variant="practice", obs_type="features")
    env.reset(seed=0)
    ball_y = 60.0 + offset * constants.PADDLE_REACH
    env.game.place(ball=(110.0, ball_y, SERVE_SPEED, 0.0), player_y=60.0)
    play_until(env, lambda game: game.state.player_hits == 1)
    state = env.game.state
    return state.ball_vx, state.ball_vy


def test_where_on_the_paddle_changes_the_return() -> None:
    centre = returned_velocity(0.0)
    upper = returned_velocity(-0.45)
    lower = returned_velocity(0.45)
    edge = returned_velocity(0.9)
    assert centre == pytest.approx((-SERVE_SPEED, 0.0))
    assert upper[1] < 0 < lower[1]  # the ball leaves towards the side it was hit with
    assert abs(edge[1] / edge[0]) > abs(lower[1] / lower[0]) > 0  # steeper off the edge ...
    assert math.hypot(*edge) > math.hypot(*lower) > math.hypot(*centre)  # ... and faster
    # What the space does is exactly the rule, since nothing else touches the ball.
    assert edge == pytest.approx(
        rules.paddle_return(60.0 + 0.9 * constants.PADDLE_REACH, 60.0, -1.0)
    )


@pytest.mark.parametrize("height", [20.0, 45.0, 60.0, 95.0])
@pytest.mark.parametrize("vy", [-50.0, 0.0, 35.0])
def test_the_practice_wall_reflects_mirror_like_at_unchanged_speed(
    height: float, vy: float
) -> None:
    env = pong_v1.raw_env(variant="practice", obs_type="features")
    env.reset(seed=0)
    vx = -math.sqrt(SERVE_SPEED**2 - vy**2)
    env.game.place(ball=(40.0, height, vx, vy))
    play_until(env, lambda game: game.state.wall_bounces == 1)
    state = env.game.state
    # Wherever it hits, the angle of reflection equals the angle of incidence.
    assert (state.ball_vx, state.ball_vy) == (-vx, vy)
    assert math.hypot(state.ball_vx, state.ball_vy) == pytest.approx(SERVE_SPEED)
    assert (state.ball_vx, state.ball_vy) == tuple(env.game.ball.velocity)


@pytest.mark.parametrize("variant", ["match", "practice"])
def test_top_and_bottom_walls_reflect_mirror_like(variant: str) -> None:
    env = pong_v1.raw_env(variant=variant, opponent="agent" if variant == "match" else None)
    env.reset(seed=0)
    env.game.place(ball=(80.0, 30.0, 40.0, -90.0))
    play_until(env, lambda game: game.state.ball_vy > 0)
    assert (env.game.state.ball_vx, env.game.state.ball_vy) == (40.0, 90.0)
    env.game.place(ball=(80.0, 90.0, -40.0, 90.0))
    play_until(env, lambda game: game.state.ball_vy < 0)
    assert (env.game.state.ball_vx, env.game.state.ball_vy) == (-40.0, -90.0)


def test_a_ball_past_the_player_scores_for_the_opponent_and_a_serve_follows() -> None:
    env = pong_v1.raw_env(obs_type="features")
    env.reset(seed=0)
    state = env.game.state
    env.game.place(ball=(140.0, 100.0, SERVE_SPEED, 0.0), player_y=PADDLE_MIN_Y)
    rewards = []
    for _ in range(10):
        env.step(STAY)
        rewards.append(env.rewards["player_0"])
    assert rewards.count(-1.0) == 1 and rewards.count(0.0) == 9
    assert (state.player_score, state.opponent_score) == (0, 1)
    assert env.infos["player_0"]["misses"] == 1 and env.infos["player_0"]["opponent_score"] == 1
    assert state.rallies == 2  # the first serve and the one after the point


def test_a_ball_past_the_opponent_scores_for_the_player() -> None:
    env = pong_v1.raw_env(opponent="agent", obs_type="features")
    env.reset(seed=0)
    env.game.place(ball=(20.0, 100.0, -SERVE_SPEED, 0.0), opponent_y=PADDLE_MIN_Y)
    play_until(env, lambda game: game.state.player_score == 1)
    assert env.rewards == {"player_0": 1.0, "player_1": -1.0}
    assert env.infos["player_1"] == env.game.info("player_1")
    assert env.infos["player_1"]["misses"] == 1 and env.infos["player_0"]["score"] == 1


def test_practice_counts_misses_and_hits_but_never_rewards() -> None:
    env = pong_v1.raw_env(variant="practice", obs_type="features")
    env.reset(seed=0)
    env.game.place(ball=(140.0, 100.0, SERVE_SPEED, 0.0), player_y=PADDLE_MIN_Y)
    play_until(env, lambda game: game.state.opponent_score == 1)
    env.game.place(ball=(110.0, 60.0, SERVE_SPEED, 0.0), player_y=60.0)
    play_until(env, lambda game: game.state.player_hits == 1)
    info = env.infos["player_0"]
    assert info["misses"] == 1 and info["hits"] == 1 and info["rallies"] == 2
    assert set(info) == {"hits", "misses", "rallies", "longest_rally", "wall_bounces"}
    assert env._cumulative_rewards["player_0"] == 0.0 and env.rewards["player_0"] == 0.0


def test_the_match_terminates_when_a_side_reaches_points_to_win() -> None:
    env = pong_v1.raw_env(obs_type="features", points_to_win=3)
    env.reset(seed=4)
    total = 0.0
    for _ in range(5000):
        env.step(constants.UP)
        total += env.rewards["player_0"]
        if env.terminations["player_0"]:
            break
    state = env.game.state
    assert max(state.player_score, state.opponent_score) == 3
    assert total == state.player_score - state.opponent_score
    assert not env.truncations["player_0"]
    env.step(None)  # the dead step removes the agent
    assert env.agents == []


def test_practice_is_truncated_by_max_cycles_and_never_terminates() -> None:
    env = pong_v1.raw_env(variant="practice", max_cycles=120)
    env.reset(seed=0)
    for _ in range(119):
        env.step(STAY)
        assert not env.truncations["player_0"] and not env.terminations["player_0"]
    env.step(STAY)
    assert env.truncations["player_0"] and not env.terminations["player_0"]
    assert env.game.state.opponent_score > 0  # balls were missed, and still no termination


def test_default_episode_limits() -> None:
    assert pong_v1.raw_env().max_cycles == 27_000
    assert pong_v1.raw_env(variant="practice").max_cycles == 3_000


def check_in_bounds(game: PongGame) -> None:
    state = game.state
    assert 0.0 <= state.ball_x <= COURT_WIDTH, state
    assert 0.0 < state.ball_y < COURT_HEIGHT, state
    assert math.hypot(state.ball_vx, state.ball_vy) <= MAX_BALL_SPEED + 1e-9, state
    for y in (state.player_y, state.opponent_y):
        assert PADDLE_MIN_Y - 1e-9 <= y <= PADDLE_MAX_Y + 1e-9, state


def returns_so_far(game: PongGame) -> int:
    state = game.state
    return state.player_hits + state.opponent_hits + state.wall_bounces


def bounce_until(returns: int, variant: str, seed: int) -> int:
    """Two ScriptedCPUs (or one and the wall) rally until ``returns`` returns; checks every
    decision that everything stays in bounds and the observation in its space."""
    kwargs = {"opponent": "agent"} if variant == "match" else {}
    env = pong_v1.raw_env(variant=variant, obs_type="features", max_cycles=10**7, **kwargs)
    policies = pong_v1.default_policies(env)
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    for policy in policies.values():
        policy.reset(rng)
    game = env.game
    decisions = 0
    earlier_episodes = 0
    while earlier_episodes + returns_so_far(game) < returns:
        state = game.state
        for agent in env.possible_agents:
            # A random move now and then varies where balls meet the paddles.
            action = policies[agent](state, agent) if rng.random() < 0.9 else int(rng.integers(3))
            env.step(action)
        decisions += 1
        check_in_bounds(game)
        assert env.observation_space("player_0").contains(env.observe("player_0"))
        if decisions % 97 == 0:  # the state's velocity is the body's, never read back from it
            assert (state.ball_vx, state.ball_vy) == tuple(game.ball.velocity)
        if env.terminations["player_0"]:
            earlier_episodes += returns_so_far(game)
            env.reset()
            game = env.game
    return decisions


@pytest.mark.parametrize("variant", ["match", "practice"])
def test_many_seeded_bounces_stay_in_bounds(variant: str) -> None:
    assert bounce_until(2_000, variant, seed=7) > 2_000


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["match", "practice"])
def test_ten_thousand_seeded_bounces_stay_in_bounds(variant: str) -> None:
    for seed in range(3):
        bounce_until(10_000, variant, seed=seed)


def test_the_ball_never_reaches_inside_a_paddle_it_returned() -> None:
    env = pong_v1.raw_env(variant="practice", obs_type="features")
    env.reset(seed=0)
    env.game.place(ball=(120.0, 61.0, 1.6 * SERVE_SPEED, 0.0), player_y=60.0)
    xs = []
    for _ in range(12):
        env.step(STAY)
        xs.append(env.game.state.ball_x)
    assert env.game.state.player_hits == 1
    assert max(xs) < PLAYER_X - BALL_RADIUS  # the contact is caught at the paddle's face


def trajectory(seed: int | None, cycles: int = 400, **kwargs: object) -> list[tuple]:
    env = pong_v1.env(**kwargs)
    env.reset(seed=seed)
    actions = np.random.default_rng(99).integers(0, 3, size=cycles * 2)
    steps = []
    for action in actions:
        agent = env.agent_selection
        obs, reward, terminated, truncated, info = env.last()
        steps.append((agent, obs.tobytes(), reward, terminated, truncated, sorted(info.items())))
        if terminated or truncated:
            break
        env.step(int(action))
    return steps


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"opponent": "agent", "obs_type": "features"}, {"variant": "practice"}],
    ids=["match-cpu", "match-agent", "practice"],
)
def test_a_seed_fixes_the_episode_and_other_seeds_differ(kwargs: dict) -> None:
    assert trajectory(3, **kwargs) == trajectory(3, **kwargs)
    assert trajectory(3, **kwargs) != trajectory(4, **kwargs)


def test_resets_without_a_seed_continue_the_seeded_generator() -> None:
    def two_episodes() -> tuple[tuple[float, ...], tuple[float, ...]]:
        env = pong_v1.raw_env(obs_type="features")
        env.reset(seed=11)
        first = tuple(env.observe("player_0"))
        env.reset()
        return first, tuple(env.observe("player_0"))

    first, second = two_episodes()
    assert first != second  # a new serve
    assert two_episodes() == (first, second)
