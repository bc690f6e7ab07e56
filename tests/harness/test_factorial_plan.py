"""The factorial's driver (notebooks/study/factorial/plan.py): `--workers` reaches every run it
starts, `--jobs` runs that many settings at once, and a setting whose folder is packed is
skipped, the others run and then packed."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import pytest

import practice_bench.results

PLAN = Path(__file__).resolve().parents[2] / "notebooks" / "study" / "factorial" / "plan.py"


def load_plan(monkeypatch: pytest.MonkeyPatch) -> Any:
    spec = importlib.util.spec_from_file_location("factorial_plan", PLAN)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, "factorial_plan", module)  # its dataclasses look it up
    spec.loader.exec_module(module)
    return module


def test_workers_reach_every_run_of_a_step(monkeypatch: pytest.MonkeyPatch) -> None:
    plan = load_plan(monkeypatch)
    started: list[list[list[str]]] = []
    monkeypatch.setattr(plan, "run_all", lambda commands, jobs: started.append(commands))
    assert plan.main(["tune", "pong", "--workers", "3"]) == 0
    assert plan.main(["tune", "pong"]) == 0
    with_workers, without = started
    assert len(with_workers) == len(plan.tuning_steps("pong")) > 0
    for made in with_workers:
        assert made[made.index("--workers") + 1] == "3"
    assert all("--workers" not in made for made in without)


def test_a_packed_setting_is_skipped_and_a_finished_one_packed(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    plan = load_plan(monkeypatch)
    packed, fresh = tmp_path / "packed", tmp_path / "fresh"
    packed.mkdir()
    monkeypatch.setattr(plan, "HERE", tmp_path)  # where it names folders from
    monkeypatch.setattr(practice_bench.results, "is_packed", lambda folder: folder == packed)
    called: list[list[str]] = []
    monkeypatch.setattr(subprocess, "run", lambda made, check: called.append(made))
    plan.run_all([["pb", "run", "--out", str(packed)], ["pb", "run", "--out", str(fresh)]])
    assert called == [["pb", "run", "--out", str(fresh)], ["pb", "results", "pack", str(fresh)]]


def test_jobs_run_settings_at_once(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    plan = load_plan(monkeypatch)
    monkeypatch.setattr(plan, "HERE", tmp_path)
    monkeypatch.setattr(practice_bench.results, "is_packed", lambda folder: False)
    # Every run waits until a second one has started: with one job at a time this times out.
    both = threading.Barrier(2, timeout=5)
    called: list[list[str]] = []

    def fake_run(made: list[str], check: bool, **output: object) -> None:
        if made[1] == "run":
            assert output["stdout"] is not None  # side by side, each writes to its own log
            both.wait()
        called.append(made)

    monkeypatch.setattr(subprocess, "run", fake_run)
    commands = [["pb", "run", "--out", str(tmp_path / name)] for name in ("a", "b")]
    plan.run_all(commands, jobs=2)
    assert sorted(path.name for path in (tmp_path / plan.LOGS).iterdir()) == ["a.log", "b.log"]
    assert sorted(made[-1] for made in called if made[1:3] == ["results", "pack"]) == [
        str(tmp_path / "a"),
        str(tmp_path / "b"),
    ]
    seen: list[int] = []
    monkeypatch.setattr(plan, "run_all", lambda commands, jobs: seen.append(jobs))
    assert plan.main(["tune", "pong", "--jobs", "2"]) == 0
    assert plan.main(["tune", "pong"]) == 0
    assert seen == [2, 1]
    with pytest.raises(SystemExit, match="--jobs must be at least 1, not 0"):
        load_plan(monkeypatch).run_all(commands, jobs=0)
    with pytest.raises(SystemExit, match="--jobs takes a whole number of at least 1; got 'two'"):
        plan.main(["tune", "pong", "--jobs", "two"])
    with pytest.raises(SystemExit, match="--workers takes a whole number of at least 1; got 0"):
        plan.main(["tune", "pong", "--workers", "0"])
    with pytest.raises(SystemExit, match="--jobs takes a whole number of at least 1; no value"):
        plan.main(["tune", "pong", "--jobs"])


def test_with_jobs_the_first_failure_stops_the_rest(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    plan = load_plan(monkeypatch)
    monkeypatch.setattr(plan, "HERE", tmp_path)
    monkeypatch.setattr(practice_bench.results, "is_packed", lambda folder: False)
    started: list[str] = []
    first_running = threading.Event()

    def fake_run(made: list[str], check: bool, **output: object) -> None:
        if made[1] != "run":
            return
        started.append(Path(made[-1]).name)
        if made[-1].endswith("slow"):
            first_running.set()
            time.sleep(0.5)  # still running when the other fails
        else:
            first_running.wait(5)
            raise subprocess.CalledProcessError(1, made)

    monkeypatch.setattr(subprocess, "run", fake_run)
    names = ["slow", "fails", *(f"later{n}" for n in range(6))]
    commands = [["pb", "run", "--out", str(tmp_path / name)] for name in names]
    with pytest.raises(subprocess.CalledProcessError):
        plan.run_all(commands, jobs=2)
    assert started == ["slow", "fails"] or started[:2] == ["fails", "slow"], started
    assert not [name for name in started if name.startswith("later")]


def test_the_tuning_table_shows_every_setting_and_marks_the_choices(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    plan = load_plan(monkeypatch)
    steps = plan.tuning_steps("pong")
    # Stored as the harness stores them: a setting without method options under its method.
    means = {}
    for number, (cell, label, options, learner) in enumerate(steps):
        stored = label if options else cell.method
        means[plan.learner_name(learner), stored] = (float(number % 3), 3)
    monkeypatch.setattr(plan, "auc_means", lambda root, game: means)
    table = plan.tuning_table("pong").splitlines()[2:]
    assert len(table) == len(steps)
    assert all(row.split(" | ")[3] == "3" for row in table)
    chosen = [row for row in table if row.endswith("| yes |")]
    # One choice a swept cell and match_only's rate: each the third of its three (mean 2.0).
    assert len(chosen) == len({cell.label for cell, *_ in steps})
    assert all(row.split(" | ")[4] == "2.000" for row in chosen)
    del means[next(iter(means))]  # a setting not run yet: nothing is chosen
    table = plan.tuning_table("pong").splitlines()[2:]
    assert table[0].split(" | ")[3:5] == ["0", "—"]
    assert not [row for row in table if row.endswith("| yes |")]


def test_the_committed_summary_is_the_report_of_the_committed_runs(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    plan = load_plan(monkeypatch)
    committed = PLAN.parent / plan.SUMMARY
    if not committed.exists():
        pytest.skip("no factorial run is committed yet")
    assert committed.read_text() == plan.report()


def verdicts(rows: list[str]) -> dict[tuple[str, str], str]:
    """(cell, control) -> the last column of each verdict row."""
    cells = [[part.strip() for part in row.strip("|").split("|")] for row in rows]
    return {(cell[1].removesuffix(" (primary)"), cell[2]): cell[-1] for cell in cells}


def test_the_verdict_needs_every_seed_and_all_three_controls_beaten(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    plan = load_plan(monkeypatch)
    low, high = [float(i) for i in range(10)], [float(i) + 20 for i in range(10)]
    auc = dict.fromkeys(("match_only", "zero_reward", "rr_s1", "rr_s001"), low)
    auc |= {"mg_s1_full": high, "mg_s1_policy": high, "mg_s001_full": low[:5]}
    auc |= {"mg_s001_policy": [value + 0.5 for value in low]}  # overlapping: P about 0.55
    said = verdicts(plan.verdict_rows("pong", auc))
    assert said["mg_s1_full", "match_only"] == "yes"
    assert said["mg_s1_full", "**all three**"] == "**met**"
    assert said["mg_s001_policy", "zero_reward"] == "no"
    assert said["mg_s001_policy", "**all three**"] == "**not met**"
    # Five seeds of ten: no verdict yet, whatever the scores say.
    assert said["mg_s001_full", "match_only"] == "not yet: 10 seeds each needed"
    assert said["mg_s001_full", "**all three**"] == "**not complete**"
    assert said["mg_s001_vhead", "**all three**"] == "**not complete**"  # not run at all
    # One control beaten by too little on all seeds: not met, even with the others beaten.
    auc["rr_s1"] = [value + 19.5 for value in low]
    said = verdicts(plan.verdict_rows("pong", auc))
    assert said["mg_s1_full", "match_only"] == "yes" and said["mg_s1_full", "rr_s1"] == "no"
    assert said["mg_s1_full", "**all three**"] == "**not met**"
    # A control failed and another not run yet: not met (no seed can undo the failure).
    del auc["rr_s1"]
    said = verdicts(plan.verdict_rows("pong", auc))
    assert said["mg_s001_policy", "rr_s001"] == "no" and said["mg_s1_full", "rr_s1"] == "—"
    assert said["mg_s001_policy", "**all three**"] == "**not met**"
    # Near the threshold: 3 ahead gives P 0.755 with the interval above 0.5, 2.5 ahead 0.72.
    auc["rr_s1"] = low
    auc["mg_s1_policy"] = [value + 3 for value in low]
    auc["mg_s1_full"] = [value + 2.5 for value in low]
    said = verdicts(plan.verdict_rows("pong", auc))
    assert said["mg_s1_policy", "**all three**"] == "**met**"
    assert said["mg_s1_full", "match_only"] == "no"
    # Exactly at the threshold counts (P >= 0.75): 3 ahead but the first seed 2.5 ahead wins 75
    # of the 100 pairs; the second 0.5 lower too wins 74.5, not enough though its interval is
    # above 0.5 too (three decimals: ten seeds against ten give P in steps of 0.005).
    at_threshold = [value + 3 for value in low]
    at_threshold[0] = 2.5
    auc["mg_s1_full"] = at_threshold
    row = next(
        row for row in plan.verdict_rows("pong", auc) if "mg_s1_full (primary) | match_only" in row
    )
    assert "| 0.750 [0.515, 0.930]" in row and row.endswith("| yes |")
    auc["mg_s1_full"] = [*at_threshold[:1], 3.5, *at_threshold[2:]]
    row = next(
        row for row in plan.verdict_rows("pong", auc) if "mg_s1_full (primary) | match_only" in row
    )
    assert "| 0.745 [0.515, 0.925]" in row and row.endswith("| no |")
    # rp_std is held to match_only by the same rule, outside the criterion.
    auc["rp_std"] = high
    said = verdicts(plan.verdict_rows("pong", auc))
    assert said["rp_std", "match_only"] == "yes" and ("rp_std", "**all three**") not in said
