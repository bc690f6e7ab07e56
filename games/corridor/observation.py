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


class FeatureDrawer:
    """The corridor's only observation, ``[X, has_trash]`` as float32 (the corridor has no pixels);
    the practice/match flag is the learner's to append."""

    def draw(self, state: CorridorState, agent: str) -> np.ndarray:
        """A new array for ``agent`` (the corridor's only agent, so it is not read)."""
        return np.array([state.x, state.has_trash], dtype=np.float32)


def delivered(obs: np.ndarray, next_obs: np.ndarray) -> np.ndarray:
    """[T] 1.0 for each step (``obs`` -> ``next_obs``, [T, 2] each) that delivered trash, else 0:
    the step led to (X=7, trash), a state seen only then (rules.next_state drops it next step).
    The corridor's oracle practice reward: its match reward, read from what practice shows."""
    del obs  # the state a step leads to tells it all
    return ((next_obs[:, 0] == BIN_X) & (next_obs[:, 1] == 1)).astype(np.float32)
