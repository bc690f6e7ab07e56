"""What a backend runs and returns: a :class:`Job` (one run's config) and its :class:`Outcome`.

Workers never write results: :func:`execute_job` runs one config in the worker's process and
returns its records (or its error) to the driver, which writes them (runner.run_sweep). So the
results directory needs no shared file system on a cluster, and one process writes it.
"""

from __future__ import annotations

import functools
import os
import socket
import time
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

from .allocator import keep_freed_memory

PROGRESS_INTERVAL_S = 0.5  # how often a worker reports a running run's matches
ProgressFn = Callable[[str, int, int], None]  # (run_id, matches done, matches in all)


@dataclass(frozen=True)
class Job:
    """One run to execute: what a worker needs (config) and what the driver stores (recorded)."""

    run_id: str  # "<game>/<label>/seed_<seed>", the run's folder under the results directory
    config: Mapping[str, Any]  # RunConfig.to_dict()
    recorded: Mapping[str, Any]  # config.json; its "method_source" is the method's code digest
    matches: int
    # The text of a method's files where it comes from a file or package folder, so that a
    # worker anywhere imports exactly the code the driver planned with (agents.methods.loading).
    method_code: Mapping[str, str] = field(default_factory=dict)
    # How a hook that changes the policy is caught (agents.learner_interface.PolicyGuard).
    checks: str = "versions"
    limits: Any = None  # this run's RunLimits where they differ from the backend's
    # Record every action for the leaderboard's replay (practice_bench/match_replay.py).
    record_actions: bool = False
    # The top-level modules a method may import, kept by an import guard as it runs (the
    # leaderboard's rule); None: no guard.
    allowed_imports: tuple[str, ...] | None = None

    def to_dict(self) -> dict[str, Any]:
        """The job as JSON-ready data, as it travels to a worker slot."""
        return {
            "run_id": self.run_id,
            "config": self.config,
            "recorded": self.recorded,
            "matches": self.matches,
            "method_code": dict(self.method_code),
            "checks": self.checks,
            "limits": None if self.limits is None else self.limits.to_dict(),
            "record_actions": self.record_actions,
            "allowed_imports": None if self.allowed_imports is None else list(self.allowed_imports),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Job:
        from .limits import RunLimits

        limits = data["limits"]
        return cls(
            data["run_id"],
            data["config"],
            data["recorded"],
            data["matches"],
            data["method_code"],
            data["checks"],
            None if limits is None else RunLimits(**limits),
            data["record_actions"],
            None if data["allowed_imports"] is None else tuple(data["allowed_imports"]),
        )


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
    # The recorded actions where the job asked for them: {"match": [bytes per env copy],
    # "practice": [...]} (practice_bench/match_replay.py).
    actions: Mapping[str, Any] | None = None

    @property
    def failed(self) -> bool:
        return self.error is not None

    @classmethod
    def failure(cls, job: Job, error: str, matches_done: int = 0) -> Outcome:
        return cls(job.run_id, None, error, None, matches_done)


class Backend(Protocol):
    """Runs jobs somewhere and yields their outcomes as they finish (any order)."""

    name: str

    def describe(self, per_run: bool = False) -> str:
        """Where and how runs run; ``per_run``: without the limits, where each run has its own."""
        ...

    def prepare(self) -> None:
        """Connect to whatever runs the jobs; raise BackendError when it cannot be reached."""

    def execute(self, jobs: Sequence[Job], on_progress: ProgressFn) -> Iterator[Outcome]: ...


@functools.cache
def machine_facts() -> dict[str, Any]:
    """What bit-identical re-runs depend on (CPU model and flags, torch build and vector width,
    numpy's BLAS kernels), read once a process: on another CPU or torch build long runs part
    ways."""
    from practice_bench.leaderboard.machine import IDENTITY, NUMPY_BLAS, machine

    facts = machine()
    return {key: facts[key] for key in (*IDENTITY, "torch_capability", NUMPY_BLAS)}


def execute_job(
    job: Job, report: ProgressFn | None = None, interval: float = PROGRESS_INTERVAL_S
) -> Outcome:
    """Run one job in this process and return its records; any exception becomes its error,
    SystemExit and KeyboardInterrupt raised by a method's code included (the process running a
    run ignores Ctrl-C; the driver stops runs itself).

    ``report(run_id, done, matches)`` is called when the run starts, as matches finish (at most
    once every ``interval`` seconds; 0: after every match), and after the last match.
    """
    import torch

    from practice_bench.agents.integrity import ImportGuard, Integrity
    from practice_bench.agents.learner_interface import TamperError
    from practice_bench.agents.methods.loading import import_shipped
    from practice_bench.match_replay import ActionLog
    from practice_bench.threads import set_torch_threads
    from practice_bench.training import RunConfig, run

    keep_freed_memory()
    start, cpu_start = time.perf_counter(), time.process_time()
    records: list[dict[str, Any]] = []
    last_report = start
    computer = dict(machine_facts())

    def worker() -> dict[str, Any]:
        return {
            "host": socket.gethostname(),
            "pid": os.getpid(),
            "threads": torch.get_num_threads(),
            "machine": computer,
            # CPU seconds, unlike wall seconds, hardly change when other work shares the cores.
            "cpu_seconds": round(time.process_time() - cpu_start, 3),
        }

    actions = ActionLog() if job.record_actions else None
    integrity = None
    try:
        if report is not None:
            report(job.run_id, 0, job.matches)
        if job.allowed_imports is not None:
            ImportGuard(job.allowed_imports).install()
        if job.checks == "checksum":  # before any of the method's code runs
            set_torch_threads()  # as the run will have them
            integrity = Integrity.capture()
        source = job.recorded.get("method_source")
        if source is not None:
            import_shipped(source, job.method_code)
        problem = integrity.problem() if integrity is not None else None
        if problem is not None:
            raise TamperError(
                f"{job.config['method']}: tampered as its code was imported: it {problem}"
            )
        config = RunConfig.from_dict(job.config)
        for record in run(config, job.checks, actions, integrity):  # type: ignore[arg-type]
            records.append(record.row())
            now = time.perf_counter()
            if report is not None and (
                now - last_report >= interval or len(records) == job.matches
            ):
                report(job.run_id, len(records), job.matches)
                last_report = now
    except BaseException as error:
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
        job.run_id,
        records,
        None,
        None,
        len(records),
        time.perf_counter() - start,
        worker(),
        None if actions is None else actions.as_bytes(),
    )
