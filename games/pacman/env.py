"""The PettingZoo AEC env of PacMan: arguments, agents and spaces around :class:`.rules.PacmanGame`.

The manual (agents, spaces, reward timing, arguments) is the docstring of
:mod:`practice_bench.games.pacman_v1`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

from ..aec_env import OBS_TYPES, VARIANTS, CycleAECEnv, check_choice, check_int, env_metadata
from .constants import (
    DEFAULT_LAYOUT,
    DEFAULT_MAX_CYCLES,
    DEFAULT_NUM_GHOSTS,
    DIRECTION_NAMES,
    GHOST_ACTIONS,
    PACMAN_ACTIONS,
)
from .layout import load_layout, registered_layouts
from .observation import DirectionDrawer, FeatureDrawer, PixelDrawer, observation_space
from .rules import PacmanGame
from .state import PACMAN, ghost_names

PACMAN_MEANINGS = tuple(DIRECTION_NAMES[action] for action in PACMAN_ACTIONS)
GHOST_MEANINGS = tuple(DIRECTION_NAMES[action] for action in GHOST_ACTIONS)
# PacMan's own observation beside the games' two: the features each move leads to.
PACMAN_OBS_TYPES = (*OBS_TYPES, "directions")


class PacmanEnv(CycleAECEnv):
    """PacMan as an AEC env; see :mod:`practice_bench.games.pacman_v1` for the manual."""

    metadata = env_metadata("pacman_v1", render_fps=10)

    @classmethod
    def data_files(cls, kwargs: Mapping[str, Any]) -> dict[str, Path]:
        """The layout's file: a registered layout's shipped one, or the path given."""
        layout = kwargs.get("layout", DEFAULT_LAYOUT)
        registered = registered_layouts()
        if isinstance(layout, str) and layout in registered:
            return {"layout": registered[layout]}
        return {"layout": Path(layout)}

    action_meanings = PACMAN_MEANINGS

    def __init__(
        self,
        variant: str = "match",
        layout: str | os.PathLike[str] = DEFAULT_LAYOUT,
        num_ghosts: int | None = None,
        obs_type: str = "pixels",
        max_cycles: int | None = None,
        render_mode: str | None = None,
    ) -> None:
        check_choice("variant", variant, VARIANTS)
        check_choice("obs_type", obs_type, PACMAN_OBS_TYPES)
        self.variant = variant
        self.obs_type = obs_type
        self.layout = load_layout(layout)
        starts = len(self.layout.ghost_starts)
        if variant == "practice":
            if num_ghosts not in (None, 0):
                raise ValueError(
                    f"num_ghosts={num_ghosts!r} is not allowed with variant='practice': the "
                    "practice maze has no ghosts; leave num_ghosts out (or pass 0)"
                )
            self.num_ghosts = 0
        else:
            wanted = DEFAULT_NUM_GHOSTS if num_ghosts is None else num_ghosts
            self.num_ghosts = check_int("num_ghosts", wanted, 0)
            if self.num_ghosts > starts:
                raise ValueError(
                    f"num_ghosts={self.num_ghosts} is not allowed: layout {self.layout.name!r} "
                    f"has {starts} ghost start{'s' if starts != 1 else ''} ('G'), so at most "
                    f"{starts} ghosts"
                )
        super().__init__(
            max_cycles=self.default_max_cycles(variant) if max_cycles is None else max_cycles,
            render_mode=render_mode,
        )
        self.possible_agents = [PACMAN, *ghost_names(self.num_ghosts)]
        drawers: dict[str, type[PixelDrawer | FeatureDrawer | DirectionDrawer]] = {
            "pixels": PixelDrawer,
            "features": FeatureDrawer,
            "directions": DirectionDrawer,
        }
        self._drawer: PixelDrawer | FeatureDrawer | DirectionDrawer = drawers[obs_type](self.layout)
        # One space object per agent, so that seeding one agent's space leaves the others alone.
        self.observation_spaces = {
            agent: observation_space(obs_type, self.layout) for agent in self.possible_agents
        }
        self.action_spaces = {
            agent: spaces.Discrete(len(PACMAN_ACTIONS if agent == PACMAN else GHOST_ACTIONS))
            for agent in self.possible_agents
        }

    @staticmethod
    def default_max_cycles(variant: str) -> int:  # type: ignore[override]
        """Cycles before truncation when max_cycles is None: the paper's match limit, or its
        practice length."""
        return DEFAULT_MAX_CYCLES[variant]

    def _new_game(self, rng: np.random.Generator) -> PacmanGame:
        # The rules have no chance in them; seeds matter through the policies that drive agents.
        return PacmanGame(self.layout, self.num_ghosts, self.variant == "practice", self._drawer)

    def _action_error(self, agent: str, action: object) -> str:
        meanings = PACMAN_MEANINGS if agent == PACMAN else GHOST_MEANINGS
        allowed = ", ".join(f"{i} ({name})" for i, name in enumerate(meanings))
        return f"action {action!r} for agent {agent!r} is out of range; allowed actions: {allowed}"

    def __repr__(self) -> str:
        return (
            f"pacman_v1.raw_env(variant={self.variant!r}, layout={self.layout.name!r}, "
            f"num_ghosts={self.num_ghosts}, obs_type={self.obs_type!r}, "
            f"max_cycles={self.max_cycles}, render_mode={self.render_mode!r})"
        )
