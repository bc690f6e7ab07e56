"""The scripted CPU: a random player loses nearly every point to it, and a good player beats it.

Both claims are statistical, so they are measured over many matches, each with its own seed:
the same seeds give the same matches, so the figures below are fixed, not flaky.
"""

from __future__ import annotations

import numpy as np
import pytest

from practice_bench.games import learner_env, pong_v1
from practice_bench.games.aec_env import ScriptedPolicy, UniformRandomPlayer
from practice_bench.games.pong import AimingPlayer, ScriptedCPU
from practice_bench.games.pong.constants import DOWN, STAY, UP
from practice_bench.games.pong.state import PLAYER, PongState

MATCHES = 40


def RandomPlayer() -> UniformRandomPlayer:
    return UniformRandomPlayer(3)


def match(
    player: ScriptedPolicy,
    seed: int,
    cpu: ScriptedCPU | None = None,
    max_cycles: int | None = None,
) -> tuple[int, int]:
    """One match to 21 of ``player`` against the CPU; (player's points, CPU's points)."""
    env = pong_v1.raw_env(obs_type="features", max_cycles=max_cycles)
    env.reset(seed=seed)
    game = env.game
    if cpu is not None:
        game.cpu = cpu
        cpu.reset(np.random.default_rng(seed + 10_000))
    player.reset(np.random.default_rng(seed))
    while not (env.terminations["player_0"] or env.truncations["player_0"]):
        env.step(player(game.state, "player_0"))
    return game.state.player_score, game.state.opponent_score


def test_a_random_player_wins_at_most_3_of_21_points_a_match() -> None:
    points = np.array([match(RandomPlayer(), seed) for seed in range(MATCHES)])
    assert (points[:, 1] == 21).all(), "the CPU wins every match"
    mean = points[:, 0].mean()
    # Measured: 2.05 points a match over these seeds (std 1.4, at most 5), under the bound.
    assert mean <= 3.0, mean
    assert points[:, 0].sum() > 0, "the CPU is not perfect: a random player does score"


def test_the_reference_player_beats_the_cpu() -> None:
    points = np.array([match(pong_v1.reference_policy(), seed) for seed in range(10)])
    wins = (points[:, 0] == 21).sum()
    # Measured: the aiming player wins all 10 of these matches, by 21 to 3.2 on average.
    assert wins >= 9, points
    assert points[:, 0].mean() > points[:, 1].mean() + 10, points


def test_returns_off_the_edge_are_what_beats_it() -> None:
    """A player that returns every ball off its paddle's centre scores far less often: the
    point of a match is learning where to meet the ball."""

    def points(edge: float) -> int:
        return sum(match(AimingPlayer(edge), seed, max_cycles=2_000)[0] for seed in range(4))

    assert points(0.5) > 4 * points(0.0)


@pytest.mark.parametrize(
    ("weaker", "what"),
    [
        ({"reaction_delay": 6}, "a longer reaction delay"),
        ({"speed": 0.3}, "a lower speed"),
    ],
)
def test_cpu_arguments_change_how_well_it_plays(weaker: dict, what: str) -> None:
    default = sum(match(RandomPlayer(), seed, ScriptedCPU())[0] for seed in range(12))
    weak = sum(match(RandomPlayer(), seed, ScriptedCPU(**weaker))[0] for seed in range(12))
    assert weak > 2 * default, f"{what} should let a random player score more"


def test_the_cpu_follows_the_ball_on_either_side_and_resets() -> None:
    state = PongState(
        ball_x=60.0, ball_y=90.0, ball_vx=-80.0, ball_vy=10.0, player_y=30.0, opponent_y=30.0,
        paddle_step=10.0, player_score=0, opponent_score=0, player_hits=0, opponent_hits=0,
        wall_bounces=0, rallies=1, rally_hits=0, longest_rally=0, frame=0,
    )  # fmt: skip
    cpu = ScriptedCPU(reaction_delay=0, speed=1.0)
    cpu.reset(np.random.default_rng(0))
    assert cpu(state, "player_1") == DOWN  # the ball is below its paddle
    state.ball_y = 10.0
    assert cpu(state, "player_0") == UP
    state.ball_y = 30.0
    assert cpu(state, "player_1") == STAY

    # Deterministic, and a reset forgets the last episode's ball.
    cpu = ScriptedCPU(reaction_delay=4)

    def actions() -> list[int]:
        moves = []
        for i in range(60):
            state.ball_y = 60.0 + 50.0 * np.sin(i / 5)
            moves.append(cpu(state, "player_1"))
        return moves

    cpu.reset(np.random.default_rng(0))
    first = actions()
    assert actions() != first  # it still remembers where the ball was
    cpu.reset(np.random.default_rng(1))
    assert actions() == first


def test_delay_and_speed_limit_how_the_cpu_follows() -> None:
    state = PongState(
        ball_x=60.0, ball_y=90.0, ball_vx=-80.0, ball_vy=0.0, player_y=60.0, opponent_y=30.0,
        paddle_step=10.0, player_score=0, opponent_score=0, player_hits=0, opponent_hits=0,
        wall_bounces=0, rallies=1, rally_hits=0, longest_rally=0, frame=0,
    )  # fmt: skip
    late = ScriptedCPU(reaction_delay=3, speed=1.0)
    late.reset(np.random.default_rng(0))
    state.ball_y = 30.0
    assert [late(state, "player_1") for _ in range(3)] == [STAY] * 3
    state.ball_y = 90.0
    assert [late(state, "player_1") for _ in range(4)] == [STAY, STAY, STAY, DOWN]
    slow = ScriptedCPU(reaction_delay=0, speed=0.5)
    slow.reset(np.random.default_rng(0))
    moves = [slow(state, "player_1") for _ in range(8)]
    # A rested CPU has one move banked; then it moves every other decision.
    assert moves == [DOWN, DOWN, STAY, DOWN, STAY, DOWN, STAY, DOWN]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"reaction_delay": -1}, "reaction_delay=-1"),
        ({"reaction_delay": 1.5}, "reaction_delay=1.5"),
        ({"speed": 0.0}, "speed=0.0"),
        ({"speed": 1.5}, "speed=1.5"),
    ],
)
def test_bad_cpu_arguments_are_named(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        ScriptedCPU(**kwargs)
    with pytest.raises(ValueError, match="ScriptedCPU plays 'player_0' or 'player_1'"):
        ScriptedCPU()(None, "nobody")  # type: ignore[arg-type]


def test_learner_env_drives_the_opponent_agent_with_the_cpu() -> None:
    env = learner_env("pong_v1", opponent="agent", obs_type="features")
    assert isinstance(env.policies["player_1"], ScriptedCPU)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    total, done = 0.0, False
    while not done:
        _, reward, terminated, truncated, info = env.step(int(rng.integers(3)))
        total += reward
        done = terminated or truncated
    assert info["opponent_score"] == 21 and info["score"] <= 6
    assert total == info["score"] - 21


def test_the_aiming_player_plays_the_right_paddle_only() -> None:
    with pytest.raises(ValueError, match=f"AimingPlayer plays {PLAYER!r}"):
        AimingPlayer()(None, "nobody")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"edge=1\.5 is not allowed; it must be in"):
        AimingPlayer(1.5)
