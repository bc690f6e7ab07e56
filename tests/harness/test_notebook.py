"""The analysis notebook runs, through nbmake, on a results directory named by an env var."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

NOTEBOOK = Path(__file__).resolve().parents[2] / "notebooks" / "analysis.ipynb"


def test_the_analysis_notebook_runs_on_a_results_directory(smoke_results: Path) -> None:
    environment = {**os.environ, "PRACTICE_BENCH_RESULTS": str(smoke_results)}
    command = [sys.executable, "-m", "pytest", "--nbmake", "-q", "-p", "no:cacheprovider"]
    result = subprocess.run(
        [*command, str(NOTEBOOK)], env=environment, capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "1 passed" in result.stdout


def test_the_notebook_fails_without_results(tmp_path: Path) -> None:
    environment = {**os.environ, "PRACTICE_BENCH_RESULTS": str(tmp_path / "none")}
    command = [sys.executable, "-m", "pytest", "--nbmake", "-q", "-p", "no:cacheprovider"]
    result = subprocess.run(
        [*command, str(NOTEBOOK)], env=environment, capture_output=True, text=True, timeout=300
    )
    assert result.returncode != 0
    assert "does not exist" in result.stdout


def test_the_own_method_notebook_runs_its_method_beside_the_baselines(tmp_path: Path) -> None:
    notebook = NOTEBOOK.parent / "own_method.ipynb"
    environment = {**os.environ, "PRACTICE_BENCH_OWN_OUT": str(tmp_path / "own")}
    command = [sys.executable, "-m", "pytest", "--nbmake", "-q", "-p", "no:cacheprovider"]
    result = subprocess.run(
        [*command, str(notebook)], env=environment, capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, result.stdout + result.stderr
    from practice_bench import load_results

    results = load_results(tmp_path / "own" / "results")
    assert set(results["method"]) == {"visit_counts", "match_only", "meta_gradient"}
    assert (tmp_path / "own" / "corridor.png").stat().st_size > 10_000


def test_the_reproduction_notebook_plots_diagnostics_beside_the_curves(
    smoke_results: Path,
) -> None:
    notebook = NOTEBOOK.parent / "reproduction.ipynb"
    environment = {**os.environ, "PRACTICE_BENCH_RESULTS": str(smoke_results)}
    command = [sys.executable, "-m", "pytest", "--nbmake", "-q", "-p", "no:cacheprovider"]
    result = subprocess.run(
        [*command, str(notebook)], env=environment, capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "1 passed" in result.stdout


def test_the_reproduction_notebook_refuses_results_without_diagnostics(tmp_path: Path) -> None:
    from practice_bench.backends import LocalBackend
    from practice_bench.runner import plan_sweep, run_sweep
    from practice_bench.suites import get_suite

    out = tmp_path / "plain"
    suite = get_suite("smoke").with_overrides(matches=4)
    run_sweep(plan_sweep(suite, out, ["corridor"], ["match_only"], [0]), LocalBackend(1))
    notebook = NOTEBOOK.parent / "reproduction.ipynb"
    environment = {**os.environ, "PRACTICE_BENCH_RESULTS": str(out)}
    command = [sys.executable, "-m", "pytest", "--nbmake", "-q", "-p", "no:cacheprovider"]
    result = subprocess.run(
        [*command, str(notebook)], env=environment, capture_output=True, text=True, timeout=300
    )
    assert result.returncode != 0
    assert "no method of these results logged diagnostics" in result.stdout
