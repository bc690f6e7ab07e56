"""The notebooks run, through nbmake, on a results directory named by an env var."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

# End to end (fresh processes, sandboxes, kernels, installs): `make test-integration`; CI runs it.
pytestmark = pytest.mark.integration

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"


def run_notebook(name: str, **environment: str) -> subprocess.CompletedProcess[str]:
    """notebooks/NAME executed by nbmake in a process of its own, with ``environment`` set."""
    command = [sys.executable, "-m", "pytest", "--nbmake", "-q", "-p", "no:cacheprovider"]
    return subprocess.run(
        [*command, str(NOTEBOOKS / name)],
        env={**os.environ, **environment},
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_the_analysis_notebook_runs_on_a_results_directory(smoke_results: Path) -> None:
    result = run_notebook("analysis.ipynb", PRACTICE_BENCH_RESULTS=str(smoke_results))
    assert result.returncode == 0, result.stdout + result.stderr
    assert "1 passed" in result.stdout


def test_the_notebook_fails_without_results(tmp_path: Path) -> None:
    result = run_notebook("analysis.ipynb", PRACTICE_BENCH_RESULTS=str(tmp_path / "none"))
    assert result.returncode != 0
    assert "does not exist" in result.stdout


def test_the_own_method_notebook_runs_the_readers_method_beside_the_baselines(
    tmp_path: Path,
) -> None:
    mine = Path(__file__).parent / "methods" / "novelty.py"  # a reader's file, not the template
    result = run_notebook(
        "own_method.ipynb",
        PRACTICE_BENCH_OWN_OUT=str(tmp_path / "own"),
        PRACTICE_BENCH_METHOD_FILE=str(mine),
    )
    assert result.returncode == 0, result.stdout + result.stderr
    from practice_bench import load_results

    results = load_results(tmp_path / "own" / "results")
    assert set(results["method"]) == {"count_novelty", "match_only", "meta_gradient"}
    assert (tmp_path / "own" / "corridor.png").stat().st_size > 10_000


def test_the_reproduction_notebook_plots_diagnostics_beside_the_curves(
    smoke_results: Path,
) -> None:
    result = run_notebook("reproduction.ipynb", PRACTICE_BENCH_RESULTS=str(smoke_results))
    assert result.returncode == 0, result.stdout + result.stderr
    assert "1 passed" in result.stdout


def test_the_reproduction_notebook_refuses_results_without_diagnostics(tmp_path: Path) -> None:
    from practice_bench.backends import LocalBackend
    from practice_bench.runner import plan_sweep, run_sweep
    from practice_bench.suites import get_suite

    out = tmp_path / "plain"
    suite = get_suite("smoke").with_overrides(matches=4)
    run_sweep(plan_sweep(suite, out, ["corridor"], ["match_only"], [0]), LocalBackend(1))
    result = run_notebook("reproduction.ipynb", PRACTICE_BENCH_RESULTS=str(out))
    assert result.returncode != 0
    assert "no method of these results logged diagnostics" in result.stdout
