"""visit_counts: practise going where practice has rarely been.

The README's worked example of a practice method, submitted as a leaderboard entry: the template
a submitter copies. The practice reward of a step is 1/sqrt(1 + n), n the number of times
practice has arrived in the step's next observation before; the counts never reset, so practice
spreads over the states the practice env can reach.
"""

import math
from collections import Counter
from dataclasses import dataclass
from typing import Annotated

import torch
from annotated_types import Gt

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class VisitCounts(PracticeMethod):
    """Practise going where practice has rarely been: reward scale/sqrt(1 + visits of s_{t+1})."""

    name = "visit_counts"

    @dataclass(frozen=True)
    class Options:
        scale: Annotated[float, Gt(0)] = 1.0  # the reward of a state never visited

    def __init__(self, learner, options=None):
        super().__init__(learner, options)
        self.visits = Counter()

    @staticmethod
    def _keys(observations):
        return [tuple(o.flatten().tolist()) for o in observations]

    def practice_reward(self, practice):
        scale = self.options.scale
        rewards = [scale / math.sqrt(1 + self.visits[key]) for key in self._keys(practice.next_obs)]
        return torch.tensor(rewards)

    def learn_from_practice(self, practice, update):
        self.visits.update(self._keys(practice.next_obs))
