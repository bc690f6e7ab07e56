"""The paper's corridor world: its rules (rules.py) and one episode of it (game.py).

The PettingZoo env built from them is :mod:`practice_bench.games.corridor_v0`.
"""

from __future__ import annotations

from .game import CorridorGame
from .rules import BIN_X, LEFT, LENGTH, RIGHT, TRASH_X, CorridorState, initial_state, next_state

__all__ = [
    "BIN_X",
    "LEFT",
    "LENGTH",
    "RIGHT",
    "TRASH_X",
    "CorridorGame",
    "CorridorState",
    "initial_state",
    "next_state",
]
