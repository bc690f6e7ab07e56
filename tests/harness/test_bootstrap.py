"""The statistics, against cases small enough to compute by hand."""

from __future__ import annotations

import numpy as np
import pytest

from practice_bench import bootstrap


def test_iqm_is_the_mean_of_the_middle_half() -> None:
    assert bootstrap.iqm([np.arange(1, 9)]) == pytest.approx(4.5)  # mean of 3, 4, 5, 6
    # Strata are pooled: the middle half of {0, 10, 1, 2, 3, 100, 4, 5} is 2, 3, 4, 5.
    assert bootstrap.iqm([[0, 10, 1, 2], [3, 100, 4, 5]]) == pytest.approx(3.5)
    assert bootstrap.mean([[0, 10, 1, 2], [3, 100, 4, 5]]) == pytest.approx(125 / 8)


def test_bootstrap_of_two_runs_spans_their_scores() -> None:
    # Resampling [0, 1] gives means 0, 1/2, 1 with probabilities 1/4, 1/2, 1/4: the 95 %
    # percentile interval is [0, 1].
    estimate = bootstrap.stratified_bootstrap([[0.0, 1.0]], bootstrap.batched_mean, replicates=4000)
    assert estimate.value == 0.5
    assert (estimate.low, estimate.high) == (0.0, 1.0)


def test_bootstrap_of_identical_runs_has_no_width() -> None:
    # Pooled runs 2,2,2,2,2,4,4,4: the middle half is 2,2,2,4, in every stratified replicate.
    estimate = bootstrap.stratified_bootstrap([[2.0] * 5, [4.0] * 3], bootstrap.batched_iqm)
    assert (estimate.value, estimate.low, estimate.high) == (2.5, 2.5, 2.5)


def test_bootstrap_resamples_within_each_task() -> None:
    # Task A's runs are all 0 and task B's all 10: a stratified replicate always keeps 2 runs of
    # each, so the pooled mean can only be 5; an unstratified one would vary.
    estimate = bootstrap.stratified_bootstrap([[0.0, 0.0], [10.0, 10.0]], bootstrap.batched_mean)
    assert (estimate.low, estimate.high) == (5.0, 5.0)


def test_bootstrap_is_seeded() -> None:
    scores = [np.random.default_rng(1).normal(size=10)]
    first = bootstrap.stratified_bootstrap(scores, bootstrap.batched_mean, seed=3)
    assert first == bootstrap.stratified_bootstrap(scores, bootstrap.batched_mean, seed=3)
    assert first != bootstrap.stratified_bootstrap(scores, bootstrap.batched_mean, seed=4)
    assert first.low < first.value < first.high


def test_probability_of_improvement_by_hand() -> None:
    # Pairs (x, y): (1,0) win, (1,2) loss, (2,0) win, (2,2) tie -> (1 + 0 + 1 + 0.5) / 4.
    assert bootstrap.probability_of_improvement([[1, 2]], [[0, 2]]).value == pytest.approx(0.625)
    # Averaged over tasks: 1 on the first, 0 on the second.
    assert bootstrap.probability_of_improvement([[5], [0]], [[1], [3]]).value == pytest.approx(0.5)


def test_probability_of_improvement_interval() -> None:
    certain = bootstrap.probability_of_improvement([[3, 4, 5]], [[0, 1, 2]])
    assert (certain.value, certain.low, certain.high) == (1.0, 1.0, 1.0)
    rng = np.random.default_rng(0)
    mixed = bootstrap.probability_of_improvement([rng.normal(0.5, 1, 10)], [rng.normal(0, 1, 10)])
    assert 0.0 <= mixed.low < mixed.value < mixed.high <= 1.0


@pytest.mark.parametrize(
    ("strata", "message"),
    [([[]], "at least one run"), ([[1.0, np.nan]], "must be finite"), ([], "at least one run")],
)
def test_bad_scores_are_rejected(strata: list, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        bootstrap.mean(strata)


def test_bad_confidence_and_mismatched_tasks() -> None:
    with pytest.raises(ValueError, match=r"confidence=1\.5"):
        bootstrap.stratified_bootstrap([[1.0]], bootstrap.batched_mean, confidence=1.5)
    with pytest.raises(ValueError, match="x has 2 tasks but y has 1"):
        bootstrap.probability_of_improvement([[1], [2]], [[1]])
