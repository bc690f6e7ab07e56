"""Pong's observations, drawn from the state with numpy: no display and no pygame needed.

Both kinds are egocentric: the agent "opponent" sees the court mirrored left to right, so every
agent sees itself on the right and one policy can play either side.
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from .constants import (
    BALL_RADIUS,
    COURT_HEIGHT,
    COURT_WIDTH,
    MAX_BALL_SPEED,
    OPPONENT_X,
    PADDLE_HALF_HEIGHT,
    PADDLE_HALF_WIDTH,
    PLAYER_X,
    PRACTICE_WALL_X,
    WALL_THICKNESS,
)
from .state import OPPONENT, PongState

PIXEL_SIZE = 84  # the paper's (and DQN's) 84 x 84 pre-processing
FEATURES = (
    "ball_x",  # 0 at the far goal line, 1 at the agent's own goal line
    "ball_y",  # 0 at the top of the court, 1 at the bottom
    "ball_vx",  # / MAX_BALL_SPEED; > 0: towards the agent's own goal line
    "ball_vy",  # / MAX_BALL_SPEED; > 0: downwards
    "own_paddle_y",  # the centre of the agent's paddle: 0 top .. 1 bottom
    "far_paddle_y",  # the centre of the other paddle; in practice 0.5, the wall's centre
)

# Grey levels of the pixel observation: each object has its own, so none can be mistaken.
# (numpy scalars, because numpy fills a slice with one faster than with a Python int.)
BACKGROUND, WALL_GREY, FAR_GREY, OWN_GREY, BALL_GREY = map(np.uint8, (0, 100, 150, 200, 255))

_VIEW_TOP = -WALL_THICKNESS  # the frame shows the walls too, and the court between them
_SX = PIXEL_SIZE / COURT_WIDTH  # pixels per court unit, across
_SY = PIXEL_SIZE / (COURT_HEIGHT + 2 * WALL_THICKNESS)  # pixels per court unit, down


PIXEL_SHAPE = (PIXEL_SIZE, PIXEL_SIZE, 1)  # channels last, as Gymnasium's image spaces are


def observation_space(obs_type: str) -> spaces.Box:
    """Every agent's space: the 84 x 84 x 1 uint8 frame, or the 6 features within [-1, 1]."""
    if obs_type == "pixels":
        return spaces.Box(0, 255, shape=PIXEL_SHAPE, dtype=np.uint8)
    low = np.array([0.0, 0.0, -1.0, -1.0, 0.0, 0.0], dtype=np.float32)
    return spaces.Box(low=low, high=np.ones(len(FEATURES), dtype=np.float32), dtype=np.float32)


class FeatureDrawer:
    """The feature vector of :data:`FEATURES`, float32, every entry within [-1, 1]."""

    def draw(self, state: PongState, agent: str) -> np.ndarray:
        """A new array: the court as ``agent`` sees it."""
        if agent == OPPONENT:
            values = (
                1.0 - state.ball_x / COURT_WIDTH,
                state.ball_y / COURT_HEIGHT,
                -state.ball_vx / MAX_BALL_SPEED,
                state.ball_vy / MAX_BALL_SPEED,
                state.opponent_y / COURT_HEIGHT,
                state.player_y / COURT_HEIGHT,
            )
        else:
            values = (
                state.ball_x / COURT_WIDTH,
                state.ball_y / COURT_HEIGHT,
                state.ball_vx / MAX_BALL_SPEED,
                state.ball_vy / MAX_BALL_SPEED,
                state.player_y / COURT_HEIGHT,
                state.opponent_y / COURT_HEIGHT,
            )
        return np.array(values, dtype=np.float32)


def _columns(x_low: float, x_high: float, mirrored: bool = False) -> tuple[int, int]:
    """The pixel columns covering court x in [x_low, x_high], seen from the right or mirrored."""
    if mirrored:
        x_low, x_high = COURT_WIDTH - x_high, COURT_WIDTH - x_low
    return max(0, math.floor(x_low * _SX)), min(PIXEL_SIZE, math.ceil(x_high * _SX))


class PixelDrawer:
    """The 84 x 84 x 1 uint8 grey frame: walls, both paddles (or the practice wall) and the ball.

    The court from wall to wall fills the frame (so it is squeezed across, as Atari frames are in
    the usual pre-processing); the score is not drawn, since it does not change what to do.
    """

    def __init__(self, practice: bool) -> None:
        self.practice = practice
        self._backgrounds = {mirrored: self._background(mirrored) for mirrored in (False, True)}
        # Egocentric: the agent's own paddle is always drawn on the right, the other on the left.
        self._own_columns = _columns(PLAYER_X - PADDLE_HALF_WIDTH, PLAYER_X + PADDLE_HALF_WIDTH)
        self._far_columns = _columns(OPPONENT_X - PADDLE_HALF_WIDTH, OPPONENT_X + PADDLE_HALF_WIDTH)

    def _background(self, mirrored: bool) -> np.ndarray:
        frame = np.full((PIXEL_SIZE, PIXEL_SIZE), BACKGROUND, dtype=np.uint8)
        wall_rows = math.ceil(WALL_THICKNESS * _SY)
        frame[:wall_rows] = WALL_GREY
        frame[PIXEL_SIZE - wall_rows :] = WALL_GREY
        if self.practice:
            first, last = _columns(PRACTICE_WALL_X - WALL_THICKNESS, PRACTICE_WALL_X, mirrored)
            frame[:, first:last] = FAR_GREY
        frame.flags.writeable = False
        return frame

    def draw(self, state: PongState, agent: str) -> np.ndarray:
        """A new (84, 84, 1) uint8 array: the court as ``agent`` sees it."""
        mirrored = agent == OPPONENT
        frame = self._backgrounds[mirrored].copy()
        own_y, far_y = (
            (state.opponent_y, state.player_y) if mirrored else (state.player_y, state.opponent_y)
        )
        first, last = self._own_columns
        top, bottom = _rows(own_y, PADDLE_HALF_HEIGHT)
        frame[top:bottom, first:last] = OWN_GREY
        if not self.practice:
            first, last = self._far_columns
            top, bottom = _rows(far_y, PADDLE_HALF_HEIGHT)
            frame[top:bottom, first:last] = FAR_GREY
        first, last = _columns(state.ball_x - BALL_RADIUS, state.ball_x + BALL_RADIUS, mirrored)
        top, bottom = _rows(state.ball_y, BALL_RADIUS)
        frame[top:bottom, first:last] = BALL_GREY
        return frame.reshape(PIXEL_SHAPE)  # a view: the channel axis costs no copy


def _rows(y: float, half_height: float) -> tuple[int, int]:
    """The pixel rows covering court y in [y - half_height, y + half_height]; anything on court
    (paddles, and the ball, which never leaves it vertically) lies within the frame."""
    return math.floor((y - half_height - _VIEW_TOP) * _SY), math.ceil(
        (y + half_height - _VIEW_TOP) * _SY
    )


# A return leaves the ball beyond this fraction of the court, towards the agent's goal line: the
# paddle's face is at 0.89, a step moves the ball at most 0.07, and a serve starts at 0.5.
_RETURN_X = 0.75


def returned(obs: np.ndarray, next_obs: np.ndarray) -> np.ndarray:
    """[T] 1.0 for each step (feature observations ``obs`` -> ``next_obs``, [T, 6] each) in which
    the agent's paddle returned the ball (it came towards the agent and leaves away from it, on
    the agent's side of the court), else 0. Pong's oracle practice reward: returning the ball is
    what scores in a match, and practice against the wall shows it."""
    if obs.ndim != 2 or obs.shape[1] != len(FEATURES):
        raise ValueError(
            f"Pong's returns are read from feature observations [T, {len(FEATURES)}], not "
            f"{list(obs.shape)} (pixels have no velocities to read)"
        )
    vx, next_vx, next_x = obs[:, 2], next_obs[:, 2], next_obs[:, 0]
    return ((vx > 0) & (next_vx < 0) & (next_x > _RETURN_X)).astype(np.float32)
