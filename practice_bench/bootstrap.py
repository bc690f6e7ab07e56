"""Statistics for few-run RL results, after Agarwal et al., "Deep RL at the Edge of the
Statistical Precipice" (NeurIPS 2021): interquartile means, stratified-bootstrap confidence
intervals and the probability of improvement.

Scores come as *strata*: one 1-D array of per-run scores for each task (game). A bootstrap
replicate resamples runs with replacement *within* each task, so every replicate keeps the design
of the experiment (the same number of runs per task), and the interval reflects run-to-run
variability only. Every function is pure and seeded; the same inputs give the same interval.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats as scipy_stats

Strata = Sequence[np.ndarray]  # one array of per-run scores per task
# A statistic maps the (replicates, runs) resampled score arrays of every task to (replicates,).
BatchedStatistic = Callable[[list[np.ndarray]], np.ndarray]


@dataclass(frozen=True)
class Estimate:
    """A point estimate with its confidence interval."""

    value: float
    low: float
    high: float

    def __str__(self) -> str:
        return f"{self.value:.3g} [{self.low:.3g}, {self.high:.3g}]"


def _as_strata(strata: Strata, name: str = "scores") -> list[np.ndarray]:
    arrays = [np.asarray(stratum, dtype=np.float64).reshape(-1) for stratum in strata]
    if not arrays or any(array.size == 0 for array in arrays):
        raise ValueError(f"{name}: every task needs at least one run's score")
    if any(not np.isfinite(array).all() for array in arrays):
        raise ValueError(f"{name}: scores must be finite (a NaN marks a failed run; drop it first)")
    return arrays


def _check_confidence(confidence: float) -> None:
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence={confidence!r} must lie strictly between 0 and 1")


def _resample(
    arrays: list[np.ndarray], rng: np.random.Generator, replicates: int
) -> list[np.ndarray]:
    """Each task's runs drawn with replacement: arrays of shape (replicates, runs of that task)."""
    return [array[rng.integers(0, array.size, size=(replicates, array.size))] for array in arrays]


def _percentile_interval(values: np.ndarray, confidence: float) -> tuple[float, float]:
    tail = (1.0 - confidence) / 2.0
    low, high = np.quantile(values, [tail, 1.0 - tail])
    return float(low), float(high)


def batched_mean(resampled: list[np.ndarray]) -> np.ndarray:
    """Mean over all runs of all tasks, per replicate."""
    return np.concatenate(resampled, axis=1).mean(axis=1)


def batched_iqm(resampled: list[np.ndarray]) -> np.ndarray:
    """Interquartile mean over all runs of all tasks, per replicate: the mean of the middle 50 %
    (scipy's trim_mean, cutting ``floor(n / 4)`` scores from each end)."""
    return scipy_stats.trim_mean(np.concatenate(resampled, axis=1), 0.25, axis=1)


def mean(strata: Strata) -> float:
    return float(batched_mean([array[None, :] for array in _as_strata(strata)])[0])


def iqm(strata: Strata) -> float:
    return float(batched_iqm([array[None, :] for array in _as_strata(strata)])[0])


def stratified_bootstrap(
    strata: Strata,
    statistic: BatchedStatistic,
    *,
    replicates: int = 2000,
    confidence: float = 0.95,
    seed: int = 0,
) -> Estimate:
    """The statistic on the data, with a percentile stratified-bootstrap confidence interval."""
    arrays = _as_strata(strata)
    _check_confidence(confidence)
    point = float(statistic([array[None, :] for array in arrays])[0])
    values = statistic(_resample(arrays, np.random.default_rng(seed), replicates))
    return Estimate(point, *_percentile_interval(values, confidence))


def _batched_probability_of_improvement(
    x_resampled: list[np.ndarray], y_resampled: list[np.ndarray]
) -> np.ndarray:
    per_task = []
    for x, y in zip(x_resampled, y_resampled, strict=True):
        greater = (x[:, :, None] > y[:, None, :]).mean(axis=(1, 2))
        ties = (x[:, :, None] == y[:, None, :]).mean(axis=(1, 2))
        per_task.append(greater + 0.5 * ties)
    return np.mean(per_task, axis=0)


def probability_of_improvement(
    x: Strata,
    y: Strata,
    *,
    replicates: int = 2000,
    confidence: float = 0.95,
    seed: int = 0,
) -> Estimate:
    """P(X > Y): the chance that a run of method X beats a run of method Y on a random task.

    Per task it is the Mann-Whitney statistic ``(1/(N M)) sum_i sum_j S(x_i, y_j)`` with
    ``S = 1`` if ``x_i > y_j``, ``1/2`` on a tie and ``0`` otherwise; it is then averaged over
    tasks. The interval resamples the runs of X and of Y independently within each task.
    """
    x_arrays = _as_strata(x, "x")
    y_arrays = _as_strata(y, "y")
    if len(x_arrays) != len(y_arrays):
        raise ValueError(f"x has {len(x_arrays)} tasks but y has {len(y_arrays)}")
    _check_confidence(confidence)
    point = float(
        _batched_probability_of_improvement(
            [a[None, :] for a in x_arrays], [a[None, :] for a in y_arrays]
        )[0]
    )
    rng = np.random.default_rng(seed)
    values = _batched_probability_of_improvement(
        _resample(x_arrays, rng, replicates), _resample(y_arrays, rng, replicates)
    )
    return Estimate(point, *_percentile_interval(values, confidence))
