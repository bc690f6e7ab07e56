"""A run's process keeps freed memory for reuse (backends/allocator.py)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from practice_bench.backends import jobs
from practice_bench.runner import plan_sweep
from practice_bench.suites import get_suite

FAULTS = """
import resource, sys
import numpy as np
from practice_bench.backends.allocator import keep_freed_memory
if sys.argv[1] == "kept":
    assert keep_freed_memory()
def step():  # a training step's tensors: 50 of 1 MiB, all freed at its end
    return sum(float(a[-1]) for a in [np.ones(1 << 17) for _ in range(50)])
step()
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(20):
    step()
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


def page_faults(how: str) -> int:
    done = subprocess.run(
        [sys.executable, "-c", FAULTS, how], capture_output=True, text=True, check=True
    )
    return int(done.stdout)


def test_freed_blocks_are_reused_not_mapped_again() -> None:
    if sys.platform != "linux":
        pytest.skip("glibc's mallopt is Linux's")
    default, kept = page_faults("default"), page_faults("kept")
    assert default > 20 * 5000, "a step's memory is given back and mapped afresh by default"
    assert kept < default / 20, (kept, default)


def test_every_run_sets_it_before_anything_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls: list[str] = []
    monkeypatch.setattr(jobs, "keep_freed_memory", lambda: calls.append("kept") or True)
    suite = get_suite("smoke").with_overrides(matches=1)
    (job,) = plan_sweep(suite=suite, out=tmp_path, games=["corridor"], seeds=[0]).jobs[:1]
    assert not jobs.execute_job(job).failed
    assert calls == ["kept"]
