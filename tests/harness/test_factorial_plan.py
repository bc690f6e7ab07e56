"""The factorial's driver (notebooks/study/factorial/plan.py): `--workers` reaches every run it
starts, and a setting whose folder is packed is skipped, the others run and then packed."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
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
    monkeypatch.setattr(plan, "run_all", started.append)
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
