"""A replay buffer of match samples, for an outer loss evaluated off-policy (the Atari agents).

"We use a replay buffer to store samples from matches. After each practice phase, we evaluate the
meta-objective (A2C loss function) using the updated policy parameters on a batch of match samples
from the replay buffer" (the paper's Appendix). Each sample keeps what that loss needs: s, a, the
behaviour probability log μ(a|s) of the policy that played it (for the ratio π_θ''/μ) and the return
target the learner computed when it was played. Frames stay uint8, so the paper's 12,000 stacked
84x84 Pong frames take 340 MB. ``prepare`` (the learner network's) turns each observation into
what the network's first layer reads as it is stored, once, rather than at every draw: PacMan's
centred grid, which a batch of 1,000 needs at each of meta_gradient's η steps.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Annotated

import numpy as np
import torch
from annotated_types import Ge

from .maths.samples import MatchSamples
from .rollout import Rollout
from .settings import check_value


class ReplayBuffer:
    """The latest ``capacity`` match samples; ``sample(n)`` draws n of them without replacement;
    observations are stored as ``prepare`` makes them (as they are when it is None)."""

    def __init__(
        self,
        capacity: int,
        rng: np.random.Generator,
        prepare: Callable[[torch.Tensor], torch.Tensor] | None = None,
    ) -> None:
        check_value("capacity", capacity, Annotated[int, Ge(1)])
        self.capacity = capacity
        self.rng = rng
        self.prepare = prepare
        self.size = 0
        self._next = 0  # where the next sample goes (the oldest is overwritten first)
        self._obs: np.ndarray | None = None
        self._actions = np.zeros(capacity, dtype=np.int64)
        self._log_mu = np.zeros(capacity, dtype=np.float32)
        self._returns = np.zeros(capacity, dtype=np.float32)

    def __len__(self) -> int:
        return self.size

    def add(self, match: Rollout) -> None:
        """Store every step of a match rollout that carries its returns."""
        if match.practice:
            raise ValueError("the replay buffer holds match samples, got a practice rollout")
        if match.returns is None:
            raise ValueError("replayed samples need their returns: the rollout has none")
        count = min(match.steps, self.capacity)
        kept = match.obs[-count:]
        if self.prepare is not None:
            with torch.no_grad():
                kept = self.prepare(kept)
        obs = kept.numpy()
        if self._obs is None:
            self._obs = np.zeros((self.capacity, *obs.shape[1:]), dtype=obs.dtype)
        rows = (self._next + np.arange(count)) % self.capacity
        self._obs[rows] = obs
        self._actions[rows] = match.actions.numpy()[-count:]
        self._log_mu[rows] = match.behaviour_log_probs.numpy()[-count:]
        self._returns[rows] = match.returns.numpy()[-count:]
        self._next = int((self._next + count) % self.capacity)
        self.size = min(self.size + count, self.capacity)

    def sample(self, count: int, rng: np.random.Generator | None = None) -> MatchSamples:
        """``min(count, len(self))`` distinct stored samples, drawn uniformly (with ``rng``, or
        the buffer's own generator: a diagnostic's draws must not move the learning's)."""
        if self.size == 0 or self._obs is None:
            raise ValueError("the replay buffer is empty")
        rng = self.rng if rng is None else rng
        rows = np.sort(rng.choice(self.size, size=min(count, self.size), replace=False))
        return MatchSamples(
            obs=torch.from_numpy(self._obs[rows]),
            actions=torch.from_numpy(self._actions[rows]),
            behaviour_log_probs=torch.from_numpy(self._log_mu[rows]),
            returns=torch.from_numpy(self._returns[rows]),
        )
