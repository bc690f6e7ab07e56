"""Per-block diagnostics of practice: what a method measures of its rewards, of the practice
updates and of its own learning, reported once per block.

A method's ``diagnostics()`` returns a mapping of names to floats after every block; the harness
stores it beside the block's match records (``MatchRecord.diagnostics``), and the metrics get one
``diag_<name>`` column per name (``load_results`` has them). A method reports the same names every
block, NaN where a block measured nothing. None of the measurements moves θ, η or a generator the
run learns with, so a run's learning is the same with them or without.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING

import numpy as np
import torch

if TYPE_CHECKING:
    from ..rollout import Rollout

# |tanh| above this counts as saturated: its derivative is below 0.02 of the centre's.
SATURATION = 0.99


class BlockDiagnostics:
    """Running sums of a block's measurements; :meth:`report` gives their means (the sums for
    the names in ``totals``: counts) and starts over."""

    def __init__(self, names: Iterable[str], totals: Iterable[str] = ()) -> None:
        self.names = tuple(names)
        self.totals = frozenset(totals)
        self._sums: dict[str, float] = {}
        self._counts: dict[str, int] = {}
        self.clear()

    def clear(self) -> None:
        self._sums = dict.fromkeys(self.names, 0.0)
        self._counts = dict.fromkeys(self.names, 0)

    def add(self, name: str, value: float, count: int = 1) -> None:
        """Add ``value`` (a sum over ``count`` measurements) to ``name``'s mean."""
        if name not in self._sums:
            raise KeyError(f"diagnostic {name!r} is not one of {list(self.names)}")
        self._sums[name] += float(value)
        self._counts[name] += count

    def report(self) -> dict[str, float]:
        """Each name's mean over the block (NaN where nothing was measured), or its sum for a
        total; then clear."""
        means = {
            name: self._sums[name]
            if name in self.totals
            else self._sums[name] / self._counts[name]
            if self._counts[name]
            else math.nan
            for name in self.names
        }
        self.clear()
        return means


def saturated(squashed: torch.Tensor) -> tuple[int, int]:
    """(how many of the tanh outputs ``squashed`` are saturated, how many there are)."""
    return int((squashed.detach().abs() > SATURATION).sum()), int(squashed.numel())


def cosine(a: tuple[torch.Tensor, ...], b: tuple[torch.Tensor, ...]) -> float:
    """The cosine between two gradients given as tuples of tensors (NaN if either is 0)."""
    dot = sum(float((x.double() * y.double()).sum()) for x, y in zip(a, b, strict=True))
    norm_a = math.sqrt(sum(float(x.double().square().sum()) for x in a))
    norm_b = math.sqrt(sum(float(y.double().square().sum()) for y in b))
    return dot / (norm_a * norm_b) if norm_a and norm_b else math.nan


def oracle_alignment(reward_gradient_t: torch.Tensor, oracle_t: torch.Tensor) -> float:
    """The cosine between the η-gradient's descent direction in practice-reward space, -∂L^ex/∂r_t
    (``reward_gradient_t``, one per practice sample), and the oracle reward on the same samples
    minus its mean: 1 when a step on η would move the rewards towards the oracle's ranking of the
    samples. NaN when the oracle is the same on every sample (no direction to align with) or the
    gradient is 0."""
    oracle = oracle_t.detach().double().flatten()
    descent = -reward_gradient_t.detach().double().flatten()
    if descent.shape != oracle.shape:
        raise ValueError(
            f"{descent.numel()} reward gradients for {oracle.numel()} oracle rewards; "
            "one of each per practice sample"
        )
    # Checked exactly: a constant's centred values can round to tiny non-zeros with any sign.
    if oracle.numel() == 0 or bool(oracle.max() == oracle.min()):
        return math.nan
    return cosine((descent,), (oracle - oracle.mean(),))


def effective_sample_fraction(weights: torch.Tensor) -> float:
    """Kish's effective sample size of importance weights, as a fraction of their number:
    (Σw)² / (n Σw²), 1 when all are equal."""
    w = weights.detach().double()
    return float(w.sum() ** 2 / (w.numel() * w.square().sum()))


class PracticeOracle:
    """The game's oracle reward (its module's ``oracle_reward``, as the oracle_reward method
    reads it) of a practice rollout's samples, for the diagnostics alone: None where the run's
    game is not known (a method built outside a run), has no oracle, or shows pixels."""

    def __init__(self, game: str | None, channels_first: bool) -> None:
        self.game = game
        # A2C's env copies give feature grids channels first; the oracles read them channels last.
        self.channels_first = channels_first
        self._oracle: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
        self._looked_up = False

    def __call__(self, practice: Rollout) -> torch.Tensor | None:
        if not self._looked_up:  # on first use: building the method draws nothing more for it
            self._looked_up = True
            if self.game is not None:
                from practice_bench.games import get_game

                self._oracle = getattr(get_game(self.game).load(), "oracle_reward", None)
        if self._oracle is None:
            return None
        obs, next_obs = (
            practice.obs.detach().cpu().numpy(),
            practice.next_obs.detach().cpu().numpy(),
        )
        if self.channels_first and obs.ndim == 4:
            obs, next_obs = np.moveaxis(obs, 1, -1), np.moveaxis(next_obs, 1, -1)
        try:
            rewards = self._oracle(obs, next_obs)
        except ValueError:
            # The oracles read feature observations only and say so: none for this run's pixels.
            self._oracle = None
            return None
        return torch.from_numpy(np.asarray(rewards, dtype=np.float64))


class UpdateMonitor:
    """What a method can measure of the learner's practice updates (A2C's; a REINFORCE update
    offers none of it, and its columns stay NaN):

    * ``practice_clip_rate``: the fraction of practice updates whose gradient was clipped;
    * ``practice_value_share``: ‖c_v ∇L_value‖ / (‖∇L_policy‖ + ‖c_v ∇L_value‖) of the practice
      loss at θ', on one practice update in ``every`` (two more backward passes each); a share near
      1 means practice mostly fits the practice values, not the policy.
    """

    NAMES = ("practice_clip_rate", "practice_value_share")

    def __init__(self, every: int | None) -> None:
        self.every = every
        self.updates = 0

    def observe(self, update: object, diagnostics: BlockDiagnostics) -> None:
        self.updates += 1
        clipped = getattr(update, "clipped", None)
        if clipped is None:
            return
        diagnostics.add("practice_clip_rate", float(clipped))
        if self.every is not None and self.updates % self.every == 0:
            norms = update.gradient_norms()  # type: ignore[attr-defined]
            total = norms["policy"] + norms["value"]
            if total > 0:
                diagnostics.add("practice_value_share", norms["value"] / total)
