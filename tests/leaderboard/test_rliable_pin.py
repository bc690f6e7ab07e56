"""practice_bench.bootstrap pinned to rliable's own outputs on a fixed data set.

The statistics are the project's (rliable 1.2 does not import with pandas 3), so their agreement
with rliable is checked against numbers rliable computed once, in a throwaway environment
(tests/leaderboard/data/make_rliable_pin.py says how): point estimates to rounding error, and
95 % percentile stratified-bootstrap intervals to within the Monte Carlo error of two
independently seeded bootstraps with as many replicates as rliable drew."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from practice_bench import bootstrap
from practice_bench.leaderboard import ranking

PIN = json.loads((Path(__file__).parent / "data" / "rliable_pin.json").read_text())
# Two bootstraps of 50,000 replicates differ by under 0.004 at the 2.5 % and 97.5 % quantiles
# of the IQM on these data; a wrong scheme (no strata, 90 % for 95 %) by 0.035 or more.
INTERVAL_TOLERANCE = 0.01
# P(X > Y) lives on a grid of 1/150 here (5 x 5 runs, ties half, 3 tasks): a quantile that sits
# on a jump moves a step or two between seeds; 90 % for 95 % moves it by 0.04.
IMPROVEMENT_TOLERANCE = 0.02


def strata(name: str) -> list[np.ndarray]:
    """rliable's (runs x tasks) matrix as our strata: one array of runs per task."""
    return list(np.asarray(PIN["scores"][name], dtype=float).T)


def test_the_pin_is_rliable_s_output() -> None:
    assert PIN["versions"]["rliable"] == "1.2.0"
    assert PIN["versions"]["pandas"].startswith("2.")
    assert PIN["made_by"] == "tests/leaderboard/data/make_rliable_pin.py"


@pytest.mark.parametrize("name", sorted(PIN["aggregate"]))
def test_iqm_and_mean_with_their_intervals_agree_with_rliable(name: str) -> None:
    pinned, reps = PIN["aggregate"][name], PIN["reps"]["aggregate"]
    assert bootstrap.iqm(strata(name)) == pytest.approx(pinned["iqm"], abs=1e-12)
    assert bootstrap.mean(strata(name)) == pytest.approx(pinned["mean"], abs=1e-12)
    for statistic, key in ((bootstrap.batched_iqm, "iqm"), (bootstrap.batched_mean, "mean")):
        ours = bootstrap.stratified_bootstrap(strata(name), statistic, replicates=reps, seed=1)
        assert ours.value == pytest.approx(pinned[key], abs=1e-12)
        assert [ours.low, ours.high] == pytest.approx(
            pinned[f"{key}_interval"], abs=INTERVAL_TOLERANCE
        )


@pytest.mark.parametrize("pair", sorted(PIN["improvement"]))
def test_probability_of_improvement_agrees_with_rliable(pair: str) -> None:
    pinned, reps = PIN["improvement"][pair], PIN["reps"]["improvement"]
    ours = bootstrap.probability_of_improvement(
        strata(pinned["x"]), strata(pinned["y"]), replicates=reps, seed=1
    )
    assert ours.value == pytest.approx(pinned["value"], abs=1e-12)
    assert [ours.low, ours.high] == pytest.approx(pinned["interval"], abs=IMPROVEMENT_TOLERANCE)


def test_the_tolerance_tells_a_wrong_bootstrap_apart() -> None:
    """Resampling runs without strata (all tasks pooled) or at 90 % misses the pin."""
    name = "c"
    pinned = PIN["aggregate"][name]["iqm_interval"]
    pooled = [np.concatenate(strata(name))]
    for data, confidence in ((pooled, 0.95), (strata(name), 0.9)):
        wrong = bootstrap.stratified_bootstrap(
            data, bootstrap.batched_iqm, replicates=50_000, confidence=confidence, seed=1
        )
        assert max(abs(wrong.low - pinned[0]), abs(wrong.high - pinned[1])) > INTERVAL_TOLERANCE


def test_the_leaderboard_s_estimates_agree_with_rliable() -> None:
    """ranking.aggregate and ranking.improvement, as the leaderboard calls them (its 2000
    replicates, so a looser tolerance on the bounds)."""
    import pandas as pd

    def table(name: str) -> pd.DataFrame:
        return pd.DataFrame(
            [
                {"game": f"task{task}", "final_normalised": value}
                for task, runs in enumerate(strata(name))
                for value in runs
            ]
        )

    games = ["task0", "task1", "task2"]
    for name, pinned in PIN["aggregate"].items():
        found = ranking.aggregate(table(name), "final_normalised", games)
        assert found["value"] == pytest.approx(pinned["iqm"], abs=1e-12)
        assert [found["low"], found["high"]] == pytest.approx(pinned["iqm_interval"], abs=0.03)
    pinned = PIN["improvement"]["a>b"]
    found = ranking.improvement(table("a"), table("b"), "final_normalised", games)
    assert found["value"] == pytest.approx(pinned["value"], abs=1e-12)
    assert [found["low"], found["high"]] == pytest.approx(pinned["interval"], abs=0.03)
