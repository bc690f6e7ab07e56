"""The corridor's AEC adapter: validates the arguments, declares the spaces, builds a game per
episode with a length drawn from the env's seeded generator.

Everything else (agent selection, dead steps, reward accumulation, max_cycles) is the shared
:class:`~practice_bench.games.aec_env.CycleAECEnv`; the manual is the docstring of
:mod:`practice_bench.games.corridor_v1`.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from ..aec_env import MAX_CYCLES, VARIANTS, CycleAECEnv, check_choice, check_int, env_metadata
from .constants import ACTION_MEANINGS, DEFAULT_MAX_LENGTH, DEFAULT_MIN_LENGTH
from .observation import observation_space
from .rules import CorridorGame
from .state import AGENT


class CorridorEnv(CycleAECEnv):
    """The corridor as an AEC env; see the corridor_v1 manual for the rules and arguments."""

    metadata = env_metadata("corridor_v1", render_fps=10)
    action_meanings = ACTION_MEANINGS

    def __init__(
        self,
        variant: str = "match",
        min_length: int = DEFAULT_MIN_LENGTH,
        max_length: int = DEFAULT_MAX_LENGTH,
        max_cycles: int | None = None,
        render_mode: str | None = None,
    ) -> None:
        check_choice("variant", variant, VARIANTS)
        self.min_length = check_int("min_length", min_length, 1, MAX_CYCLES)
        self.max_length = check_int("max_length", max_length, self.min_length, MAX_CYCLES)
        if max_cycles is None:
            max_cycles = self.default_max_cycles(self.max_length)
        super().__init__(max_cycles=max_cycles, render_mode=render_mode)
        self.variant = variant
        self.possible_agents = [AGENT]
        self.observation_spaces = {AGENT: observation_space()}
        self.action_spaces = {AGENT: spaces.Discrete(len(ACTION_MEANINGS))}

    @staticmethod
    def default_max_cycles(max_length: int) -> int:  # type: ignore[override]
        """Steps before truncation when max_cycles is None: the longest episode, so that an
        episode always terminates and is never truncated."""
        return max_length

    def _new_game(self, rng: np.random.Generator) -> CorridorGame:
        length = int(rng.integers(self.min_length, self.max_length + 1))
        return CorridorGame(self.variant, length)
