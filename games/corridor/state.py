"""The corridor's typed state and its agent's name: every field documented here, once."""

from __future__ import annotations

from dataclasses import dataclass

from .constants import TRASH_X

AGENT = "cleaner_0"  # the only agent (corridor_v0 called it "cleaner")


@dataclass(frozen=True, slots=True)
class CorridorState:
    """Where the agent is and what it carries; the state scripted code and observations read."""

    x: int  # the agent's cell, 0 (trash pile) .. 7 (bin)
    has_trash: bool  # the agent carries trash
    deliveries: int = 0  # times trash was carried into the bin this episode


def initial_state() -> CorridorState:
    """Every episode starts at the trash pile, holding trash."""
    return CorridorState(x=TRASH_X, has_trash=True)
