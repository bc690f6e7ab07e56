"""A small results directory the report, plot and notebook tests share."""

from __future__ import annotations

from pathlib import Path

import pytest

from practice_bench.backends import LocalBackend
from practice_bench.runner import plan_sweep, run_sweep
from practice_bench.suites import get_suite

SMOKE_METHODS = ["match_only", "random_reward", "meta_gradient"]


@pytest.fixture(scope="session")
def smoke_results(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The smoke suite's corridor at 20 matches: 3 methods x seeds 0-2."""
    out = tmp_path_factory.mktemp("smoke_results")
    suite = get_suite("smoke").with_overrides(matches=20)
    plan = plan_sweep(suite, out, ["corridor"], SMOKE_METHODS, [0, 1, 2])
    summary = run_sweep(plan, LocalBackend(2))
    assert not summary.failed, summary.failed
    return out
