"""Pong's AEC adapter: validates the arguments, declares the spaces, builds a game per episode.

Everything else (agent selection, dead steps, reward accumulation, max_cycles) is the shared
:class:`~practice_bench.games.aec_env.CycleAECEnv`; the rules are in games/pong/rules.py.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from ..aec_env import OBS_TYPES, VARIANTS, CycleAECEnv, check_choice, check_int, env_metadata
from .constants import (
    ACTION_MEANINGS,
    DEFAULT_MATCH_MAX_CYCLES,
    DEFAULT_POINTS_TO_WIN,
    DEFAULT_PRACTICE_MAX_CYCLES,
    MAX_FRAME_SKIP,
    MAX_POINTS,
    PHYSICS_HZ,
)
from .observation import observation_space
from .rules import PongGame
from .state import OPPONENTS, PongConfig

ENV_NAME = "pong_v1"


class PongEnv(CycleAECEnv):
    """The unwrapped pong_v1 AEC env; its arguments are described in the pong_v1 manual."""

    # "human" shows one frame per decision: real time at the default frame_skip of 4.
    metadata = env_metadata(ENV_NAME, render_fps=PHYSICS_HZ // 4)
    action_meanings = ACTION_MEANINGS

    def __init__(
        self,
        variant: str = "match",
        opponent: str | None = None,
        obs_type: str = "pixels",
        frame_skip: int = 4,
        points_to_win: int | None = None,
        max_cycles: int | None = None,
        render_mode: str | None = None,
    ) -> None:
        check_choice("variant", variant, VARIANTS)
        if variant == "practice":
            # Arguments that mean nothing in practice are refused rather than silently ignored.
            for name, value in (("opponent", opponent), ("points_to_win", points_to_win)):
                if value is not None:
                    raise ValueError(
                        f"{name}={value!r} is not allowed with variant='practice': the practice "
                        f"court has a wall instead of an opponent and no score; leave {name} unset"
                    )
        else:
            opponent = "cpu" if opponent is None else opponent
            check_choice("opponent", opponent, OPPONENTS)
            if points_to_win is None:
                points_to_win = DEFAULT_POINTS_TO_WIN
            points_to_win = check_int("points_to_win", points_to_win, 1, MAX_POINTS)
        check_choice("obs_type", obs_type, OBS_TYPES)
        frame_skip = check_int("frame_skip", frame_skip, 1, MAX_FRAME_SKIP)
        super().__init__(
            max_cycles=self.default_max_cycles(variant) if max_cycles is None else max_cycles,
            render_mode=render_mode,
        )
        self.config = PongConfig(
            variant=variant,
            opponent=opponent,
            obs_type=obs_type,
            frame_skip=frame_skip,
            points_to_win=points_to_win,
        )
        self.possible_agents = list(self.config.agents)
        self.observation_spaces = {
            agent: observation_space(obs_type) for agent in self.possible_agents
        }
        self.action_spaces = {
            agent: spaces.Discrete(len(ACTION_MEANINGS)) for agent in self.possible_agents
        }

    @staticmethod
    def default_max_cycles(variant: str) -> int:  # type: ignore[override]
        """Decisions before truncation when max_cycles is None: ALE Pong's limit in a match, the
        paper's practice period in practice."""
        return DEFAULT_PRACTICE_MAX_CYCLES if variant == "practice" else DEFAULT_MATCH_MAX_CYCLES

    def _new_game(self, rng: np.random.Generator) -> PongGame:
        return PongGame(self.config, rng)
