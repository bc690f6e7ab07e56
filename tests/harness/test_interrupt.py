"""Stopping a sweep (SIGTERM, as Ctrl-C): workers stop with it, and the same command resumes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from practice_bench.results import load_results, load_status

from ..processes import alive, descendants

# End to end (fresh processes, sandboxes, kernels, installs): `make test-integration`; CI runs it.
pytestmark = pytest.mark.integration


def _terminal_signals() -> None:
    """A shell's job starts with Ctrl-C's default action, whatever the test process inherited
    (a pytest worker may ignore SIGINT, and an ignored signal stays ignored across exec)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def started_sweep(
    out: Path, matches: int, own_group: bool = False, env: dict[str, str] | None = None
) -> tuple[list[str], subprocess.Popen, set]:
    """A 2-worker smoke sweep of ``matches`` a run into ``out`` (with ``own_group``, in a process
    group of its own, as a terminal's foreground job; in ``env`` where given), once both runs are
    under way: its command, process and workers."""
    command = [sys.executable, "-c", "from practice_bench.cli import app; app()", "run"]
    command += ["--suite", "smoke", "--games", "corridor", "--methods", "meta_gradient"]
    command += ["--seeds", "0-1", "--matches", str(matches), "--workers", "2", "--out", str(out)]
    sweep = subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=own_group,
        preexec_fn=_terminal_signals,
        env=env,
    )
    # Generous: the slots' warm-up (torch's first steps) took over a minute with both cores busy.
    deadline = time.monotonic() + 180
    # Each worker slot forks a process per run: two slots and two runs make four. A smoke run of
    # 100 matches ends in about 1.5 s, so a short sweep could end before it was interrupted; the
    # tests give each run enough matches to outlast the poll.
    while len(descendants(sweep.pid)) < 4 and time.monotonic() < deadline:
        time.sleep(0.05)
    workers = descendants(sweep.pid)
    assert len(workers) >= 4, f"the sweep runs its two runs in worker processes: {workers}"
    return command, sweep, workers


def assert_stopped(out: Path, sweep: subprocess.Popen, workers: set) -> None:
    """The sweep ended as interrupted, no worker outlives it, its runs are left unfinished."""
    output, _ = sweep.communicate(timeout=60)
    assert sweep.returncode == 130, output
    assert "interrupted: 0 of 2 runs finished" in " ".join(output.split())
    assert "Traceback" not in output
    time.sleep(0.5)
    assert not [pid for pid in workers if alive(pid)], "no worker outlives the sweep"
    # The runs were stopped, not failed by their methods: the same command runs them again.
    assert set(load_status(out)["status"]) == {"unfinished"}


def test_a_stopped_sweep_stops_its_workers_and_resumes(tmp_path: Path) -> None:
    out = tmp_path / "out"
    # About 10 s a run alone: long enough not to end before the signal, short enough to resume.
    command, sweep, workers = started_sweep(out, matches=800)
    sweep.send_signal(signal.SIGTERM)
    assert_stopped(out, sweep, workers)
    again = subprocess.run(command, capture_output=True, text=True, timeout=300, env=os.environ)
    assert again.returncode == 0, again.stdout + again.stderr
    assert "2 runs written" in again.stdout
    assert load_results(out).groupby("seed").size().to_dict() == {0: 800, 1: 800}


def test_ctrl_c_to_the_process_group_stops_the_sweep(tmp_path: Path) -> None:
    out = tmp_path / "out"
    _, sweep, workers = started_sweep(out, matches=20_000, own_group=True)
    os.killpg(sweep.pid, signal.SIGINT)
    assert_stopped(out, sweep, workers)


def test_a_killed_driver_leaves_no_worker_and_no_scratch_folder(tmp_path: Path) -> None:
    """kill -9 of the driver: its worker slots end their runs and themselves, and remove their
    scratch folders (what the driver does when it stops them, and cannot do dead)."""
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    environment = {**os.environ, "TMPDIR": str(scratch)}
    _, sweep, workers = started_sweep(tmp_path / "out", matches=20_000, env=environment)
    assert len(list(scratch.iterdir())) == 2, "each of the two slots has a scratch folder"
    sweep.send_signal(signal.SIGKILL)
    sweep.wait()
    deadline = time.monotonic() + 20
    while [pid for pid in workers if alive(pid)] and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [pid for pid in workers if alive(pid)], "no worker outlives the driver"
    assert list(scratch.iterdir()) == [], "no scratch folder left behind"
