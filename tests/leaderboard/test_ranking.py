"""The leaderboard's scores on hand-computed numbers: per run, normalised, failed runs, rank bands,
divisions ranked apart, time per env step."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from practice_bench.leaderboard import ranking
from practice_bench.suites import get_suite


def test_a_run_s_three_scores() -> None:
    returns = np.array([0.0, 1.0, 1.0, 2.0, 2.0, 2.0, 3.0, 3.0, 3.0, 4.0, 5.0])
    steps = np.cumsum([10, 10, 10, 10, 10, 10, 10, 10, 10, 10, 60])  # the last match cost 60
    found = ranking.run_score(returns, steps, 160)
    assert found["final"] == pytest.approx((4.0 + 5.0) / 2)  # the last 10 %: 2 of 11 matches
    assert found["auc_matches"] == pytest.approx(returns.mean())
    # Each return weighted by the env steps spent since the previous match.
    assert found["auc_env_steps"] == pytest.approx((returns[:-1].sum() * 10 + 5.0 * 60) / 160)
    # Over a shorter common horizon only its first 50 env steps count: the first five matches.
    shorter = ranking.run_score(returns, steps, 50)
    assert shorter["auc_env_steps"] == pytest.approx((0 + 1 + 1 + 2 + 2) / 5)
    assert {k: v for k, v in shorter.items() if k != "auc_env_steps"} == {
        k: v for k, v in found.items() if k != "auc_env_steps"
    }


def _runs(game: str, totals: dict[int, int | None]) -> tuple[list[dict], pd.DataFrame]:
    """Runs of ``game`` by seed, each with two matches ending at its total env steps (None: a
    failed run, whose metrics stop at 30 env steps)."""
    runs, frames = [], []
    for seed, total in totals.items():
        runs.append(
            {"game": game, "seed": seed, "outcome": "failed" if total is None else "complete"}
        )
        end = 30 if total is None else total
        frames.append(
            pd.DataFrame(
                {"game": game, "seed": seed, "match": [0, 1], "env_steps": [end // 2, end]}
                | {"match_return": [0.0, 1.0]}
            )
        )
    return runs, pd.concat(frames, ignore_index=True)


def test_the_common_horizon_is_each_game_s_shortest_complete_run_of_any_entry() -> None:
    short_runs, short_metrics = _runs("corridor", {0: 100, 1: 120, 2: None})
    long_runs, long_metrics = _runs("corridor", {0: 300, 1: 280})
    pong_runs, pong_metrics = _runs("pong", {0: 900, 1: 700})
    entries = {
        "short": (short_runs + pong_runs, pd.concat([short_metrics, pong_metrics])),
        "long": (long_runs, long_metrics),
        "failing": _runs("pacman", {0: None}),
    }
    # corridor: short's seed 0, not its failed run's 30 steps; pacman: no complete run, none.
    assert ranking.horizons(entries) == {"corridor": 100.0, "pong": 700.0}
    assert ranking.horizons({"long": entries["long"]}) == {"corridor": 280.0}
    # Held-out runs name their run by its position in the list, and their metrics' seed is it.
    by_index = [
        {"index": run["seed"], "game": run["game"], "outcome": run["outcome"]} for run in long_runs
    ]
    held_out = {"long": (by_index, long_metrics)}
    assert ranking.horizons(held_out, "index") == {"corridor": 280.0}


@pytest.fixture
def suite_path(tmp_path: Path) -> Path:
    data = json.loads(get_suite("smoke").to_json())
    data["name"], data["games"] = "scores", {"corridor": data["games"]["corridor"]}
    data["games"]["corridor"]["schedule"]["matches"] = 2
    data["seeds"] = [0, 1]
    path = tmp_path / "ranking.json"
    path.write_text(json.dumps(data))
    return path


def test_a_failed_run_scores_as_the_random_player(suite_path: Path) -> None:
    suite = get_suite(str(suite_path))
    low, high = suite.games["corridor"].random_score, suite.games["corridor"].reference_score
    metrics = pd.DataFrame(
        {"game": "corridor", "seed": 0, "match": [0, 1], "match_return": [1.0, 3.0]}
        | {"env_steps": [50, 100]}
    )
    runs = [
        {"game": "corridor", "seed": 0, "outcome": "complete", "seconds": 1.0},
        {"game": "corridor", "seed": 1, "outcome": "failed", "seconds": 2.0},
    ]
    table = ranking.run_table(runs, metrics, suite, {"corridor": 100})
    complete, failed = table.iloc[0], table.iloc[1]
    assert complete["final"] == 3.0
    assert complete["final_normalised"] == pytest.approx((3.0 - low) / (high - low))
    for score in ranking.SCORES:
        assert failed[score] == low and failed[f"{score}_normalised"] == 0.0
    assert math.isnan(failed["env_steps"])


def test_normalising_needs_both_anchors(suite_path: Path) -> None:
    data = json.loads(suite_path.read_text())
    data["games"]["corridor"]["reference_score"] = None
    suite_path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match="game corridor: no score anchors"):
        ranking.anchors(get_suite(str(suite_path)))
    data["games"]["corridor"]["reference_score"] = data["games"]["corridor"]["random_score"]
    suite_path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match=r"random_score and reference_score are both 0\.58"):
        ranking.anchors(get_suite(str(suite_path)))


def _interval(low: float, high: float) -> dict[str, float]:
    return {"value": (low + high) / 2, "low": low, "high": high}


def test_entries_whose_intervals_overlap_share_a_band() -> None:
    intervals = {
        "a": _interval(0.8, 1.0),
        "b": _interval(0.7, 0.85),  # overlaps a
        "c": _interval(0.5, 0.72),  # overlaps b but not a: the chain joins it to a's band
        "d": _interval(0.2, 0.4),
        "e": _interval(0.4, 0.45),  # touches d's upper bound: touching is overlapping
        "f": _interval(-0.3, 0.1),
    }
    assert ranking.rank_bands(intervals) == {"a": 1, "b": 1, "c": 1, "e": 2, "d": 2, "f": 3}
    assert ranking.rank_bands({"only": _interval(0, 1)}) == {"only": 1}


def test_divisions_are_ranked_apart() -> None:
    estimates = {
        "g1": _interval(0.1, 0.2),
        "g2": _interval(0.6, 0.9),
        "o1": _interval(0.0, 0.05),
        "g3": _interval(0.55, 0.65),
    }
    divisions = {"g1": "general", "g2": "general", "g3": "general", "o1": "open"}
    order = ranking.ranked(divisions, estimates)
    assert order == {"general": ["g2", "g3", "g1"], "open": ["o1"]}
    # In its own division the weakest entry of all is first.
    assert ranking.rank_bands({"o1": estimates["o1"]}) == {"o1": 1}


def test_time_per_env_step_is_a_geometric_mean_of_per_game_ratios() -> None:
    def table(rates: dict[str, float]) -> pd.DataFrame:
        return pd.DataFrame(
            [
                {"game": game, "outcome": "complete", "env_steps": 100, "seconds": 100 * rate}
                for game, rate in rates.items()
            ]
        )

    mine, reference = table({"a": 2.0, "b": 8.0}), table({"a": 1.0, "b": 1.0})
    assert ranking.time_per_env_step(mine, reference, ["a", "b"]) == pytest.approx(4.0)
    assert ranking.time_per_env_step(mine, None, ["a", "b"]) is None


def test_numbers_print_with_three_significant_digits() -> None:
    assert ranking.format_number(0.123456) == "0.123"
    assert ranking.format_number(-477.333) == "-477"
    assert ranking.format_number(12345.6) == "12,346"
    assert ranking.format_number(None) == "—"
    estimate = {"value": 0.5, "low": 0.25, "high": 0.75}
    assert ranking.format_estimate(estimate) == "0.5 [0.25, 0.75]"
    assert ranking.format_estimate(None) == "—"
