"""Where runs execute: a local process pool (``local``), or Ray tasks on a local instance or a
cluster (``ray_cluster``).

Both backends take :class:`~.jobs.Job` values, run each through :func:`~.jobs.execute_job` in a
worker process, pass the workers' per-match progress to ``on_progress`` and yield every run's
:class:`~.jobs.Outcome` as it finishes. Workers return records; the driver writes them
(runner.run_sweep).

Same seeds, same metrics: every run seeds all of its randomness itself and torch runs on
``PRACTICE_BENCH_TORCH_THREADS`` threads (default 1) in every worker (practice_bench.threads), so
neither the backend nor the worker count changes a single bit of the metrics (wall times aside).
"""

from __future__ import annotations

import os

from .errors import BackendError
from .jobs import PROGRESS_INTERVAL_S, Backend, Job, Outcome, ProgressFn, execute_job
from .limits import RunLimits
from .local import LocalBackend
from .ray_cluster import RayBackend

__all__ = [
    "PROGRESS_INTERVAL_S",
    "Backend",
    "BackendError",
    "Job",
    "LocalBackend",
    "Outcome",
    "ProgressFn",
    "RayBackend",
    "RunLimits",
    "execute_job",
    "make_backend",
    "workers_of",
]


def workers_of(backend: Backend) -> int:
    """How many runs ``backend`` runs at once (this machine's cores where it does not say: a
    Ray backend left to size itself)."""
    return int(getattr(backend, "workers", None) or os.cpu_count() or 1)


def make_backend(
    name: str, workers: int | None, address: str | None, limits: RunLimits | None = None
) -> Backend:
    """The backend ``practice-bench run --backend NAME`` asks for, with clear errors."""
    if name == "local":
        if address is not None:
            raise BackendError("--address is for --backend ray; the local backend has none")
        count = workers if workers is not None else (os.cpu_count() or 1)
        return LocalBackend(count, limits=limits)
    if name == "ray":
        return RayBackend(address, workers, limits=limits)
    raise BackendError(f"unknown backend {name!r}; known backends: local, ray")
