"""The Ray backend: each run a Ray task of one CPU, on a local instance or a cluster.

Ray is imported only here, and only when this backend is made.
"""

from __future__ import annotations

import atexit
import os
import socket
import time
from collections.abc import Iterator, Sequence
from typing import Any

from practice_bench.threads import worker_environment

from .errors import POLL_S, WORKERS_PER_CORE, BackendError, check_workers, threads_or_error
from .jobs import PROGRESS_INTERVAL_S, Job, Outcome, ProgressFn
from .limits import RunLimits
from .local import LocalBackend

CONNECT_TIMEOUT_S = 5.0  # an unreachable Ray address is reported after this long


def _check_reachable(address: str) -> None:
    """Fail fast on an address nothing listens on (ray.init would retry for minutes)."""
    host, separator, port = address.rpartition(":")
    if not separator or not host or not port.isdigit():
        raise BackendError(f"--address {address!r} must be auto or HOST:PORT, e.g. 10.0.0.5:6379")
    try:
        with socket.create_connection((host, int(port)), timeout=CONNECT_TIMEOUT_S):
            pass
    except OSError as error:
        raise BackendError(
            f"cannot reach a Ray cluster at --address {address!r} ({error.strerror or error}); "
            "start one with `ray start --head` there, or leave --address out for a local instance"
        ) from None


def _resolve_auto() -> str:
    """The address `ray start --head` recorded on this machine (or RAY_ADDRESS)."""
    try:
        from ray._private.services import canonicalize_bootstrap_address_or_die
    except ImportError:  # a Ray without this helper: let ray.init find the cluster itself
        return "auto"
    try:
        return str(canonicalize_bootstrap_address_or_die("auto"))
    except ConnectionError:
        raise BackendError(
            "--address auto found no running Ray cluster on this machine; start one with "
            "`ray start --head` (or set RAY_ADDRESS), or leave --address out for a local instance"
        ) from None


# The worker slot of this Ray worker process (a local backend of one slot, kept between tasks).
_SLOT: LocalBackend | None = None


def _worker_slot(threads: int) -> LocalBackend:
    """This Ray worker's slot, started by its first task: a zygote that forks a fresh process
    per run, as the local backend's slots do, so that a run starts in milliseconds instead of a
    Ray worker process importing torch and the package anew."""
    global _SLOT
    if _SLOT is None:
        os.environ.update(worker_environment(threads))
        _SLOT = LocalBackend(1, keep_slots=True)
        atexit.register(_SLOT.close)
    return _SLOT


def _ray_task(job: Job, board: Any, threads: int, interval: float, limits: RunLimits) -> Outcome:
    """One run as a Ray task: in a fresh process forked by this worker's slot, under the run's
    limits; progress goes to the board actor without waiting for it."""
    import ray

    def report(run_id: str, done: int, matches: int) -> None:
        sent = board.update.remote(run_id, done, matches)
        if done == matches:  # the board has every report of the run before its outcome is ready
            ray.get(sent)

    slot = _worker_slot(threads)
    slot.progress_interval, slot.limits = interval, limits
    outcomes = list(slot.execute([job], report))
    return outcomes[0]


class _ProgressBoard:
    """A Ray actor that collects the running runs' progress reports until the driver takes them."""

    def __init__(self) -> None:
        self.reports: list[tuple[str, int, int]] = []

    def update(self, run_id: str, done: int, matches: int) -> None:
        self.reports.append((run_id, done, matches))

    def take(self) -> list[tuple[str, int, int]]:
        reports, self.reports = self.reports, []
        return reports


class RayBackend:
    """Each run a Ray task (one CPU): on a local Ray instance, or on a cluster (``address``).

    Without ``address`` it starts a local instance with ``workers`` CPUs (default: this
    machine's). With ``address="auto"`` it joins the cluster ``ray start --head`` started on
    this machine, with ``HOST:PORT`` the one whose head listens there; then ``workers``, when
    given, caps how many runs are in flight at once, else the cluster's CPUs decide. Every node
    needs the same practice-bench and library versions installed (config.json records them).
    """

    name = "ray"

    def __init__(
        self,
        address: str | None = None,
        workers: int | None = None,
        progress_interval: float = PROGRESS_INTERVAL_S,
        limits: RunLimits | None = None,
    ) -> None:
        self.address = address
        self.limits = limits or RunLimits()
        self.progress_interval = progress_interval
        # A local instance runs on this machine's cores, bounded as the local backend is; a
        # cluster's size is its own.
        most = WORKERS_PER_CORE * (os.cpu_count() or 1) if address is None else None
        self.workers = None if workers is None else check_workers(workers, most)
        self.threads = threads_or_error()
        try:
            import ray  # noqa: F401
        except ImportError:
            raise BackendError(
                "the ray backend needs Ray: pip install 'practice-bench[ray]'"
            ) from None
        # Resolved and checked now, so that a bad address fails before anything is written.
        self.resolved = None if address is None else address
        self._owns_ray: bool | None = None  # set by prepare(): whether we must shut Ray down
        if address == "auto":
            self.resolved = _resolve_auto()
        if self.resolved not in (None, "auto"):
            _check_reachable(self.resolved)

    def describe(self, per_run: bool = False) -> str:
        where = "a local instance" if self.address is None else f"the cluster at {self.resolved}"
        limits = f" (limits {self.limits.timeout_s:g} s, {self.limits.memory_gib:g} GiB)"
        return f"ray on {where}, {self.threads} torch threads per task, a process per run" + (
            "" if per_run else limits
        )

    def prepare(self) -> None:
        """Connect (or start a local instance) now: a cluster that is not there fails the sweep
        before it writes anything."""
        if self._owns_ray is None:
            self._owns_ray = self._connect()

    def _connect(self) -> bool:
        """Connect (or start a local instance); whether this backend must shut Ray down."""
        import logging

        import ray

        if ray.is_initialized():  # a notebook or a test connected already: use that
            return False
        settings: dict[str, Any] = {"logging_level": logging.WARNING, "log_to_driver": False}
        if self.address is None:
            ray.init(
                num_cpus=self.workers or os.cpu_count() or 1,
                include_dashboard=False,
                object_store_memory=256 * 1024**2,  # results are small; leave memory to runs
                **settings,
            )
        else:
            address = self.resolved
            try:
                ray.init(address=address, **settings)
            except ConnectionError as error:
                raise BackendError(f"cannot join the Ray cluster at {address!r}: {error}") from None
        return True

    def execute(self, jobs: Sequence[Job], on_progress: ProgressFn) -> Iterator[Outcome]:
        import ray

        self.prepare()
        owns, self._owns_ray = bool(self._owns_ray), None
        in_flight: dict[Any, Job] = {}
        started: dict[Any, float] = {}
        finished = False
        try:
            # One board per driver (a job's namespace is its own), kept for its later sweeps.
            board: Any = (
                ray.remote(num_cpus=0)(_ProgressBoard)
                .options(name="practice_bench_progress", get_if_exists=True)
                .remote()
            )
            # Each worker's slot forks a fresh process per run: nothing one run does reaches the
            # next, and the worker (which runs nothing of a run's) serves run after run.
            task = ray.remote(num_cpus=1, max_retries=0)(_ray_task)
            # No more runs in flight than there are CPUs: Ray does not keep submission order, and
            # the plan's longest-first order is what keeps the workers busy until the end.
            limit = self.workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
            waiting = list(jobs)
            poll: list[Any] = []  # the board's take() in flight, never waited for while runs go on

            def drain(everything: bool) -> None:
                """Pass on the board's reports; with ``everything``, all made so far (a take
                sent now runs after the final report of any run whose outcome is ready)."""
                if not poll:
                    poll.append(board.take.remote())
                if not everything and not ray.wait(poll, timeout=0)[0]:
                    return
                batches = [ray.get(poll.pop())]
                if everything:
                    batches.append(ray.get(board.take.remote()))
                for batch in batches:
                    for run_id, done, matches in batch:
                        on_progress(run_id, done, matches)

            while waiting or in_flight:
                while waiting and len(in_flight) < limit:
                    job = waiting.pop(0)
                    reference = task.remote(
                        job, board, self.threads, self.progress_interval, job.limits or self.limits
                    )
                    in_flight[reference], started[reference] = job, time.monotonic()
                ready, _ = ray.wait(list(in_flight), num_returns=1, timeout=POLL_S)
                drain(everything=bool(ready))
                for reference in ready:
                    job = in_flight.pop(reference)
                    try:
                        yield ray.get(reference)
                    except ray.exceptions.RayError as error:  # the worker died, or Ray failed
                        yield Outcome.failure(job, f"{type(error).__name__}: {error}")
                now = time.monotonic()
                for reference, job in list(in_flight.items()):
                    limits = job.limits or self.limits
                    if now - started[reference] > limits.timeout_s:
                        ray.cancel(reference, force=True)
                        del in_flight[reference]
                        yield Outcome.failure(job, f"Timeout: {limits.timeout_message()}")
            finished = True
        finally:
            if not finished:  # interrupted: a cluster would go on running the tasks otherwise
                for reference in in_flight:
                    ray.cancel(reference, force=True)
            if owns:
                ray.shutdown()
