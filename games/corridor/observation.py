"""The corridor's observation, with numpy: the agent's position and whether it holds trash."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from .constants import BIN_X
from .state import CorridorState


def observation_space() -> spaces.Box:
    """``Box([0, 0], [7, 1], (2,), float32)``: ``[X, has_trash]``."""
    return spaces.Box(
        low=np.zeros(2, dtype=np.float32),
        high=np.array([BIN_X, 1], dtype=np.float32),
        dtype=np.float32,
    )


def observe(state: CorridorState) -> np.ndarray:
    """``[X, has_trash]`` as float32; the practice/match flag is the learner's to append."""
    return np.array([state.x, state.has_trash], dtype=np.float32)
