"""Scoring a submission: every game x scoring seed of the leaderboard's suite, re-run, contained.

``practice-bench leaderboard score SUBMISSION --suite quick`` runs the submission's method on the
same seeds and budgets as the baselines and stores the entry (leaderboard/entry.py). Every run
is contained: a fresh process of its own, in the sandbox where bubblewrap is installed (else the
entry says it is unsandboxed), an address-space limit (4 GiB), a time limit of TIME_MULTIPLE
times match_only's wall time on the same game and seed on this machine (from match_only's entry,
or timed first), one torch thread, and the policy's parameters checked around every hook call
(a checksum: a method that sets them fails as tampering). The driver never imports the
submission's code: it is inspected in a process of its own (leaderboard/inspect_method.py), and
results are written by the driver alone from what the runs return. A run that raises, returns
non-finite rewards, passes its limits or tampers counts in the entry as failed, with its message:
never dropped, never retried.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import pandas as pd

from practice_bench.backends import Job, LocalBackend, RunLimits, make_backend
from practice_bench.backends.sandbox import Sandbox, find_sandbox
from practice_bench.provenance import library_versions
from practice_bench.results import load_status, read_metrics
from practice_bench.runner import Plan, record, run_sweep
from practice_bench.suites import Suite, get_suite

from .entry import board_folder, read_entry, write_entry
from .machine import machine, same_machine
from .submission import LEADERBOARDS, Submission, SubmissionError, load_submission

MEMORY_GIB = 4.0
TIME_MULTIPLE = 30.0  # meta_gradient takes about 14 times match_only's time on quick PacMan
TIME_FLOOR_S = 120.0  # no run's limit is shorter (the start of a run, a busy machine)
UNTIMED_S = 4 * 3600.0  # match_only's own limit, and any run's when timing it first fails
REFERENCE = "match_only"


def inspect(submission: Submission, suite: str, sandbox: Sandbox | None) -> dict[str, Any]:
    """The submission's method name and resolved options per game on ``suite`` (a shipped
    suite's name or a suite file), from a process of its own."""
    command = [
        sys.executable,
        "-m",
        "practice_bench.leaderboard.inspect_method",
        str(submission.folder),
        suite,
    ]
    scratch = tempfile.mkdtemp(prefix="practice_bench_inspect_")
    if sandbox is not None:
        command = [*sandbox.command(scratch), *command]
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    except subprocess.TimeoutExpired:
        raise SubmissionError(
            f"{submission.folder}/method.py: importing it took over 300 s"
        ) from None
    finally:
        subprocess.run(["rm", "-rf", scratch], check=False)
    lines = done.stdout.strip().splitlines()
    try:
        answer = json.loads(lines[-1])
    except (IndexError, ValueError):
        raise SubmissionError(
            f"{submission.folder}: inspecting its method failed: {done.stderr.strip()[-300:]}"
        ) from None
    if not answer["ok"]:
        raise SubmissionError(f"{submission.folder}: {answer['error']}")
    return answer


def reference_times(board: Path, here: dict[str, Any]) -> dict[tuple[str, int], float] | None:
    """match_only's wall time per (game, seed) from its entry, if scored on this machine."""
    folder = board / "entries" / REFERENCE
    if not folder.is_dir():
        return None
    entry, _ = read_entry(folder)
    if not same_machine(entry["machine"], here):
        return None
    return {
        (run["game"], run["seed"]): run["seconds"]
        for run in entry["runs"]
        if run["outcome"] == "complete"
    }


def _jobs(
    submission: Submission,
    suite: Suite,
    options: dict[str, dict[str, Any]],
    limits: Callable[[str, int], RunLimits],
) -> list[Job]:
    from practice_bench.agents.registry import default_learner, get_learner

    source, code = submission.source(), submission.code()
    jobs = []
    for game, entry in suite.games.items():
        learner = entry.learner or default_learner(entry.schedule.match_env.game)
        spec = get_learner(learner)
        learner_options = spec.config_to_dict(spec.make_config(entry.learner_options))
        for seed in suite.seeds:
            config = {
                "schedule": entry.schedule.to_dict(),
                "method": submission.method,
                "method_options": options[game],
                "seed": seed,
                "learner": learner,
                "learner_options": learner_options,
            }
            run_limits = limits(game, seed)
            recorded = record(config, suite, submission.name, source, run_limits)
            run_id = f"{game}/{submission.name}/seed_{seed}"
            matches = entry.schedule.matches
            jobs.append(Job(run_id, config, recorded, matches, code, "checksum", run_limits))
    return jobs


def score(
    folder: str | Path,
    suite_name: str = "quick",
    workers: int | None = None,
    backend_name: str = "local",
    address: str | None = None,
    root: Path = LEADERBOARDS,
    replace: bool = False,
    say: Callable[[str], None] = print,
    time_floor_s: float = TIME_FLOOR_S,
    memory_gib: float = MEMORY_GIB,
) -> Path:
    """Score a submission (module docstring); the entry's folder. ``time_floor_s`` and
    ``memory_gib`` are the floor of every run's time limit and its address space."""
    submission = load_submission(folder)
    suite = get_suite(suite_name)
    overlap = sorted(set(submission.tuning_seeds) & set(suite.seeds))
    if overlap:
        raise SubmissionError(
            f"{submission.folder}/submission.toml: tuning_seeds {overlap} are scoring seeds of "
            f"suite {suite.name!r} ({list(suite.seeds)}); tune on others (100 and up)"
        )
    board = board_folder(root, suite)
    target = board / "entries" / submission.name
    if target.exists() and not replace:
        raise SubmissionError(f"{target} exists: an entry is scored once (rescore with --replace)")
    sandbox, sandbox_note = find_sandbox() if backend_name == "local" else (None, "")
    if backend_name != "local":
        sandbox_note = f"no sandbox: the {backend_name} backend runs tasks as its workers do"
    say(sandbox_note)
    inspected = inspect(submission, suite_name, sandbox)
    here = machine()
    times = reference_times(board, here)
    if times is None and submission.method != REFERENCE:
        say(f"timing {REFERENCE} on this machine first, to set the runs' time limits")
        times = _time_reference(suite, workers, sandbox)

    def limits(game: str, seed: int) -> RunLimits:
        if times is None or (game, seed) not in times:
            return RunLimits(UNTIMED_S, memory_gib)
        return RunLimits(max(TIME_MULTIPLE * times[(game, seed)], time_floor_s), memory_gib)

    jobs = _jobs(submission, suite, inspected["options"], limits)
    count = workers if workers is not None else None
    if backend_name == "local":
        backend: Any = LocalBackend(
            count or 1, sandbox=sandbox, limits=RunLimits(UNTIMED_S, MEMORY_GIB)
        )
    else:
        backend = make_backend(backend_name, count, address, RunLimits(UNTIMED_S, MEMORY_GIB))
    say(
        f"scoring {submission.name} on {suite.describe()}: {len(jobs)} runs on {backend.describe()}"
    )
    with tempfile.TemporaryDirectory(prefix="practice_bench_scoring_") as staging:
        out = Path(staging) / "results"
        started = time.perf_counter()
        summary = run_sweep(Plan(suite, out, tuple(jobs), (), ()), backend)
        seconds = time.perf_counter() - started
        runs, frames = _gather(out, jobs)
    metrics = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    failed = [run for run in runs if run["outcome"] != "complete"]
    entry = {
        "entry": submission.name,
        "scored": datetime.now(UTC).isoformat(timespec="seconds"),
        "division": submission.division,
        "submission": submission.to_dict(),
        "method_source": submission.source().to_dict(),
        "options": inspected["options"],
        "suite": suite.identity(),
        "suite_source": suite_name,  # a shipped suite's name, or the suite file scored on
        "env_ids": {
            game: {
                "match_env": e.schedule.match_env.game,
                "practice_env": e.schedule.practice_env.game,
            }
            for game, e in suite.games.items()
        },
        "versions": library_versions(),
        "machine": here,
        "sandboxed": sandbox is not None,
        "sandbox": sandbox_note,
        "checks": "checksum",
        "limits": {
            "memory_gib": memory_gib,
            "time_multiple_of_match_only": TIME_MULTIPLE,
            "time_floor_s": time_floor_s,
        },
        "runs": runs,
        "seconds": round(seconds, 1),
    }
    folder_written = write_entry(target, entry, metrics, replace)
    say(
        f"{len(runs) - len(failed)} of {len(runs)} runs complete, {len(failed)} failed "
        f"({summary.seconds:.0f} s); entry written to {folder_written}"
    )
    for run in failed:
        say(f"failed {run['game']} seed {run['seed']}: {run['error']}")
    return folder_written


def _gather(out: Path, jobs: list[Job]) -> tuple[list[dict[str, Any]], list[pd.DataFrame]]:
    """Each run's outcome facts, and the metrics of the complete ones (game and seed first)."""
    status = {
        Path(row.path).relative_to(out).as_posix(): row for row in load_status(out).itertuples()
    }
    runs, frames = [], []
    for job in jobs:
        game, _, seed = job.run_id.split("/")
        row = status.get(job.run_id)
        folder = out / job.run_id
        marker = folder / (
            "complete.json" if row is not None and row.status == "complete" else "failed.json"
        )
        facts = json.loads(marker.read_text()) if marker.is_file() else {}
        outcome = row.status if row is not None else "unfinished"
        runs.append(
            {
                "game": game,
                "seed": int(seed.removeprefix("seed_")),
                "outcome": outcome,
                "error": facts.get("error"),
                "seconds": facts.get("seconds"),
                "peak_rss_mb": facts.get("worker", {}).get("peak_rss_mb"),
                "matches_done": facts.get("rows", facts.get("matches_done", 0)),
                "timeout_s": job.limits.timeout_s,
            }
        )
        if outcome == "complete":
            frame = read_metrics(folder)
            frame.insert(0, "seed", int(seed.removeprefix("seed_")))
            frame.insert(0, "game", game)
            frames.append(frame)
    return runs, frames


def _time_reference(
    suite: Suite, workers: int | None, sandbox: Sandbox | None
) -> dict[tuple[str, int], float]:
    """match_only's wall time per game and seed, run here in the same containment."""
    from practice_bench.runner import Variant, plan_sweep

    with tempfile.TemporaryDirectory(prefix="practice_bench_timing_") as staging:
        out = Path(staging) / "results"
        plan = plan_sweep(suite, out, None, [Variant(REFERENCE)])
        run_sweep(
            plan,
            LocalBackend(workers or 1, sandbox=sandbox, limits=RunLimits(UNTIMED_S, MEMORY_GIB)),
        )
        times = {}
        for row in load_status(out).itertuples():
            if row.status == "complete":
                times[(row.game, int(row.seed))] = float(row.seconds)
    return times
