"""The suite-cost benchmark's sample and scaling (practice_bench/perf/suite_cost.py)."""

from __future__ import annotations

import dataclasses

import pytest

from practice_bench.perf import suite_cost
from practice_bench.suites import Suite, get_suite


def test_versions_6_and_7_are_kept_as_they_were_released() -> None:
    released = suite_cost.released_v6()
    assert (released.name, released.version, released.digest) == ("quick", 6, "0ede8a5e0352e708")
    seventh = suite_cost.released_quick(7)
    assert (seventh.name, seventh.version, seventh.digest) == ("quick", 7, "0df89ee7d5265f58")
    with pytest.raises(ValueError, match=r"quick v5 is not frozen; frozen: quick-v6\.json"):
        suite_cost.released_quick(5)


def test_a_prefix_is_a_share_of_the_blocks_at_least_two() -> None:
    assert suite_cost.prefix_blocks(2500, 2) == 50
    assert suite_cost.prefix_blocks(2500, 0.01) == 2
    assert suite_cost.prefix_blocks(40, 100) == 40
    assert suite_cost.prefix_blocks(40, 250) == 40
    assert suite_cost.prefix_blocks(1, 2) == 1


def test_a_prefix_is_scaled_to_its_whole_run(monkeypatch: pytest.MonkeyPatch) -> None:
    smoke = get_suite("smoke")
    measured = suite_cost.run_prefix(smoke, "pong", "match_only", 50)
    assert measured["blocks"] == 2 and measured["played"] == 2  # 3 matches on 2 copies
    assert measured["first"] > 0 and measured["rest"] > 0

    def fake(suite: object, game: str, method: str, percent: float) -> dict[str, float]:
        return {"first": 5.0, "rest": 3.0, "played": 4, "blocks": 100}

    monkeypatch.setattr(suite_cost, "run_prefix", fake)
    assert suite_cost.estimate(smoke, "pong", "match_only", 4) == 5.0 + 1.0 * 99
    whole = {"first": 5.0, "rest": 3.0, "played": 100, "blocks": 100}
    monkeypatch.setattr(suite_cost, "run_prefix", lambda *args: whole)
    assert suite_cost.estimate(smoke, "pong", "match_only", 100) == 8.0


def test_the_figures_are_the_ratio_and_the_longest_runs_share(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def fake(percent: float) -> dict:
        assert percent == 3
        return {
            "runs": {
                "v6": {("pacman", "match_only"): 80.0, ("pong", "match_only"): 20.0},
                "current": {("pacman", "match_only"): 8.0, ("pong", "match_only"): 2.0},
            },
            "totals": {"v6": 500.0, "current": 50.0},
            "versions": {"v6": 6, "current": 7},
            "seeds": {"v6": 5, "current": 5},
        }

    monkeypatch.setattr(suite_cost, "measure", fake)
    figures = {figure.key: figure for figure in suite_cost.suite_cost(3)}
    assert figures["suite_cost_ratio"].value == pytest.approx(0.1)
    assert figures["suite_cost_ratio"].met is True
    # 5 runs of 8 s and 5 of 2 s on 2 workers: 8+8+2+2+... the makespan is 26 s.
    assert figures["suite_cost_longest_share"].value == pytest.approx(8 / 26)
    assert figures["suite_cost_longest_share"].met is False
    assert figures["suite_cost_current_pacman_match_only_cpu_s"].note == "the longest run"
    assert "3 % of every run's blocks" in figures["suite_cost_v6_cpu_s"].note


def test_a_candidate_suite_is_measured_in_place_of_the_shipped_one(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    seen: list[tuple[str, int, str]] = []

    def fake(suite: Suite, game: str, method: str, percent: float) -> float:
        seen.append((suite.name, suite.version, game))
        return 1.0

    monkeypatch.setattr(suite_cost, "estimate", fake)
    candidate = dataclasses.replace(get_suite("smoke"), name="quick", version=99)
    measured = suite_cost.measure(2, candidate)
    assert measured["versions"] == {"v6": 6, "current": 99}
    assert {version for _, version, _ in seen} == {6, 99}
    assert {game for _, version, game in seen if version == 99} == set(candidate.games)
    plain = suite_cost.measure(2)
    assert plain["versions"]["current"] == get_suite("quick").version
