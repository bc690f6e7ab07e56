"""random_reward: practise on a fixed, randomly initialised practice-reward network."""

from __future__ import annotations

import torch

from ..rollout import Rollout
from .base import PracticeMethod, register_method


@register_method
class RandomReward(PracticeMethod):
    """Practice reward r_η(s_{t+1}) of a network initialised as meta_gradient's, never updated.

    The reward of a practice step is the network's tanh output for the state the step leads to,
    with the practice flag (so a reward for arriving somewhere, like the games' own rewards). It
    carries no autograd graph (η never learns), so its updates give no ``meta_gradient``.
    """

    name = "random_reward"

    def __init__(self, learner, options=None) -> None:  # type: ignore[no-untyped-def]
        super().__init__(learner, options)
        self.reward_network = learner.new_network(1, squash="tanh")

    def practice_reward(self, practice: Rollout) -> torch.Tensor:
        with torch.no_grad():  # η is never updated: no graph to keep
            return self.reward_network(practice.next_obs, practice=True).squeeze(1)
