"""The rules of PacMan as the Berkeley (CS188) game: moves, legal actions, collisions, scoring.

Each move function applies one agent's move to the :class:`~.state.PacmanState` it is given,
checks collisions right after it (so that pacman and a ghost can never pass through each other),
and returns the change in the match score it caused. Nothing else is read or written.
"""

from __future__ import annotations

import functools

import numpy as np

from .layout import DIRECTIONS, STOP, Layout
from .state import CAUGHT, CLEARED, PLAYING, PacmanState

PELLET_SCORE = 10  # eating a pellet
TIME_PENALTY = 1  # every pacman move, standing still included
GHOST_SCORE = 200  # eating a scared ghost
CLEAR_SCORE = 500  # eating the last pellet (the match is won)
CAUGHT_PENALTY = 500  # caught by an unscared ghost (the match is lost)
SCARED_MOVES = 40  # a power pellet scares every ghost for its next 40 moves

PACMAN_ACTIONS = (*DIRECTIONS, STOP)  # pacman: Discrete(5)
GHOST_ACTIONS = DIRECTIONS  # a ghost: Discrete(4); ghosts never stop


def pacman_legal_actions(layout: Layout, cell: int) -> tuple[int, ...]:
    """The actions that do what they say from ``cell``: STOP and every open direction."""
    return (*layout.open_directions[cell], STOP)


def ghost_legal_actions(layout: Layout, cell: int, last_direction: int) -> tuple[int, ...]:
    """A ghost's legal directions: never STOP, and no reversing except at a dead end."""
    return layout.ghost_moves[cell][last_direction]


def pacman_action_mask(layout: Layout, cell: int) -> np.ndarray:
    """int8 mask over pacman's 5 actions: 1 where the action is legal."""
    mask = np.zeros(len(PACMAN_ACTIONS), dtype=np.int8)
    mask[list(pacman_legal_actions(layout, cell))] = 1
    return mask


def ghost_action_mask(layout: Layout, cell: int, last_direction: int) -> np.ndarray:
    """int8 mask over a ghost's 4 actions: 1 where the direction is legal."""
    mask = np.zeros(len(GHOST_ACTIONS), dtype=np.int8)
    mask[list(ghost_legal_actions(layout, cell, last_direction))] = 1
    return mask


@functools.lru_cache(maxsize=32)
def action_mask_tables(
    layout: Layout,
) -> tuple[tuple[np.ndarray, ...], tuple[tuple[np.ndarray, ...], ...]]:
    """Read-only masks for every cell: pacman's ``[cell]`` and a ghost's ``[cell][last_direction]``.

    Built once per layout, so that an info costs a copy of a mask rather than computing one.
    """
    pacman = []
    ghost = []
    for cell in range(layout.cells):
        mask = pacman_action_mask(layout, cell)
        mask.setflags(write=False)
        pacman.append(mask)
        by_direction = []
        for last in PACMAN_ACTIONS:
            mask = ghost_action_mask(layout, cell, last)
            mask.setflags(write=False)
            by_direction.append(mask)
        ghost.append(tuple(by_direction))
    return tuple(pacman), tuple(ghost)


def move_pacman(state: PacmanState, action: int) -> int:
    """Move pacman one cell (a move into a wall, like STOP, leaves it where it is), eat, collide.

    Pays the time penalty, eats a pellet (+10; the last one +500 and the maze is cleared) or a
    power pellet (every ghost scared for its next 40 moves), then checks every ghost in index
    order for a collision.
    """
    layout = state.layout
    old = state.pacman
    cell = layout.step[old][action]
    state.pacman = cell
    if cell != old:
        state.pacman_facing = action
    state.pacman_moves += 1
    change = -TIME_PENALTY
    if cell in state.pellets:
        state.pellets.remove(cell)
        state.eaten.append(cell)
        state.pellets_eaten += 1
        change += PELLET_SCORE
        if not state.pellets:
            change += CLEAR_SCORE
            state.outcome = CLEARED
    elif cell in state.power_pellets:
        state.power_pellets.remove(cell)
        state.eaten.append(cell)
        state.power_pellets_eaten += 1
        state.scared[:] = [SCARED_MOVES] * len(state.scared)
    for index in range(len(state.ghosts)):
        change += collide(state, index)
    state.score += change
    return change


def move_ghost(state: PacmanState, index: int, action: int) -> int:
    """Move ghost ``index`` one cell, count down its scared moves, then check it against pacman.

    An illegal action (into a wall, or reversing away from a dead end) is replaced by the first
    legal direction turning clockwise from it, so a ghost always moves.
    """
    layout = state.layout
    cell = state.ghosts[index]
    direction = layout.ghost_resolved[cell][state.ghost_directions[index]][action]
    state.ghosts[index] = layout.step[cell][direction]
    state.ghost_directions[index] = direction
    if state.scared[index]:
        state.scared[index] -= 1
    change = collide(state, index)
    state.score += change
    return change


def collide(state: PacmanState, index: int) -> int:
    """Resolve ghost ``index`` meeting pacman, if it does; return the score change.

    A scared ghost is eaten (+200) and goes back to its start, unscared; an unscared one catches
    pacman (-500, the match is lost) unless pacman has just cleared the maze.
    """
    if state.ghosts[index] != state.pacman:
        return 0
    if state.scared[index]:
        state.ghosts[index] = state.layout.ghost_starts[index]
        state.ghost_directions[index] = STOP
        state.scared[index] = 0
        state.ghosts_eaten += 1
        return GHOST_SCORE
    if state.outcome != PLAYING:
        return 0
    state.outcome = CAUGHT
    return -CAUGHT_PENALTY
