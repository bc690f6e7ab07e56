"""One corridor episode: the :class:`~practice_bench.games.base.Game` of corridor_v0."""

from __future__ import annotations

from typing import Any

import numpy as np

from .rules import BIN_X, LENGTH, TRASH_X, CorridorState, initial_state, next_state

AGENT = "cleaner"
CELL = 32  # pixels per cell in rendered frames
_FLOOR = {"match": (236, 236, 236), "practice": (222, 240, 222)}  # practice floors are greenish
_TRASH = (139, 90, 43)
_BIN = (70, 70, 70)
_AGENT = (40, 90, 200)


class CorridorGame:
    """An episode of ``length`` steps (drawn by the env); reward +1 per delivery in a match."""

    agents: tuple[str, ...] = (AGENT,)

    def __init__(self, variant: str, length: int) -> None:
        self.variant = variant
        self.length = length  # the episode terminates after this many steps
        self.steps = 0
        self.state: CorridorState = initial_state()
        self.terminated = False
        self.rewards = {AGENT: 0.0}
        self._pending_action = 0

    def act(self, agent: str, action: int) -> None:
        self._pending_action = action

    def advance(self) -> None:
        self.state, delivered = next_state(self.state, self._pending_action)
        self.steps += 1
        self.rewards[AGENT] = 1.0 if delivered and self.variant == "match" else 0.0
        self.terminated = self.steps >= self.length

    def observe(self, agent: str) -> np.ndarray:
        return np.array([self.state.x, self.state.has_trash], dtype=np.float32)

    def info(self, agent: str) -> dict[str, Any]:
        return {
            "x": self.state.x,
            "has_trash": self.state.has_trash,
            "deliveries": self.state.deliveries,
            "episode_length": self.length,
        }

    def render_rgb(self) -> np.ndarray:
        """The corridor as a strip of cells: the pile at X=0, the bin at X=7, the agent in blue."""
        frame = np.full((CELL + 16, LENGTH * CELL, 3), 255, dtype=np.uint8)
        top = 8
        for x in range(LENGTH):
            frame[top + 1 : top + CELL - 1, x * CELL + 1 : (x + 1) * CELL - 1] = _FLOOR[
                self.variant
            ]
        _box(frame, top + 4, TRASH_X * CELL + 4, 8, 8, _TRASH)  # the pile in the corner of X=0
        _box(frame, top + 4, BIN_X * CELL + 20, 8, 8, _BIN)  # the bin in the corner of X=7
        _box(frame, top + 10, self.state.x * CELL + 8, 18, 16, _AGENT)
        if self.state.has_trash:
            _box(frame, top + 14, self.state.x * CELL + 12, 8, 8, _TRASH)
        progress = round(self.steps / self.length * frame.shape[1])
        frame[top + CELL + 2 : top + CELL + 6, :progress] = (160, 160, 160)  # time used so far
        return frame


def _box(frame: np.ndarray, top: int, left: int, height: int, width: int, colour: tuple) -> None:
    frame[top : top + height, left : left + width] = colour
