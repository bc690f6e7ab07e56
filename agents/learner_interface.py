"""What both learners share: the interface practice methods see, acting, and the practice step.

A learner owns the policy and every update of it. Methods see only what :class:`Learner` lists
(a :class:`LearnerView` of the learner); :meth:`LearnerBase.practise` is the one place a practice
rollout turns into a practice update: the method rewards the rollout, the learner updates on
those rewards, the method learns from the update. Every call of a method's hook is guarded
(:meth:`LearnerBase.call_hook`): a hook that changes the policy's parameters fails the run as
tampering (:class:`PolicyGuard`).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Literal, Protocol

import numpy as np
import torch

from .errors import check_finite
from .rollout import Rollout

Checks = Literal["versions", "checksum"]

if TYPE_CHECKING:
    from .integrity import Integrity
    from .methods.base import PracticeMethod


class Learner(Protocol):
    """What a learner offers to practice methods."""

    name: str  # "reinforce", "a2c"
    discount: float
    n_actions: int
    progress: float  # the fraction of the run's blocks already played, for annealing

    # The practice env's game (an env id, "pong_v1"); None for a learner made outside a run.
    game: str | None

    def new_network(self, out_size: int, squash: str | None = None) -> torch.nn.Module:
        """A network of the learner's architecture and flag handling (``network(obs,
        practice=True)``), for a method's rewards or predictors."""
        ...

    def prepare_observations(self, obs: torch.Tensor) -> torch.Tensor:
        """``obs`` as the learner's networks take them (A2C: feature grids channels first),
        for samples a method keeps and evaluates later (a replay buffer's)."""
        ...


class LearnerView:
    """What a method is given of its learner: the documented interface, nothing else."""

    def __init__(self, learner: Any, game: str | None = None) -> None:
        self._learner = learner
        self.name: str = learner.name
        self.discount: float = learner.discount
        self.n_actions: int = learner.n_actions
        # The practice env's game (an env id, "pong_v1"): what meta_gradient's oracle-alignment
        # diagnostic reads the oracle reward of; None where the view was made outside a run.
        self.game: str | None = game

    @property
    def progress(self) -> float:
        return float(self._learner.progress)

    def new_network(self, out_size: int, squash: str | None = None) -> torch.nn.Module:
        return self._learner.new_network(out_size, squash)

    def prepare_observations(self, obs: torch.Tensor) -> torch.Tensor:
        return self._learner.prepare_observations(obs)


class TamperError(RuntimeError):
    """A practice method changed the policy's parameters: only the learner may."""


class PolicyGuard:
    """Fingerprints of the policy's parameters, compared around every hook call.

    "versions" reads torch's version counters (free; catches in-place ops on the parameters
    themselves). "checksum" adds, per parameter, its dot product with fixed random weights drawn
    from the operating system's entropy (a few operations; catches writes through ``.data`` or a
    numpy view too): the leaderboard's check. Neither draws from the run's random generators.
    """

    def __init__(self, tensors: Sequence[torch.Tensor], checks: Checks = "versions") -> None:
        if checks not in ("versions", "checksum"):
            raise ValueError(f"checks={checks!r} is not allowed; choose 'versions' or 'checksum'")
        self.tensors = list(tensors)
        self.checks = checks
        self._weights: list[torch.Tensor] | None = None

    def _dot_weights(self) -> list[torch.Tensor]:
        first = self.tensors[0]
        if self._weights is None or self._weights[0].dtype != first.dtype:
            generator = torch.Generator().manual_seed(int.from_bytes(os.urandom(7), "little"))
            self._weights = [
                torch.rand(t.numel(), generator=generator, dtype=t.dtype) + 0.5
                for t in self.tensors
            ]
        return self._weights

    def fingerprint(self) -> tuple[Any, ...]:
        versions = tuple(t._version for t in self.tensors)
        if self.checks == "versions":
            return versions
        with torch.no_grad():
            sums = [
                torch.dot(t.reshape(-1), w)
                for t, w in zip(self.tensors, self._dot_weights(), strict=True)
            ]
            return versions, tuple(torch.stack(sums).tolist())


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
        self.checks: Checks = "versions"  # the guard's (Session sets "checksum" when scoring)
        self._guard: PolicyGuard | None = None
        # What else no hook may change (agents/integrity.py), where the leaderboard checks it.
        self.integrity: Integrity | None = None

    def policy_parameters(self) -> list[torch.Tensor]:
        """The parameters no method may change: every network the learner updates."""
        raise NotImplementedError

    def prepare_observations(self, obs: torch.Tensor) -> torch.Tensor:
        """``obs`` [B, ...] as the policy's first layer reads them, which its passes take in
        place of ``obs``: for match samples a method stores and evaluates many times."""
        return obs

    def call_hook(self, method: PracticeMethod, hook: str, *args: Any) -> Any:
        """``method.<hook>(*args)``, failing the run if the hook changed the policy."""
        if self._guard is None or self._guard.checks != self.checks:
            self._guard = PolicyGuard(self.policy_parameters(), self.checks)
        before = self._guard.fingerprint()
        threads = self.integrity.before() if self.integrity is not None else None
        result = getattr(method, hook)(*args)
        if self.integrity is not None:  # first: torch's thread count moves the checksum too
            problem = self.integrity.problem(threads, every=False)
            if problem is not None:
                raise TamperError(f"{method.name}: tampered in {hook}: it {problem}")
        if self._guard.fingerprint() != before:
            raise TamperError(f"{method.name}: tampered with the policy in {hook}")
        return result

    def practice_update(self, rollout: Rollout, rewards: torch.Tensor) -> Any:
        """θ' -> θ'' on ``rewards`` for ``rollout``; the object a method differentiates through."""
        raise NotImplementedError

    def practise(self, rollout: Rollout, method: PracticeMethod) -> torch.Tensor:
        """One practice update on ``rollout`` with ``method``'s practice rewards, then the method's
        ``learn_from_practice``; returns the rewards, detached.

        The rewards are checked first (shape [T], finite), so that a faulty method fails naming
        itself, not deep inside the update.
        """
        rewards = self.call_hook(method, "practice_reward", rollout)
        if rewards.shape != (rollout.steps,):
            raise ValueError(
                f"{type(method).__name__}.practice_reward returned shape {list(rewards.shape)}; "
                f"expected [{rollout.steps}]"
            )
        where = f"practice update {self.updates['practice'] + 1} of the {self.name} learner"
        check_finite(rewards.detach(), method.name, where, "practice reward")
        update = self.practice_update(rollout, rewards)
        self.call_hook(method, "learn_from_practice", rollout, update)
        return rewards.detach()
