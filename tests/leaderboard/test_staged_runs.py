"""Scoring resumes a staged run only where this scoring would have made it: the same config, the
same code and libraries, a machine that computes alike (numpy's BLAS kernels included). A run
staged by older code, or under other kernels, is run again, so an entry never holds it."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from practice_bench.backends.jobs import machine_facts
from practice_bench.leaderboard.machine import NUMPY_BLAS
from practice_bench.leaderboard.scoring import _resumable
from practice_bench.provenance import library_versions
from practice_bench.results import mark_complete, write_config, write_metrics


@dataclass
class StagedJob:
    """The parts of a Job that resumption reads."""

    run_id: str
    recorded: dict[str, Any] = field(default_factory=dict)


def recorded() -> dict[str, Any]:
    """config.json as scoring records it now (the parts resumption compares)."""
    return {"seed": 0, "method": "match_only", "versions": library_versions(), "limits": {}}


def stage(out: Path, run_id: str, config: dict[str, Any], machine: dict[str, Any]) -> None:
    folder = out / run_id
    folder.mkdir(parents=True)
    write_config(folder, config)
    facts = write_metrics(folder, [{"match": 0, "match_return": 1.0}])
    mark_complete(folder, {**facts, "matches": 1, "worker": {"machine": machine}})


@pytest.mark.parametrize(
    ("case", "kept"),
    [
        ("as now", True),
        ("another commit, the same code", True),
        ("other limits", True),
        ("older code", False),
        ("another torch", False),
        ("other BLAS kernels", False),
        ("no machine recorded", False),
        ("another seed", False),
    ],
)
def test_a_staged_run_is_kept_only_if_made_as_now(tmp_path: Path, case: str, kept: bool) -> None:
    config, machine = recorded(), json.loads(json.dumps(machine_facts()))
    versions = config["versions"]
    if case == "another commit, the same code":
        config["versions"] = {**versions, "git_commit": "0" * 40, "git_dirty": True}
    elif case == "other limits":
        config["limits"] = {"timeout_s": 1.0}
    elif case == "older code":
        config["versions"] = {**versions, "source_digest": "0123456789abcdef"}
    elif case == "another torch":
        config["versions"] = {**versions, "torch": "2.0.0"}
    elif case == "other BLAS kernels":
        machine[NUMPY_BLAS] = "openblas 0.3.31 SkylakeX"
    elif case == "no machine recorded":
        machine = {}
    elif case == "another seed":
        config["seed"] = 1
    stage(tmp_path, "pong/match_only/seed_0", config, machine)
    job = StagedJob("pong/match_only/seed_0", recorded())
    todo, done = _resumable(tmp_path, [job])  # type: ignore[list-item]
    assert (done == ["pong/match_only/seed_0"] and todo == []) is kept, case
    assert (todo == [job]) is not kept, case
