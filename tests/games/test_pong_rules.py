"""Pong's pure rule functions, checked by hand: returns, reflections, serves, paddle moves."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from practice_bench.games.pong import constants, rules
from practice_bench.games.pong.constants import (
    COURT_HEIGHT,
    COURT_WIDTH,
    EDGE_SPEEDUP,
    MAX_BALL_SPEED,
    MAX_RETURN_ANGLE,
    MAX_SERVE_ANGLE,
    PADDLE_MAX_Y,
    PADDLE_MIN_Y,
    SERVE_SPEED,
)


def speed(vx: float, vy: float) -> float:
    return math.hypot(vx, vy)


def angle(vx: float, vy: float) -> float:
    """Angle from the horizontal, in radians, signed like vy."""
    return math.atan2(vy, abs(vx))


def test_a_centre_hit_returns_the_ball_flat_at_serve_speed() -> None:
    vx, vy = rules.paddle_return(ball_y=60.0, paddle_y=60.0, outward=-1.0)
    assert vx == pytest.approx(-SERVE_SPEED)
    assert vy == pytest.approx(0.0)


def test_the_very_edge_returns_steepest_and_fastest() -> None:
    edge = constants.PADDLE_REACH
    vx, vy = rules.paddle_return(ball_y=60.0 + edge, paddle_y=60.0, outward=1.0)
    assert speed(vx, vy) == pytest.approx(SERVE_SPEED * (1 + EDGE_SPEEDUP))
    assert angle(vx, vy) == pytest.approx(MAX_RETURN_ANGLE)
    assert vx > 0  # the left paddle sends the ball to the right
    # Beyond the edge (a glancing contact) counts as the edge.
    assert rules.paddle_return(60.0 + 2 * edge, 60.0, 1.0) == pytest.approx((vx, vy))


def test_where_the_ball_meets_the_paddle_sets_angle_and_speed_monotonically() -> None:
    offsets = np.linspace(0.0, 1.0, 11)
    returns = [rules.paddle_return(50.0 + o * constants.PADDLE_REACH, 50.0, -1.0) for o in offsets]
    angles = [angle(*v) for v in returns]
    speeds = [speed(*v) for v in returns]
    assert all(b > a for a, b in itertools.pairwise(angles)), angles
    assert all(b > a for a, b in itertools.pairwise(speeds)), speeds
    # The upper half sends the ball up (y grows downwards), the mirror image of the lower half.
    up = rules.paddle_return(50.0 - 0.5 * constants.PADDLE_REACH, 50.0, -1.0)
    down = rules.paddle_return(50.0 + 0.5 * constants.PADDLE_REACH, 50.0, -1.0)
    assert up[1] < 0 < down[1]
    assert up == pytest.approx((down[0], -down[1]))
    assert max(speeds) <= MAX_BALL_SPEED


def test_wall_reflections_are_mirror_like_at_unchanged_speed() -> None:
    for vx, vy in [(80.0, -30.0), (-45.0, -90.0), (100.0, -0.5)]:
        assert rules.reflect_off_horizontal_wall(vx, vy, downward=True) == (vx, -vy)
        assert rules.reflect_off_horizontal_wall(vx, -vy, downward=False) == (vx, vy)
    for vx, vy in [(-80.0, 30.0), (-45.0, -90.0), (-100.0, 0.0)]:
        assert rules.reflect_off_vertical_wall(vx, vy, rightward=True) == (-vx, vy)
    # A ball already leaving is never sent back into the wall.
    assert rules.reflect_off_horizontal_wall(10.0, 5.0, downward=True) == (10.0, 5.0)
    assert rules.reflect_off_vertical_wall(10.0, 5.0, rightward=True) == (10.0, 5.0)


def test_serves_leave_the_centre_line_in_a_seeded_random_direction() -> None:
    rng = np.random.default_rng(0)
    serves = [rules.serve(rng) for _ in range(400)]
    for x, y, vx, vy in serves:
        assert x == COURT_WIDTH / 2
        assert COURT_HEIGHT / 4 <= y <= 3 * COURT_HEIGHT / 4
        assert speed(vx, vy) == pytest.approx(SERVE_SPEED)
        assert abs(angle(vx, vy)) <= MAX_SERVE_ANGLE + 1e-12
    sides = np.sign([vx for _, _, vx, _ in serves])
    assert 150 < (sides > 0).sum() < 250  # both sides, about equally often
    again = np.random.default_rng(0)
    assert [rules.serve(again) for _ in range(400)] == serves


def test_paddles_move_one_step_and_stop_at_the_walls() -> None:
    assert rules.paddle_target(60.0, constants.STAY, 10.0) == 60.0
    assert rules.paddle_target(60.0, constants.UP, 10.0) == 50.0
    assert rules.paddle_target(60.0, constants.DOWN, 10.0) == 70.0
    assert rules.paddle_target(PADDLE_MIN_Y + 3, constants.UP, 10.0) == PADDLE_MIN_Y
    assert rules.paddle_target(PADDLE_MAX_Y - 3, constants.DOWN, 10.0) == PADDLE_MAX_Y
