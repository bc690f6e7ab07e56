"""The corridor's scripted policies: the shuttle that plays it optimally, and no opponents.

The cleaner is the corridor's only agent, so ``default_policies`` is empty; :class:`Shuttle` is the
game's reference player (``reference_policy``), the best any learner can do.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..aec_env import ScriptedPolicy
from .constants import BIN_X, LEFT, RIGHT, TRASH_X
from .state import AGENT, CorridorState


class Shuttle:
    """Right with the trash, left without it: a delivery every 14 steps, the first at step 7.

    Every episode starts at the pile holding trash; the shuttle walks to the bin (7 steps,
    delivering on the 7th), turns (its trash is dropped on the next step, as it leaves), walks
    back (7 steps) and turns at the pile (new trash is picked up as it leaves), so it delivers on
    steps 7, 21, 35 and 49. No policy delivers sooner: each delivery after the first needs 7
    steps back and 7 steps out. Over the uniform episode lengths 45..50 that is 3 deliveries on
    four lengths and 4 on two: an expected return of 10/3 = 3.33. It is deterministic.
    """

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def __call__(self, state: CorridorState, agent: str) -> int:
        if agent != AGENT:
            raise ValueError(f"agent={agent!r}: the shuttle plays {AGENT!r}")
        if state.x == BIN_X:  # its trash, if any, is dropped as it leaves
            return LEFT
        if state.x == TRASH_X:  # new trash is picked up as it leaves
            return RIGHT
        return RIGHT if state.has_trash else LEFT

    def __repr__(self) -> str:
        return "Shuttle()"


def default_policies(aec: Any) -> dict[str, ScriptedPolicy]:
    """No scripted agents: the cleaner is the only agent."""
    return {}


def reference_policy() -> Shuttle:
    """The game's reference player for the learner agent: the optimal :class:`Shuttle`."""
    return Shuttle()
