"""One corridor episode: the :class:`~practice_bench.games.base.Game` of corridor_v1."""

from __future__ import annotations

from typing import Any

import numpy as np

from .observation import observe
from .rules import next_state
from .state import AGENT, CorridorState, initial_state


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
        return observe(self.state)

    def info(self, agent: str) -> dict[str, Any]:
        return {
            "x": self.state.x,
            "has_trash": self.state.has_trash,
            "deliveries": self.state.deliveries,
            "episode_length": self.length,
        }

    def render_rgb(self) -> np.ndarray:
        from .viewer import render_frame

        return render_frame(self.state, self.variant, self.steps, self.length)
