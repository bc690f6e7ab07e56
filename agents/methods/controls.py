"""Controls for the reproduction study: practice whose reward is known to be useless or useful.

* ``zero_reward``: every practice reward 0. The learner still takes its practice updates (the
  value and entropy terms move θ, and so do A2C's RMSProp statistics), so it separates what the
  act of practising does from what a practice reward does.
* ``oracle_reward``: the game's own oracle (each game module's ``oracle_reward``), read from what
  the practice env shows: a delivery in the corridor, a return off the paddle in Pong, a pellet
  eaten in PacMan. If practising on it does not beat match_only, no learned reward would.

Both report random_reward's practice-update diagnostics.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Annotated, Any

import numpy as np
import torch
from annotated_types import Ge, Gt

from practice_bench.games import get_game

from ..rollout import Rollout
from .base import MethodOptions, register_method
from .practice_rewards import MonitoredPractice


@register_method
class ZeroReward(MonitoredPractice):
    """Practice with every reward 0: the practice updates without a practice reward."""

    name = "zero_reward"

    @dataclass(frozen=True)
    class Options(MethodOptions):
        diagnostics_every: Annotated[int, Ge(1)] | None = 10  # as random_reward's


@register_method
class OracleReward(MonitoredPractice):
    """Practice on the game's oracle reward (the module docstring), times ``reward_scale``.

    Needs feature observations (pixels do not show a return or a pellet as numbers); the game is
    the run's, filled in by ``resolve_options``.
    """

    name = "oracle_reward"

    @dataclass(frozen=True)
    class Options(MethodOptions):
        game: str | None = None  # the game module ("pong_v1"); None: the run's match env's
        reward_scale: Annotated[float, Gt(0)] = 1.0  # each oracle event is worth this
        diagnostics_every: Annotated[int, Ge(1)] | None = 10  # as random_reward's

    @classmethod
    def resolve_options(cls, options: Any, learner: str, game: str) -> Any:
        chosen = options.game or game
        module = get_game(chosen).load()  # raises, naming the known games
        if not hasattr(module, "oracle_reward"):
            raise ValueError(f"game {chosen!r} has no oracle_reward")
        return replace(options, game=chosen)

    def __init__(self, learner: Any, options: Any = None) -> None:
        super().__init__(learner, options)
        if self.options.game is None:
            raise ValueError("oracle_reward needs its game: run it through the harness, or pass it")
        self.oracle = get_game(self.options.game).load().oracle_reward
        # A2C's env copies give feature grids channels first; the oracles read them as the game
        # gives them, channels last.
        self.channels_first = learner.name == "a2c"

    def practice_reward(self, practice: Rollout) -> torch.Tensor:
        obs, next_obs = practice.obs.numpy(), practice.next_obs.numpy()
        if self.channels_first and obs.ndim == 4:
            obs, next_obs = np.moveaxis(obs, 1, -1), np.moveaxis(next_obs, 1, -1)
        rewards = self.oracle(obs, next_obs)
        return torch.from_numpy(rewards * np.float32(self.options.reward_scale))
