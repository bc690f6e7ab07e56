"""The corridor's rules: ``next_state``, a pure function on the typed state, and the rules core
:class:`CorridorGame` that plays one episode with it (no randomness, no AEC bookkeeping)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .constants import BIN_X, RIGHT, TRASH_X
from .observation import FeatureDrawer
from .state import AGENT, CorridorState, initial_state


def next_state(state: CorridorState, action: int) -> tuple[CorridorState, bool]:
    """One step: the pending drop or pick-up, then the move; returns the state and a delivery flag.

    Trash that arrived at the bin on the previous step is gone now, and an agent that arrived at the
    pile without trash now holds some; so the states (7, trash) and (0, no trash) are each observed
    for exactly one step. Moves are clipped at the corridor's ends. Trash is delivered when the
    agent moves into the bin carrying it (it cannot be delivered twice: it is dropped first).
    """
    has_trash = state.has_trash
    if state.x == BIN_X and has_trash:
        has_trash = False
    elif state.x == TRASH_X and not has_trash:
        has_trash = True
    x = min(max(state.x + (1 if action == RIGHT else -1), 0), BIN_X)
    delivered = x == BIN_X and has_trash
    return CorridorState(x, has_trash, state.deliveries + delivered), delivered


class CorridorGame:
    """One corridor episode, the :class:`~practice_bench.games.aec_env.Game` of corridor_v1:
    ``length`` steps (drawn by the env), reward +1 per delivery in a match."""

    agents: tuple[str, ...] = (AGENT,)

    def __init__(self, variant: str, length: int) -> None:
        self.variant = variant
        self.length = length  # the episode terminates after this many steps
        self.steps = 0
        self.state: CorridorState = initial_state()
        self.terminated = False
        self.rewards = {AGENT: 0.0}
        self._pending_action = 0
        self._drawer = FeatureDrawer()

    def act(self, agent: str, action: int) -> None:
        self._pending_action = action

    def advance(self) -> None:
        self.state, delivered = next_state(self.state, self._pending_action)
        self.steps += 1
        self.rewards[AGENT] = 1.0 if delivered and self.variant == "match" else 0.0
        self.terminated = self.steps >= self.length

    def observe(self, agent: str) -> np.ndarray:
        return self._drawer.draw(self.state, agent)

    def info(self, agent: str) -> dict[str, Any]:
        return {
            "x": self.state.x,
            "has_trash": self.state.has_trash,
            "deliveries": self.state.deliveries,
            "episode_length": self.length,
        }

    def render_rgb(self) -> np.ndarray:
        from .viewer import draw_frame  # late: frames are drawn only when rendering

        return draw_frame(self.state, self.variant, self.steps, self.length)
