"""One PacMan episode as the :class:`practice_bench.games.base.Game` the AEC adapter drives.

``act`` applies each agent's move at once, collisions included (see :mod:`.rules`); ``advance``
closes the cycle and turns the score the cycle made into rewards: pacman's reward is the change
in the match score, each ghost's its negative; in practice every reward is 0.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .layout import Layout
from .observation import FeatureDrawer, PixelDrawer
from .rules import action_mask_tables, move_ghost, move_pacman
from .state import PACMAN, PLAYING, ghost_names, initial_state


class PacmanGame:
    """The rules core of one episode; built fresh by the env on every reset."""

    def __init__(
        self, layout: Layout, num_ghosts: int, practice: bool, drawer: PixelDrawer | FeatureDrawer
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
            frame = self._frame = self._drawer.draw(self.state)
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
        from .viewer import render_frame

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
        return render_frame(state, status)
