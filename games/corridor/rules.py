"""The corridor's rules as pure functions on a typed state (no randomness, no AEC bookkeeping)."""

from __future__ import annotations

from .constants import BIN_X, TRASH_X
from .state import CorridorState

LEFT, RIGHT = 0, 1  # the two actions
ACTION_MEANINGS = ("left", "right")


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
