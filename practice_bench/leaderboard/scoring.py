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

With ``--held-out FILE`` (leaderboard/heldout.py) the list's seeds are scored too, in the same
containment, after the list is checked against the leaderboard's committed hash: the entry
records them under ``held_out``, each run by its position in the list (``index``), and their
metrics with ``held_out`` true and that position as the seed, so no secret seed is published.
A version whose suite has a newer one is read-only (leaderboard/versions.py): nothing is scored
into it.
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
from practice_bench.threads import THREADS_VARIABLE, torch_threads

from .entry import read_entry, write_entry
from .heldout import HELD_OUT_COLUMN, HeldOut, check_against_commitment, read_held_out
from .machine import machine, same_machine
from .submission import LEADERBOARDS, Submission, SubmissionError, load_submission
from .versions import check_writable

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
    seeds: tuple[int, ...] | None = None,
) -> list[Job]:
    """A job per game x seed (default: the suite's scoring seeds)."""
    from practice_bench.agents.registry import default_learner, get_learner

    source, code = submission.source(), submission.code()
    jobs = []
    for game, entry in suite.games.items():
        learner = entry.learner or default_learner(entry.schedule.match_env.game)
        spec = get_learner(learner)
        learner_options = spec.config_to_dict(spec.make_config(entry.learner_options))
        for seed in suite.seeds if seeds is None else seeds:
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
    held_out: Path | None = None,
) -> Path:
    """Score a submission (module docstring); the entry's folder. ``time_floor_s`` and
    ``memory_gib`` are the floor of every run's time limit and its address space; ``held_out``
    a held-out list file whose seeds are scored too."""
    threads = torch_threads()
    if threads != 1:
        # Entries compare across submissions and re-run bit for bit only at one thread a run.
        raise SubmissionError(
            f"{THREADS_VARIABLE}={threads}: scoring runs every run on one torch thread; unset it"
        )
    submission = load_submission(folder)
    suite = get_suite(suite_name)
    overlap = sorted(set(submission.tuning_seeds) & set(suite.seeds))
    if overlap:
        raise SubmissionError(
            f"{submission.folder}/submission.toml: tuning_seeds {overlap} are scoring seeds of "
            f"suite {suite.name!r} ({list(suite.seeds)}); tune on others (100 and up)"
        )
    board = check_writable(root, suite)
    hidden = _held_out_list(held_out, board, suite, submission)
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
        if times is not None and (game, seed) not in times and seed not in suite.seeds:
            # A held-out seed: match_only's slowest scoring run of the game sets its limit.
            known = [seconds for (g, _), seconds in times.items() if g == game]
            if known:
                return RunLimits(max(TIME_MULTIPLE * max(known), time_floor_s), memory_gib)
        if times is None or (game, seed) not in times:
            return RunLimits(UNTIMED_S, memory_gib)
        return RunLimits(max(TIME_MULTIPLE * times[(game, seed)], time_floor_s), memory_gib)

    jobs = _jobs(submission, suite, inspected["options"], limits)
    hidden_jobs = (
        _jobs(submission, suite, inspected["options"], limits, hidden.seeds) if hidden else []
    )
    count = workers if workers is not None else None
    if backend_name == "local":
        backend: Any = LocalBackend(
            count or 1, sandbox=sandbox, limits=RunLimits(UNTIMED_S, MEMORY_GIB)
        )
    else:
        backend = make_backend(backend_name, count, address, RunLimits(UNTIMED_S, MEMORY_GIB))
    extra = f" and {len(hidden_jobs)} on held-out seeds" if hidden_jobs else ""
    say(
        f"scoring {submission.name} on {suite.describe()}: {len(jobs)} runs{extra} on "
        f"{backend.describe()}"
    )
    with tempfile.TemporaryDirectory(prefix="practice_bench_scoring_") as staging:
        out = Path(staging) / "results"
        started = time.perf_counter()
        summary = run_sweep(Plan(suite, out, tuple(jobs + hidden_jobs), (), ()), backend)
        seconds = time.perf_counter() - started
        runs, frames = _gather(out, jobs)
        hidden_runs, hidden_frames = _gather(out, hidden_jobs)
    if hidden is not None:
        # Held-out runs are known by their position in the list: the seeds stay secret.
        position = {seed: index for index, seed in enumerate(hidden.seeds)}
        for run in hidden_runs:
            run["index"] = position[run.pop("seed")]
        for frame in hidden_frames:
            frame["seed"] = frame["seed"].map(position)
        frames = [frame.assign(**{HELD_OUT_COLUMN: False}) for frame in frames] + [
            frame.assign(**{HELD_OUT_COLUMN: True}) for frame in hidden_frames
        ]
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
    if hidden is not None:
        entry["held_out"] = {
            "sha256": hidden.commitment(),
            "seeds": len(hidden.seeds),
            "runs": hidden_runs,
        }
    folder_written = write_entry(target, entry, metrics, replace)
    say(
        f"{len(runs) - len(failed)} of {len(runs)} runs complete, {len(failed)} failed "
        f"({summary.seconds:.0f} s); entry written to {folder_written}"
    )
    for run in failed:
        say(f"failed {run['game']} seed {run['seed']}: {run['error']}")
    if hidden is not None:
        hidden_failed = [run for run in hidden_runs if run["outcome"] != "complete"]
        say(
            f"held-out seeds: {len(hidden_runs) - len(hidden_failed)} of {len(hidden_runs)} runs "
            f"complete, {len(hidden_failed)} failed"
        )
        for run in hidden_failed:
            say(f"failed {run['game']} held-out seed #{run['index']}: {run['error']}")
    return folder_written


def _held_out_list(
    path: Path | None, board: Path, suite: Suite, submission: Submission
) -> HeldOut | None:
    """The held-out list at ``path`` checked against the board's commitment; None for none."""
    if path is None:
        return None
    held = read_held_out(path)
    check_against_commitment(held, board, str(path))
    clash = sorted(set(held.seeds) & set(suite.seeds))
    if clash:
        raise SubmissionError(
            f"held-out list {path}: seeds {clash} are scoring seeds of suite {suite.name!r}"
        )
    tuned = sorted(set(held.seeds) & set(submission.tuning_seeds))
    if tuned:
        raise SubmissionError(
            f"held-out list {path}: {submission.folder}/submission.toml tuned on held-out seeds "
            f"{tuned}; its held-out column would not be held out"
        )
    return held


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


def rescore(
    names: list[str] | None,
    suite_name: str = "quick",
    workers: int | None = None,
    root: Path = LEADERBOARDS,
    held_out: Path | None = None,
    say: Callable[[str], None] = print,
) -> list[Path]:
    """Score again every submission under ``<root>/submissions`` (or those ``names``) on the
    suite's current version, replacing their entries there; the entries written.

    match_only goes first, since the others' time limits come from its entry. A submission that
    cannot be scored is said and skipped, the others are scored, and a ValueError at the end
    names every one that failed (submissions are code, so each is re-run, never copied over)."""
    suite = get_suite(suite_name)
    board = check_writable(root, suite)
    if held_out is not None:  # once, before any run, rather than once per submission
        check_against_commitment(read_held_out(held_out), board, str(held_out))
    submissions = Path(root) / "submissions"
    found = (
        sorted(path.name for path in submissions.iterdir() if (path / "submission.toml").is_file())
        if submissions.is_dir()
        else []
    )
    if names is not None:
        unknown = sorted(set(names) - set(found))
        if unknown:
            raise SubmissionError(
                f"no submissions {unknown} in {submissions}; there are {found or 'none'}"
            )
        found = [name for name in found if name in names]
    if not found:
        raise SubmissionError(f"{submissions} holds no submissions to re-score")
    order = sorted(found, key=lambda name: (name != REFERENCE, name))
    written, failed = [], []
    for position, name in enumerate(order, 1):
        say(f"[{position}/{len(order)}] re-scoring {name} on {suite.describe()}")
        try:
            written.append(
                score(
                    submissions / name,
                    suite_name,
                    workers,
                    root=root,
                    replace=True,
                    say=say,
                    held_out=held_out,
                )
            )
        except ValueError as error:
            say(f"could not re-score {name}: {error}")
            failed.append(f"{name} ({error})")
    if failed:
        raise SubmissionError(
            f"{len(failed)} of {len(order)} submissions not re-scored: {'; '.join(failed)}"
        )
    return written
