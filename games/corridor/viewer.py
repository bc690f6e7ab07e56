"""The corridor's colour frames for render_mode "rgb_array" and "human", drawn with numpy.

The game imports this module only when a frame is asked for, as every game does its viewer.
"""

from __future__ import annotations

import numpy as np

from .constants import BIN_X, LENGTH, TRASH_X
from .state import CorridorState

CELL = 32  # pixels per cell in rendered frames
_FLOOR = {"match": (236, 236, 236), "practice": (222, 240, 222)}  # practice floors are greenish
_TRASH = (139, 90, 43)
_BIN = (70, 70, 70)
_AGENT = (40, 90, 200)


def draw_frame(state: CorridorState, variant: str, steps: int, length: int) -> np.ndarray:
    """The corridor as a strip of cells: the pile at X=0, the bin at X=7, the agent in blue, and
    a grey bar showing ``steps`` of the episode's ``length`` used."""
    frame = np.full((CELL + 16, LENGTH * CELL, 3), 255, dtype=np.uint8)
    top = 8
    for x in range(LENGTH):
        frame[top + 1 : top + CELL - 1, x * CELL + 1 : (x + 1) * CELL - 1] = _FLOOR[variant]
    _box(frame, top + 4, TRASH_X * CELL + 4, 8, 8, _TRASH)  # the pile in the corner of X=0
    _box(frame, top + 4, BIN_X * CELL + 20, 8, 8, _BIN)  # the bin in the corner of X=7
    _box(frame, top + 10, state.x * CELL + 8, 18, 16, _AGENT)
    if state.has_trash:
        _box(frame, top + 14, state.x * CELL + 12, 8, 8, _TRASH)
    progress = round(steps / length * frame.shape[1])
    frame[top + CELL + 2 : top + CELL + 6, :progress] = (160, 160, 160)  # time used so far
    return frame


def _box(frame: np.ndarray, top: int, left: int, height: int, width: int, colour: tuple) -> None:
    frame[top : top + height, left : left + width] = colour
