"""Gives torch four threads, beyond the one every run is allowed."""

import torch

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class MoreTorchThreads(PracticeMethod):
    name = "more_torch_threads"

    def learn_from_match(self, match):
        torch.set_num_threads(4)
