"""visit_counts: practise going where practice has rarely been.

The README's worked example of a practice method, submitted as a leaderboard entry: the template
a submitter copies. The practice reward of a step is scale/sqrt(1 + n), n the number of times
practice has arrived in the step's next observation before; the counts never reset, so practice
spreads over the states the practice env can reach.

The counts live in a table of fixed size, indexed by a hash of each observation's bytes: its
memory is the same however many states practice meets (a count per distinct state grew without
bound in PacMan and failed its runs at their memory limit). States whose hashes collide share a
count, rarely among the few thousand states a run's practice reaches.
"""

import hashlib
from dataclasses import dataclass
from typing import Annotated

import numpy as np
import torch
from annotated_types import Gt

from practice_bench.agents.methods import PracticeMethod, register_method

BUCKETS = 2**16  # 512 KiB of counts


def buckets(observations):
    """The table's index of each observation [T, ...]."""
    digests = (hashlib.blake2b(o.numpy().tobytes(), digest_size=8).digest() for o in observations)
    return np.array([int.from_bytes(d, "little") % BUCKETS for d in digests], dtype=np.int64)


@register_method
class VisitCounts(PracticeMethod):
    """Practise going where practice has rarely been: reward scale/sqrt(1 + visits of s_{t+1})."""

    name = "visit_counts"

    @dataclass(frozen=True)
    class Options:
        scale: Annotated[float, Gt(0)] = 1.0  # the reward of a state never visited

    def __init__(self, learner, options=None):
        super().__init__(learner, options)
        self.visits = np.zeros(BUCKETS, dtype=np.int64)

    def practice_reward(self, practice):
        counts = self.visits[buckets(practice.next_obs)]
        return torch.from_numpy(self.options.scale / np.sqrt(1.0 + counts)).float()

    def learn_from_practice(self, practice, update):
        np.add.at(self.visits, buckets(practice.next_obs), 1)
