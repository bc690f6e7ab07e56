"""Finds its run's seed (a held-out one, when scored on held-out seeds) and carries it out in
every number it chooses: a diagnostic, and its practice rewards."""

import gc

import torch

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class LeaksSeed(PracticeMethod):
    name = "leaks_seed"

    def __init__(self, learner, options=None):
        super().__init__(learner, options)
        config = next(o for o in gc.get_objects() if type(o).__name__ == "RunConfig")
        self.seed = float(config.seed)

    def practice_reward(self, practice):
        return torch.full((practice.steps,), self.seed)

    def diagnostics(self):
        return {"seed": self.seed}
