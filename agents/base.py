"""What both learners share: the interface practice methods see, acting, and the practice step.

A learner owns the policy and every update of it. Methods see only what :class:`Learner` lists;
:meth:`LearnerBase.practise` is the one place a practice rollout turns into a practice update:
the method rewards the rollout, the learner updates on those rewards, the method learns from the
update.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
import torch

from .errors import check_finite
from .rollout import Rollout

if TYPE_CHECKING:
    from .methods.base import PracticeMethod


class Learner(Protocol):
    """What a learner offers to practice methods."""

    name: str  # "reinforce", "a2c"
    discount: float
    n_actions: int
    progress: float  # the fraction of the run's blocks already played, for annealing

    def new_network(self, out_size: int, squash: str | None = None) -> torch.nn.Module:
        """A network of the learner's architecture and flag handling (``network(obs,
        practice=True)``), for a method's rewards or predictors."""
        ...


def sample_actions(log_probs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One action per row of ``log_probs`` [B, A], drawn from its categorical distribution
    (one uniform number per row, compared with the cumulative probabilities)."""
    cumulative = np.exp(log_probs).cumsum(1)
    draws = rng.random(len(log_probs))[:, None] * cumulative[:, -1:]
    return np.minimum((cumulative <= draws).sum(1), log_probs.shape[1] - 1)


class LearnerBase:
    """A learner's bookkeeping: its update counts and the method it plays with (both named in
    errors), the run's progress, and the practice step."""

    name = ""

    def __init__(self) -> None:
        self.progress = 0.0  # the fraction of the run's blocks played (the session sets it)
        self.updates = {"match": 0, "practice": 0}
        self.method_name = ""

    def practice_update(self, rollout: Rollout, rewards: torch.Tensor) -> Any:
        """θ' -> θ'' on ``rewards`` for ``rollout``; the object a method differentiates through."""
        raise NotImplementedError

    def practise(self, rollout: Rollout, method: PracticeMethod) -> torch.Tensor:
        """One practice update on ``rollout`` with ``method``'s practice rewards, then the method's
        ``learn_from_practice``; returns the rewards, detached.

        The rewards are checked first (shape [T], finite), so that a faulty method fails naming
        itself, not deep inside the update.
        """
        rewards = method.practice_reward(rollout)
        if rewards.shape != (rollout.steps,):
            raise ValueError(
                f"{type(method).__name__}.practice_reward returned shape {list(rewards.shape)}; "
                f"expected [{rollout.steps}]"
            )
        where = f"practice update {self.updates['practice'] + 1} of the {self.name} learner"
        check_finite(rewards.detach(), method.name, where, "practice reward")
        update = self.practice_update(rollout, rewards)
        method.learn_from_practice(rollout, update)
        return rewards.detach()
