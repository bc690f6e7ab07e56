"""Returns NaN practice rewards."""

import torch

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class NanRewards(PracticeMethod):
    name = "nan_rewards"

    def practice_reward(self, practice):
        return torch.full((practice.steps,), float("nan"))
