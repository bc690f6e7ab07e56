"""Pong's rules as small pure functions of numbers: returns, reflections, serves, paddle moves.

The pymunk space (games/pong/game.py) detects contacts and integrates motion; what a contact does
to the ball is decided here, so that each rule can be tested by hand.
"""

from __future__ import annotations

import math

import numpy as np

from .constants import (
    BALL_RADIUS,
    COURT_HEIGHT,
    COURT_WIDTH,
    EDGE_SPEEDUP,
    MAX_RETURN_ANGLE,
    MAX_SERVE_ANGLE,
    PADDLE_HALF_HEIGHT,
    PADDLE_MAX_Y,
    PADDLE_MIN_Y,
    SERVE_SPEED,
)

STAY, UP, DOWN = 0, 1, 2
ACTION_MEANINGS = ("stay", "up", "down")
PADDLE_DIRECTIONS = (0.0, -1.0, 1.0)  # y direction of each action (y grows downwards)
PADDLE_REACH = PADDLE_HALF_HEIGHT + BALL_RADIUS  # farthest ball-centre offset that meets a paddle


def contact_offset(ball_y: float, paddle_y: float) -> float:
    """Where the ball meets a paddle: -1 at its top edge, 0 at its centre, +1 at its bottom edge."""
    return min(1.0, max(-1.0, (ball_y - paddle_y) / PADDLE_REACH))


def paddle_return(ball_y: float, paddle_y: float, outward: float) -> tuple[float, float]:
    """The ball's velocity off a paddle, as in Atari Pong: set by where it meets the paddle.

    Off the centre the ball leaves flat at SERVE_SPEED; towards an edge it leaves steeper (up to
    MAX_RETURN_ANGLE off the very edge, towards the side it was hit with) and faster (up to
    1 + EDGE_SPEEDUP times). The incoming velocity does not matter. ``outward`` is +1.0 for the
    left paddle (the ball leaves rightwards) and -1.0 for the right one.
    """
    offset = contact_offset(ball_y, paddle_y)
    angle = offset * MAX_RETURN_ANGLE
    speed = SERVE_SPEED * (1.0 + EDGE_SPEEDUP * abs(offset))
    return outward * speed * math.cos(angle), speed * math.sin(angle)


def away_from_walls(ball_y: float, vx: float, vy: float) -> tuple[float, float]:
    """A velocity given while the ball touches the top or bottom wall (a return off a paddle's
    end, close to a wall) is reflected off that wall at once, so that it never heads into it."""
    if (ball_y < BALL_RADIUS and vy < 0.0) or (ball_y > COURT_HEIGHT - BALL_RADIUS and vy > 0.0):
        return vx, -vy
    return vx, vy


def reflect_off_horizontal_wall(vx: float, vy: float, downward: bool) -> tuple[float, float]:
    """Mirror reflection off the top wall (``downward=True``: the ball leaves downwards) or the
    bottom wall; the speed is unchanged."""
    return vx, abs(vy) if downward else -abs(vy)


def reflect_off_vertical_wall(vx: float, vy: float, rightward: bool) -> tuple[float, float]:
    """Mirror reflection off the practice wall: the angle of reflection equals the angle of
    incidence wherever the ball hits, and the speed is unchanged (the paper's practice wall)."""
    return abs(vx) if rightward else -abs(vx), vy


def serve(rng: np.random.Generator) -> tuple[float, float, float, float]:
    """A serve from the centre line: (x, y, vx, vy), towards a random side at a random angle.

    The ball starts at a random height in the middle half of the court and leaves at SERVE_SPEED
    within MAX_SERVE_ANGLE of the horizontal.
    """
    y = COURT_HEIGHT * (0.25 + 0.5 * rng.random())
    angle = MAX_SERVE_ANGLE * (2.0 * rng.random() - 1.0)
    side = 1.0 if rng.random() < 0.5 else -1.0
    return (
        COURT_WIDTH / 2,
        y,
        side * SERVE_SPEED * math.cos(angle),
        SERVE_SPEED * math.sin(angle),
    )


def paddle_target(paddle_y: float, action: int, step: float) -> float:
    """Where a paddle's centre is after one decision of ``action``, moving ``step`` units and
    stopping at the walls (paddles stay on court)."""
    target = paddle_y + PADDLE_DIRECTIONS[action] * step
    return min(PADDLE_MAX_Y, max(PADDLE_MIN_Y, target))
