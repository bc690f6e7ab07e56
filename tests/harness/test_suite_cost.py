"""The suite-cost benchmark's sample and scaling (practice_bench/perf/suite_cost.py)."""

from __future__ import annotations

import pytest

from practice_bench.perf import suite_cost
from practice_bench.suites import get_suite


def test_version_6_is_kept_as_it_was_released() -> None:
    released = suite_cost.released_v6()
    assert (released.name, released.version, released.digest) == ("quick", 6, "0ede8a5e0352e708")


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
