"""The corridor's rules as pure functions on a typed state (no randomness, no AEC bookkeeping)."""

from __future__ import annotations

from dataclasses import dataclass

LENGTH = 8  # cells, X = 0 .. 7
TRASH_X = 0  # the trash pile: an agent here without trash picks some up one step later
BIN_X = LENGTH - 1  # the bin: trash carried here is delivered, and gone one step later
LEFT, RIGHT = 0, 1  # the two actions
ACTION_MEANINGS = ("left", "right")


@dataclass(frozen=True, slots=True)
class CorridorState:
    """Where the agent is and what it carries; the state scripted code and observations read."""

    x: int  # the agent's cell, 0 (trash pile) .. 7 (bin)
    has_trash: bool  # the agent carries trash
    deliveries: int = 0  # times trash was carried into the bin this episode


def initial_state() -> CorridorState:
    """Every episode starts at the trash pile, holding trash."""
    return CorridorState(x=TRASH_X, has_trash=True)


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
