"""Sweeps: a suite's games x methods x seeds planned into runs, run on a backend, stored.

The flow of ``practice-bench run``::

    plan = plan_sweep(suite, out, games, methods, seeds)   # validates everything, writes nothing
    summary = run_sweep(plan, LocalBackend(workers=2))     # or RayBackend(address)

:func:`plan_sweep` refuses a results directory of another suite (or version, or overrides),
skips complete runs (after checking their metrics files and that their config is the one it
would run now) and plans the rest: new runs, failed ones and unfinished ones, each from the
start. :func:`run_sweep` writes the suite record and each run's config.json, hands the runs to
the backend, and stores each outcome as it arrives: metrics and completion marker, or the error.

Workers never write results: :func:`execute_job` runs one config and returns its records (or
its error) to the driver, which writes them. So the results directory needs no shared file
system on a cluster, and one process writes it.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib
import json
import os
import platform
import re
import socket
import subprocess
import time
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path
from typing import Any, Protocol

from practice_bench.results import (
    SUITE_FILE,
    ResultsError,
    clear_run,
    mark_complete,
    mark_failed,
    read_config,
    read_metrics,
    read_suite_record,
    run_directory,
    run_folders,
    run_status,
    write_config,
    write_metrics,
    write_suite_record,
)
from practice_bench.suites import GameEntry, Suite, SuiteError

# Libraries whose versions every run records (results are only comparable across the same ones).
RECORDED_LIBRARIES = (
    "torch",
    "numpy",
    "scipy",
    "pandas",
    "pyarrow",
    "pettingzoo",
    "gymnasium",
    "pymunk",
)
PROGRESS_INTERVAL_S = 0.5  # how often a worker reports a running run's matches


# --- command-line values -----------------------------------------------------------------------


def parse_seeds(text: str) -> list[int]:
    """Seeds from "0-4" (inclusive range), "0,3,5", or a mix ("0-2,7"); clear errors otherwise."""
    seeds: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if re.fullmatch(r"\d+", part):
            seeds.append(int(part))
        elif match := re.fullmatch(r"(\d+)-(\d+)", part):
            low, high = int(match[1]), int(match[2])
            if low > high:
                raise ValueError(f"seed range {part!r} is empty: write it low-high, e.g. 0-4")
            seeds.extend(range(low, high + 1))
        else:
            raise ValueError(
                f"seeds {text!r}: {part!r} is not a seed (an integer >= 0) or a range like 0-4"
            )
    duplicates = sorted({seed for seed in seeds if seeds.count(seed) > 1})
    if duplicates:
        raise ValueError(f"seeds {text!r} repeat {duplicates}")
    return seeds


def parse_names(text: str, what: str) -> list[str]:
    names = [name.strip() for name in text.split(",") if name.strip()]
    if not names:
        raise ValueError(f"no {what} given")
    if len(set(names)) != len(names):
        raise ValueError(f"{what} {text!r} repeat a name")
    return names


def _json_or_text(raw: str) -> Any:
    try:
        return json.loads(raw)
    except json.JSONDecodeError:
        return raw


def parse_method_options(items: Sequence[str], methods: Sequence[str]) -> dict[str, dict[str, Any]]:
    """``["meta_gradient.match_samples=previous"]`` -> {"meta_gradient": {"match_samples": ...}}.

    Values are read as JSON when they parse (numbers, true/false), else kept as strings.
    """
    from practice_bench.agents.methods import get_method, make_options

    options: dict[str, dict[str, Any]] = {}
    for item in items:
        found = re.fullmatch(r"(\w+)\.(\w+)=(.*)", item)
        if not found:
            raise ValueError(f"method option {item!r} must look like METHOD.NAME=VALUE")
        method, name, raw = found[1], found[2], found[3]
        if method not in methods:
            raise ValueError(f"method option {item!r} is for {method!r}, which is not being run")
        options.setdefault(method, {})[name] = _json_or_text(raw)
    for method, values in options.items():
        make_options(get_method(method), values)  # raises, naming the allowed options
    return options


def parse_learner_options(items: Sequence[str]) -> dict[str, Any]:
    """``["entropy_coefficient=0.05"]`` -> {"entropy_coefficient": 0.05}.

    The names are checked against each game's learner when the runs are planned.
    """
    values: dict[str, Any] = {}
    for item in items:
        name, separator, raw = item.partition("=")
        if not separator or not name.isidentifier():
            raise ValueError(f"learner option {item!r} must look like NAME=VALUE")
        values[name] = _json_or_text(raw)
    return values


# --- one run's config ----------------------------------------------------------------------------


def make_run_config(entry: GameEntry, method: str, seed: int) -> Any:
    """The training.RunConfig of ``method`` on ``entry``'s game under ``seed``.

    Raises ValueError naming an unknown method, learner or option.
    """
    from practice_bench.training import RunConfig

    return RunConfig(
        entry.schedule,
        method,
        seed,
        dict(entry.method_options.get(method, {})),
        entry.learner,
        dict(entry.learner_options),
    )


@functools.cache
def _git_commit() -> dict[str, Any]:
    """The commit of the source tree the package runs from, and whether it has local changes.

    None when the package is not a file tracked by git (an installed wheel, even inside a venv
    that lies in some other repository).
    """
    source = Path(__file__).resolve()

    def git(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            ["git", *args], cwd=source.parent, capture_output=True, text=True, timeout=10
        )

    try:
        tracked = git("ls-files", "--error-unmatch", source.name)
        commit = git("rev-parse", "HEAD")
        if tracked.returncode != 0 or commit.returncode != 0:
            return {"git_commit": None, "git_dirty": None}
        status = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.TimeoutExpired):
        return {"git_commit": None, "git_dirty": None}
    return {"git_commit": commit.stdout.strip(), "git_dirty": bool(status.stdout.strip())}


@functools.cache
def source_digest() -> str:
    """SHA-256 (16 hex digits) of the package's code and data: the games, agents and harness.

    It tells runs made by different code apart where the version and commit do not (a working
    tree with local changes).
    """
    import practice_bench

    digest = hashlib.sha256()
    roots = [Path(practice_bench.__file__).resolve().parent]
    for name in ("games", "agents"):
        module = importlib.import_module(f"practice_bench.{name}")
        roots += [Path(path).resolve() for path in module.__path__]
    for root in sorted(set(roots)):
        for path in sorted(root.rglob("*")):
            if path.suffix in (".py", ".txt", ".json") and "__pycache__" not in path.parts:
                digest.update(f"{path.relative_to(root.parent)}\n".encode())
                digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


@functools.cache
def library_versions() -> dict[str, Any]:
    from practice_bench import __version__

    versions: dict[str, Any] = {
        "practice_bench": __version__,
        **_git_commit(),
        "source_digest": source_digest(),
    }
    versions["python"] = platform.python_version()
    for name in RECORDED_LIBRARIES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def recorded_config(config: Any, suite: Suite) -> dict[str, Any]:
    """The run's config as config.json records it: the resolved spec, suite, env and versions."""
    from practice_bench.games import get_game

    schedule = config.schedule
    resolved = json.loads(json.dumps(config.to_dict()))  # tuples become lists, as read back
    return {
        **resolved,
        "game": get_game(schedule.match_env.game).name,
        "suite": suite.identity(),
        "env_versions": {
            "match_env": schedule.match_env.game,
            "practice_env": schedule.practice_env.game,
        },
        "versions": library_versions(),
    }


def _comparable(config: Mapping[str, Any]) -> dict[str, Any]:
    return {key: value for key, value in config.items() if key != "versions"}


def _differences(old: Any, new: Any, prefix: str = "") -> list[str]:
    if isinstance(old, dict) and isinstance(new, dict):
        found = []
        for key in sorted(set(old) | set(new)):
            found += _differences(old.get(key), new.get(key), f"{prefix}{key}.")
        return found
    return [] if old == new else [f"{prefix.rstrip('.')}: {old!r} -> {new!r}"]


# --- planning ------------------------------------------------------------------------------------


def expected_steps(config: Mapping[str, Any]) -> int:
    """A rough size of a run, to order runs by: its matches, each one step plus, for a method that
    practises or plays extra matches, its practice budgets in env steps (an episode counted at
    the practice env's max_cycles)."""
    from practice_bench.agents.methods import get_method
    from practice_bench.games import get_game

    schedule = config["schedule"]
    method = get_method(config["method"])
    if not (method.practises or getattr(method, "plays_extra_matches", False)):
        return int(schedule["matches"])
    practice_env = schedule["practice_env"]
    episode = getattr(
        get_game(practice_env["game"]).load().raw_env(**practice_env["kwargs"]), "max_cycles", 1
    )
    practice = sum(
        budget["amount"] * (episode if budget["unit"] == "episodes" else 1)
        for budget in (schedule["practice_before"], schedule["practice_after"])
    )
    return int(schedule["matches"]) * (1 + practice)


@dataclass(frozen=True)
class Job:
    """One run to execute: what a worker needs (config) and what the driver stores (recorded)."""

    run_id: str  # "<game>/<method>/seed_<seed>", the run's folder under the results directory
    config: Mapping[str, Any]  # RunConfig.to_dict()
    recorded: Mapping[str, Any]  # config.json
    matches: int


@dataclass(frozen=True)
class Plan:
    suite: Suite
    out: Path
    jobs: tuple[Job, ...]  # to run: new, failed or unfinished
    complete: tuple[str, ...]  # run ids already complete, skipped
    retried: tuple[str, ...]  # run ids of jobs that failed or were left unfinished before
    # Complete runs made with other code or libraries, and what differs: kept, but worth a word.
    drifted: tuple[tuple[str, str], ...] = ()

    @property
    def total(self) -> int:
        return len(self.jobs) + len(self.complete)


def check_results_directory(out: Path, suite: Suite) -> None:
    """Refuse a results directory that holds another suite's results (or is not a directory)."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ResultsError(f"--out {str(out)!r} is a file, not a results directory")
    if not out.exists():
        return
    record = read_suite_record(out)
    if record is None:
        if run_folders(out):
            raise ResultsError(
                f"{out} holds runs without a {SUITE_FILE} (made by another version of "
                "practice-bench?); use another --out"
            )
        return
    theirs = record.get("identity", {})
    ours = suite.identity()
    if {k: theirs.get(k) for k in ours} != ours:
        overrides = theirs.get("overrides") or {}
        made = (
            f"suite {theirs.get('name')!r} v{theirs.get('version')} (digest "
            f"{theirs.get('digest')})"
            + (f" with overrides {json.dumps(overrides)}" if overrides else "")
        )
        raise ResultsError(
            f"{out} holds results of {made}; this sweep is {suite.describe()}. Results of "
            "different suites, versions or overrides are never mixed: use another --out"
        )


def plan_sweep(
    suite: Suite,
    out: Path,
    games: Sequence[str] | None = None,
    methods: Sequence[str] | None = None,
    seeds: Sequence[int] | None = None,
) -> Plan:
    """Validate a sweep and decide which runs it executes; writes nothing.

    ``games`` default to the suite's, ``methods`` to the suite's (also for ["all"]), ``seeds`` to
    the suite's. Raises ValueError (SuiteError, ResultsError) naming what is not allowed.
    """
    from practice_bench.agents.methods import get_method

    out = Path(out)
    entries = [suite.entry(game) for game in (games or list(suite.games))]
    if methods is None or list(methods) == ["all"]:
        methods = list(suite.methods)
    for method in methods:
        get_method(method)  # raises, naming the registered methods
    seeds = list(suite.seeds if seeds is None else seeds)
    if not seeds:
        raise SuiteError("no seeds given")
    check_results_directory(out, suite)
    jobs, complete, retried = [], [], []
    drifted: list[tuple[str, str]] = []
    for entry in entries:
        for method in methods:
            for seed in seeds:
                config = make_run_config(entry, method, seed)
                recorded = recorded_config(config, suite)
                run_id = f"{recorded['game']}/{method}/seed_{seed}"
                folder = run_directory(out, recorded["game"], method, seed)
                status = run_status(folder)
                if status == "complete":
                    previous = read_config(folder)
                    changes = _differences(_comparable(previous), _comparable(recorded))
                    if changes:
                        raise ResultsError(
                            f"{folder} holds a complete run with a different config "
                            f"({'; '.join(changes[:3])}); use another --out"
                        )
                    read_metrics(folder)  # raises, naming a damaged metrics file
                    complete.append(run_id)
                    drift = _differences(previous.get("versions", {}), recorded["versions"])
                    if drift:
                        drifted.append((run_id, "; ".join(drift)))
                    continue
                if status is not None:
                    retried.append(run_id)
                jobs.append(Job(run_id, config.to_dict(), recorded, config.schedule.matches))
    # Longest first, so that no worker is left with a long run while the others sit idle.
    jobs.sort(key=lambda job: -expected_steps(job.config))
    return Plan(suite, out, tuple(jobs), tuple(complete), tuple(retried), tuple(drifted))


# --- executing -----------------------------------------------------------------------------------

ProgressFn = Callable[[str, int, int], None]  # (run_id, matches done, matches in all)


@dataclass(frozen=True)
class Outcome:
    """What a worker sends back: the run's records, or its error."""

    run_id: str
    records: list[dict[str, Any]] | None  # None when the run failed
    error: str | None = None  # "ExceptionType: message"
    traceback: str | None = None
    matches_done: int = 0
    seconds: float = 0.0
    worker: Mapping[str, Any] = field(default_factory=dict)  # host, pid, torch threads

    @property
    def failed(self) -> bool:
        return self.error is not None

    @classmethod
    def failure(cls, job: Job, error: str, matches_done: int = 0) -> Outcome:
        return cls(job.run_id, None, error, None, matches_done)


def execute_job(
    job: Job, report: ProgressFn | None = None, interval: float = PROGRESS_INTERVAL_S
) -> Outcome:
    """Run one job in this process and return its records; any exception becomes its error.

    ``report(run_id, done, matches)`` is called when the run starts, as matches finish (at most
    once every ``interval`` seconds; 0: after every match), and after the last match.
    """
    import torch

    from practice_bench.training import RunConfig, run

    start, cpu_start = time.perf_counter(), time.process_time()
    records: list[dict[str, Any]] = []
    last_report = start

    def worker() -> dict[str, Any]:
        return {
            "host": socket.gethostname(),
            "pid": os.getpid(),
            "threads": torch.get_num_threads(),
            # CPU seconds, unlike wall seconds, hardly change when other work shares the cores.
            "cpu_seconds": round(time.process_time() - cpu_start, 3),
        }

    try:
        if report is not None:
            report(job.run_id, 0, job.matches)
        config = RunConfig.from_dict(job.config)
        for record in run(config):
            records.append(dataclasses.asdict(record))
            now = time.perf_counter()
            if report is not None and (
                now - last_report >= interval or len(records) == job.matches
            ):
                report(job.run_id, len(records), job.matches)
                last_report = now
    except Exception as error:
        return Outcome(
            job.run_id,
            None,
            f"{type(error).__name__}: {error}",
            traceback.format_exc(),
            len(records),
            time.perf_counter() - start,
            worker(),
        )
    return Outcome(
        job.run_id, records, None, None, len(records), time.perf_counter() - start, worker()
    )


class Backend(Protocol):
    """Runs jobs somewhere and yields their outcomes as they finish (any order)."""

    name: str

    def describe(self) -> str: ...

    def prepare(self) -> None:
        """Connect to whatever runs the jobs; raise BackendError when it cannot be reached."""

    def execute(self, jobs: Sequence[Job], on_progress: ProgressFn) -> Iterator[Outcome]: ...


@dataclass
class SweepSummary:
    total: int
    skipped: int
    completed: list[str] = field(default_factory=list)
    failed: list[tuple[str, str]] = field(default_factory=list)  # (run_id, error)
    seconds: float = 0.0


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def run_sweep(
    plan: Plan,
    backend: Backend,
    on_progress: ProgressFn | None = None,
    on_outcome: Callable[[Outcome], None] | None = None,
) -> SweepSummary:
    """Execute a plan on ``backend``, storing every outcome as it arrives."""
    start = time.perf_counter()
    summary = SweepSummary(plan.total, len(plan.complete))
    if not plan.jobs:
        return summary
    backend.prepare()  # an unreachable cluster fails here, before anything is written
    if read_suite_record(plan.out) is None:
        write_suite_record(
            plan.out,
            {
                "identity": plan.suite.identity(),
                "suite": plan.suite.to_dict(),
                "created": _now(),
                "versions": library_versions(),
            },
        )
    by_id = {job.run_id: job for job in plan.jobs}
    for job in plan.jobs:
        folder = plan.out / job.run_id
        clear_run(folder)
        write_config(folder, job.recorded)
    for outcome in backend.execute(plan.jobs, on_progress or (lambda *_: None)):
        job = by_id[outcome.run_id]
        folder = plan.out / job.run_id
        facts = {
            "seconds": round(outcome.seconds, 3),
            "finished": _now(),
            "backend": backend.describe(),
            "worker": dict(outcome.worker),
        }
        if outcome.failed or outcome.records is None or len(outcome.records) != job.matches:
            error = outcome.error or (
                f"the run returned {outcome.matches_done} of {job.matches} matches"
            )
            mark_failed(
                folder,
                {
                    **facts,
                    "error": error,
                    "traceback": outcome.traceback,
                    "matches_done": outcome.matches_done,
                    "matches": job.matches,
                },
            )
            summary.failed.append((job.run_id, error))
        else:
            stored = write_metrics(folder, outcome.records)
            mark_complete(folder, {**facts, **stored, "matches": job.matches})
            summary.completed.append(job.run_id)
        if on_outcome is not None:
            on_outcome(outcome)
    summary.seconds = time.perf_counter() - start
    return summary
