"""A faulty or hostile method cannot break the sweep or other runs: a process per run, limits,
a locked results directory, and nothing left running when the driver is killed."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from practice_bench.results import load_results, load_status
from tests.reference.metrics import HERE as REFERENCE

from ..processes import alive, descendants

# End to end (fresh processes, sandboxes, kernels, installs): `make test-integration`; CI runs it.
pytestmark = pytest.mark.integration

HOSTILE = Path(__file__).parent / "methods" / "hostile.py"
CLI = [sys.executable, "-c", "from practice_bench.cli import app; app()"]


def sweep(out: Path, methods: str, *args: str) -> list[str]:
    return [
        *CLI,
        *("run", "--suite", "smoke", "--games", "corridor", "--seeds", "0", "--out", str(out)),
        *("--methods-from", str(HOSTILE), "--methods", methods, *args),
    ]


def test_hostile_methods_fail_their_own_runs_and_no_other(tmp_path: Path) -> None:
    methods = "exits_test,interrupts_test,sleeps_test,hogs_test,patches_test,forks_test,match_only"
    command = sweep(tmp_path, methods, "--workers", "1", "--run-timeout", "3", "--run-memory", "2")
    done = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert done.returncode == 1, done.stdout + done.stderr  # some runs failed; the sweep ended
    errors = {
        Path(row.path).parent.name: row.error
        for row in load_status(tmp_path).itertuples()
        if row.status == "failed"
    }
    assert errors["exits_test"] == "SystemExit: 0"
    assert errors["interrupts_test"].startswith("KeyboardInterrupt")
    assert errors["sleeps_test"] == "Timeout: timeout after 3 s (the run's time limit)"
    assert errors["hogs_test"].startswith("MemoryError: memory limit 2 GiB")
    assert set(errors) == {"exits_test", "interrupts_test", "sleeps_test", "hogs_test"}
    # The patch of the corridor's rules stays in patches_test's process: match_only, run after it
    # by the same single worker, scores exactly as in a clean sweep.
    results = load_results(tmp_path)
    mine = results[results["method"] == "match_only"].reset_index(drop=True)
    reference = pd.read_parquet(REFERENCE / "smoke.parquet")
    clean = reference[
        (reference["game"] == "corridor")
        & (reference["method"] == "match_only")
        & (reference["seed"] == 0)
    ].reset_index(drop=True)
    assert mine["match_return"].tolist() == clean["match_return"].tolist()
    assert (results[results["method"] == "patches_test"]["match_return"] > 40).all()
    config = json.loads((tmp_path / "corridor/sleeps_test/seed_0/config.json").read_text())
    assert config["limits"] == {"timeout_s": 3.0, "memory_gib": 2.0}


def test_a_second_sweep_into_a_directory_in_use_is_refused(tmp_path: Path) -> None:
    first = subprocess.Popen(
        sweep(tmp_path, "sleeps_test", "--run-timeout", "60"),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        deadline = time.monotonic() + 60
        while not (tmp_path / "corridor/sleeps_test/seed_0/config.json").exists():
            assert time.monotonic() < deadline, "the first sweep never started its run"
            time.sleep(0.1)
        start = time.monotonic()
        second = subprocess.run(
            sweep(tmp_path, "match_only"), capture_output=True, text=True, timeout=60
        )
        refused_after = time.monotonic() - start
        said = " ".join(second.stdout.split())
        assert second.returncode == 2, said
        assert f"is in use by another sweep (pid {first.pid}:" in said
        # The lock is not waited for; the bound is the interpreter's start and imports on a
        # busy machine (1.0-1.6 s measured with the first sweep running on 2 loaded cores).
        assert refused_after < 5, refused_after
        assert not (tmp_path / "corridor/match_only").exists(), "the refused sweep wrote nothing"
    finally:
        first.send_signal(signal.SIGTERM)
        first.communicate(timeout=60)
    # The lock goes with its holder: the same sweep can run now.
    again = subprocess.run(sweep(tmp_path, "match_only"), capture_output=True, text=True)
    assert again.returncode == 0, again.stdout + again.stderr


def test_killing_the_driver_leaves_no_process_of_the_sweep(tmp_path: Path) -> None:
    driver = subprocess.Popen(
        sweep(
            tmp_path, "sleeps_test,forks_and_sleeps_test", "--workers", "2", "--run-timeout", "60"
        ),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 60
    while len(descendants(driver.pid)) < 5 and time.monotonic() < deadline:
        time.sleep(0.1)  # both worker slots, both runs' processes, the forked child
    time.sleep(1.0)
    processes = descendants(driver.pid)
    assert len(processes) >= 5, "the sweep runs in processes of its own"
    os.kill(driver.pid, signal.SIGKILL)
    driver.wait()
    time.sleep(5)
    assert not [pid for pid in processes if alive(pid)], "every process died with the driver"


def test_a_run_forked_from_a_warm_slot_imports_nothing_more(tmp_path: Path) -> None:
    # What a run's process imports or sets up first it pays in every run; the slot's warm-up
    # does it once. Every built-in method on every game, in the order a sweep runs them.
    script = """
import sys
from pathlib import Path
from practice_bench.backends import zygote
from practice_bench.backends.jobs import execute_job
from practice_bench.runner import plan_sweep
from practice_bench.suites import get_suite
import practice_bench.training
zygote._warm_up()
suite = get_suite("smoke").with_overrides(matches=2)
for game in suite.games:
    plan = plan_sweep(suite=suite, out=Path(sys.argv[1]) / game, games=[game], seeds=[0])
    for job in plan.jobs:
        before = set(sys.modules)
        assert not execute_job(job).failed, job.run_id
        print(job.run_id, sorted(set(sys.modules) - before))
"""
    found = subprocess.run(
        [sys.executable, "-c", script, str(tmp_path)], capture_output=True, text=True, timeout=300
    )
    assert found.returncode == 0, found.stderr
    lines = found.stdout.splitlines()
    assert len(lines) >= 15, found.stdout  # 3 games x 5 methods
    assert all(line.endswith(" []") for line in lines), found.stdout


def test_a_sandboxed_runs_processes_are_held_together_to_its_limits() -> None:
    from practice_bench.backends import Job, RunLimits, zygote

    class Usage:
        def __init__(self, resident: float, cpu: float) -> None:
            self.resident, self.cpu = resident, cpu

        def usage(self) -> tuple[float, float]:
            return self.resident, self.cpu

    job, limits, gib = Job("pong/m/seed_0", {}, {}, 1), RunLimits(10, 1), 1024**3
    over = zygote._over_limits(job, Usage(1.5 * gib, 1), limits)
    assert over.error == (
        "MemoryError: memory limit 1 GiB (the run's address space) exceeded by its processes"
    )
    over = zygote._over_limits(job, Usage(0.5 * gib, 11), limits)
    assert over.error == (
        "Timeout: CPU time over 10 s (the run's time limit, its threads and processes together)"
    )
    assert zygote._over_limits(job, Usage(0.5 * gib, 9), limits) is None


def test_the_run_monitor_adds_up_the_processes_of_nested_pid_namespaces() -> None:
    from practice_bench.backends.isolation import RunMonitor

    # The burner spins until it has used 0.6 s of CPU itself, however loaded the machine is.
    burner = "import time\nwhile time.process_time() < 0.6: pass\ntime.sleep(30)\n"
    _, before = RunMonitor().usage()  # other tests' sandboxes, running meanwhile
    process = subprocess.Popen(["unshare", "-Urpf", "--kill-child", sys.executable, "-c", burner])
    deadline, resident, cpu = time.monotonic() + 30, 0, 0.0
    try:
        while time.monotonic() < deadline and process.poll() is None:
            resident, cpu = RunMonitor().usage()
            cpu -= before
            if cpu > 0.5:
                break
            time.sleep(0.1)
    finally:
        process.kill()
        process.wait()
    if process.returncode not in (0, -9):
        pytest.skip("user and PID namespaces cannot be made here (unshare -Urpf failed)")
    # At least the burner's (a sandbox of another test running meanwhile would add its own).
    assert resident > 5 * 1024**2 and cpu > 0.5, (resident, cpu)


def test_a_fresh_tmp_keeps_the_read_only_binds_inside_it(tmp_path: Path) -> None:
    """A project cloned under /tmp stays visible to its runs, and read-only."""
    script = f"""
import os, subprocess, sys
from practice_bench.backends.isolation import fresh_tmpfs
top = {str(tmp_path)!r}
subprocess.run(["mount", "-t", "tmpfs", "tmpfs", top], check=True)
os.makedirs(top + "/clone/code")
subprocess.run(["mount", "--bind", "-o", "ro", sys.prefix, top + "/clone/code"], check=True)
subprocess.run(["mount", "-o", "remount,bind,ro", top + "/clone/code"], check=True)
open(top + "/scratch", "w").write("gone with the old tmpfs")
fresh_tmpfs(top, 1 << 20, "1777")
print(sorted(os.listdir(top)), os.path.exists(top + "/clone/code/pyvenv.cfg") or
      os.path.isdir(top + "/clone/code/lib"))
try:
    open(top + "/clone/code/planted", "w")
except OSError as error:
    print(error.strerror)
"""
    done = subprocess.run(
        ["unshare", "-Urm", sys.executable, "-c", script], capture_output=True, text=True
    )
    if done.returncode != 0 and "unshare" in done.stderr:
        pytest.skip(f"user and mount namespaces cannot be made here: {done.stderr.strip()}")
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == ["['clone'] True", "Read-only file system"], done.stdout
