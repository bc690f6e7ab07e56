"""The rules of PacMan as the Berkeley (CS188) game: moves, legal actions, collisions, scoring,
and the rules core :class:`PacmanGame` that plays one episode with them.

Each move function applies one agent's move to the :class:`~.state.PacmanState` it is given,
checks collisions right after it (so that pacman and a ghost can never pass through each other),
and returns the change in the match score it caused. Nothing else is read or written.

:class:`PacmanGame` is the :class:`practice_bench.games.aec_env.Game` the AEC adapter drives:
``act`` applies each agent's move at once, collisions included; ``advance`` closes the cycle and
turns the score the cycle made into rewards: pacman's reward is the change in the match score,
each ghost's its negative; in practice every reward is 0.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from .constants import (
    CAUGHT_PENALTY,
    CLEAR_SCORE,
    GHOST_ACTIONS,
    GHOST_SCORE,
    PACMAN_ACTIONS,
    PELLET_SCORE,
    SCARED_MOVES,
    STOP,
    TIME_PENALTY,
)
from .layout import Layout
from .observation import DirectionDrawer, FeatureDrawer, PixelDrawer
from .state import CAUGHT, CLEARED, PACMAN, PLAYING, PacmanState, ghost_names, initial_state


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


class PacmanGame:
    """The rules core of one episode; built fresh by the env on every reset."""

    def __init__(
        self,
        layout: Layout,
        num_ghosts: int,
        practice: bool,
        drawer: PixelDrawer | FeatureDrawer | DirectionDrawer,
    ) -> None:
        ghosts = ghost_names(num_ghosts)
        self.agents: tuple[str, ...] = (PACMAN, *ghosts)
        self.state = initial_state(layout, num_ghosts)
        self.practice = practice
        self.terminated = False
        self.rewards: dict[str, float] = dict.fromkeys(self.agents, 0.0)
        self._ghost_index = {name: index for index, name in enumerate(ghosts)}
        self._cycle_score = 0
        self._drawer = drawer
        self._frame: np.ndarray | None = None  # the observation of the current state, once drawn
        self._pacman_masks, self._ghost_masks = action_mask_tables(layout)
        self._counters: dict[str, Any] = self._count()
        self._infos: dict[str, dict[str, Any]] = {}  # the infos handed out for this cycle

    def act(self, agent: str, action: int) -> None:
        if self.terminated:
            return
        state = self.state
        if agent == PACMAN:
            eaten = state.ghosts_eaten
            self._cycle_score += move_pacman(state, action)
            if state.ghosts_eaten != eaten:
                self._refresh_ghost_masks()
        else:
            self._cycle_score += move_ghost(state, self._ghost_index[agent], action)
        self._frame = None
        if state.outcome != PLAYING:
            self.terminated = True

    def advance(self) -> None:
        reward = 0.0 if self.practice else float(self._cycle_score)
        self._cycle_score = 0
        ghost_reward = -reward if reward else 0.0
        rewards = self.rewards
        for agent in self.agents:
            rewards[agent] = ghost_reward
        rewards[PACMAN] = reward
        self._counters = self._count()

    def observe(self, agent: str) -> np.ndarray:
        frame = self._frame
        if frame is None:
            frame = self._frame = self._drawer.draw(self.state, agent)
        return frame.copy()

    def _count(self) -> dict[str, Any]:
        state = self.state
        counters: dict[str, Any] = {
            "pellets_eaten": state.pellets_eaten,
            "power_pellets_eaten": state.power_pellets_eaten,
            "pellets_left": len(state.pellets),
            "outcome": int(state.outcome),
        }
        if not self.practice:
            counters["ghosts_eaten"] = state.ghosts_eaten
            counters["score"] = state.score
        return counters

    def info(self, agent: str) -> dict[str, Any]:
        info = {**self._counters, "action_mask": self._mask(agent)}
        self._infos[agent] = info
        return info

    def _mask(self, agent: str) -> np.ndarray:
        state = self.state
        if agent == PACMAN:
            mask = self._pacman_masks[state.pacman]
        else:
            index = self._ghost_index[agent]
            mask = self._ghost_masks[state.ghosts[index]][state.ghost_directions[index]]
        return mask.copy()  # users keep what infos give them

    def _refresh_ghost_masks(self) -> None:
        """A ghost that pacman's move sent home acts from there later in this cycle: its mask must
        say so before it acts, not only when the cycle ends."""
        for agent, info in self._infos.items():
            if agent != PACMAN:
                info["action_mask"] = self._mask(agent)

    def render_rgb(self) -> np.ndarray:
        from .viewer import draw_frame  # late: pygame is imported only when a frame is drawn

        state = self.state
        if self.practice:
            status = (
                f"practice   eaten {state.pellets_eaten} pellets, {state.power_pellets_eaten} power"
            )
        else:
            status = f"score {state.score}"
        status += f"   pellets left {len(state.pellets)}   move {state.pacman_moves}"
        if state.outcome != PLAYING:
            status += f"   {state.outcome.name.lower()}"
        return draw_frame(state, status)
