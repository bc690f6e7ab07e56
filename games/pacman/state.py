"""The state of one PacMan episode and the agents' names: every field documented here, once."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum

from .constants import STOP
from .layout import Layout


class Outcome(IntEnum):
    """How an episode stands; infos carry it as a plain int (TorchRL takes no strings)."""

    PLAYING = 0
    CLEARED = 1  # every pellet eaten: a win in a match
    CAUGHT = 2  # caught by an unscared ghost: a loss


PLAYING, CLEARED, CAUGHT = Outcome.PLAYING, Outcome.CLEARED, Outcome.CAUGHT
# PettingZoo's <descriptor>_<number> agent names (pacman_v0 called the eater "pacman").
PACMAN = "pacman_0"  # the agent that eats; ghosts are "ghost_0", "ghost_1", ... (ghost_names)


def ghost_names(count: int) -> tuple[str, ...]:
    """The agent names of ``count`` ghosts, in their order within a cycle."""
    return tuple(f"ghost_{index}" for index in range(count))


def ghost_index(agent: str) -> int:
    """The index of a ghost agent: "ghost_1" -> 1."""
    if not agent.startswith("ghost_") or not agent[6:].isdigit():
        raise ValueError(f"agent {agent!r} is not a ghost; ghosts are named ghost_0, ghost_1, ...")
    return int(agent[6:])


@dataclass(slots=True)
class PacmanState:
    """Everything that changes during an episode. The rules update it; policies only read it.

    Cells are flat indices ``row * layout.width + column``; directions are those of
    :mod:`.layout` (UP, RIGHT, DOWN, LEFT, STOP).
    """

    layout: Layout  # the maze; it never changes during an episode
    pacman: int  # pacman's cell
    pacman_facing: int  # the direction of pacman's last move that changed its cell (for drawing)
    ghosts: list[int]  # ghost i's cell (ghost_i); empty in practice
    ghost_directions: list[int]  # ghost i's last move; STOP at its start, where any move is legal
    scared: list[int]  # ghost i's scared moves left (0: not scared); it drops by one per move
    pellets: set[int]  # cells still holding a pellet
    power_pellets: set[int]  # cells still holding a power pellet
    eaten: list[int] = field(default_factory=list)  # cells emptied so far, in the order eaten
    score: int = 0  # the Berkeley match score so far (pellets, time, ghosts, win or loss)
    pacman_moves: int = 0  # pacman's moves so far (STOP and moves into walls count)
    pellets_eaten: int = 0
    power_pellets_eaten: int = 0
    ghosts_eaten: int = 0
    # PLAYING; CLEARED once every pellet is eaten (a win in a match); CAUGHT by an unscared ghost
    outcome: Outcome = PLAYING


def initial_state(layout: Layout, num_ghosts: int) -> PacmanState:
    """Pacman and the first ``num_ghosts`` ghosts at their starts, every pellet in place."""
    return PacmanState(
        layout=layout,
        pacman=layout.pacman_start,
        pacman_facing=STOP,
        ghosts=list(layout.ghost_starts[:num_ghosts]),
        ghost_directions=[STOP] * num_ghosts,
        scared=[0] * num_ghosts,
        pellets=set(layout.pellets),
        power_pellets=set(layout.power_pellets),
    )
