"""A practice method of a user's own, loaded by the tests with --methods-from."""

from collections import Counter

import torch

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class CountNovelty(PracticeMethod):
    """Practise arriving where practice has rarely been: reward 1/(1 + visits of s_{t+1})."""

    name = "count_novelty"

    def __init__(self, learner, options=None):  # type: ignore[no-untyped-def]
        super().__init__(learner, options)
        self.visits: Counter = Counter()

    def practice_reward(self, practice):  # type: ignore[no-untyped-def]
        states = [tuple(s.flatten().tolist()) for s in practice.next_obs]
        return torch.tensor([1.0 / (1 + self.visits[s]) for s in states])

    def learn_from_practice(self, practice, update):  # type: ignore[no-untyped-def]
        self.visits.update(tuple(s.flatten().tolist()) for s in practice.next_obs)
