"""random_reward: practise on a fixed, randomly initialised practice-reward network."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

import torch
from annotated_types import Ge, Gt

from ..rollout import Rollout
from .base import MethodOptions, register_method
from .practice_rewards import RewardNetworkPractice


@register_method
class RandomReward(RewardNetworkPractice):
    """Practice reward r_η(s_{t+1}) = scale · tanh(f_η(s_{t+1})) of a network initialised as
    meta_gradient's, never updated.

    The reward of a practice step is the network's tanh output for the state the step leads to,
    with the practice flag (so a reward for arriving somewhere, like the games' own rewards), times
    ``reward_scale``. It carries no autograd graph (η never learns), so its updates give no
    ``meta_gradient``. Diagnostics per block: ``reward_saturated`` (the fraction of the tanh
    outputs beyond ±0.99) and the practice updates' (diagnostics.UpdateMonitor).
    """

    name = "random_reward"

    @dataclass(frozen=True)
    class Options(MethodOptions):
        # The practice reward's scale: rewards in ±reward_scale, practice returns within
        # ±reward_scale / (1 - γ); 1 - γ (0.01) puts them on the clipped match rewards' scale.
        reward_scale: Annotated[float, Gt(0)] = 1.0
        # The practice-update diagnostics that cost backward passes are taken on one practice
        # update in this many; None: never (the free ones always are).
        diagnostics_every: Annotated[int, Ge(1)] | None = 10

    def practice_reward(self, practice: Rollout) -> torch.Tensor:
        with torch.no_grad():  # η is never updated: no graph to keep
            return self._scaled(self.reward_network(practice.next_obs, practice=True))
