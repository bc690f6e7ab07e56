"""Where runs execute: a local process pool, or Ray tasks on a local instance or a cluster.

Both backends take :class:`~practice_bench.runner.Job` values, run each through
:func:`~practice_bench.runner.execute_job` in a worker process, pass the workers' per-match
progress to ``on_progress`` and yield every run's :class:`~practice_bench.runner.Outcome` as it
finishes. Workers return records; the driver writes them (runner.run_sweep).

Same seeds, same metrics: every run seeds all of its randomness itself and torch runs on
``PRACTICE_BENCH_TORCH_THREADS`` threads (default 1) in every worker, so neither the backend nor
the worker count changes a single bit of the metrics (wall times aside). One thread per worker is
also what keeps ``workers`` runs from fighting over the cores: run as many workers as cores.

Local workers fork from a server process that has imported torch and the training code once;
each worker's initializer sets the thread variables, and ``training.run`` applies them to torch.
This module imports neither torch nor ray itself: Ray is imported only by the Ray backend.
"""

from __future__ import annotations

import multiprocessing
import os
import queue
import signal
import socket
from collections.abc import Callable, Generator, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from practice_bench.runner import PROGRESS_INTERVAL_S, Job, Outcome, ProgressFn, execute_job

THREADS_VARIABLE = "PRACTICE_BENCH_TORCH_THREADS"
TaskFn = Callable[[Job, ProgressFn, float], Outcome]  # execute_job, or a stand-in in tests
POLL_S = 0.1  # how long the driver waits for an outcome before it looks at progress again
PRELOADED = ("torch", "numpy", "gymnasium", "pettingzoo", "pymunk")  # into the fork server
CONNECT_TIMEOUT_S = 5.0  # an unreachable Ray address is reported after this long
# Pool breaks with no run in flight (workers dying as they start) before the sweep gives up.
MAX_POOL_BREAKS = 3


class BackendError(ValueError):
    """A backend that cannot start: bad settings, Ray missing, an unreachable cluster."""


def torch_threads() -> int:
    """Torch threads per worker: PRACTICE_BENCH_TORCH_THREADS, default 1."""
    raw = os.environ.get(THREADS_VARIABLE, "1")
    if not raw.isdigit() or int(raw) < 1:
        raise BackendError(f"{THREADS_VARIABLE}={raw!r} must be an integer >= 1")
    return int(raw)


def _check_workers(workers: int) -> int:
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise BackendError(f"--workers {workers!r} is not allowed; it must be an integer >= 1")
    return workers


def _worker_environment(threads: int) -> dict[str, str]:
    """Thread settings for a worker, before it imports torch (and its BLAS)."""
    value = str(threads)
    return {
        THREADS_VARIABLE: value,
        "OMP_NUM_THREADS": value,
        "MKL_NUM_THREADS": value,
        "OPENBLAS_NUM_THREADS": value,
    }


# --- local process pool --------------------------------------------------------------------------

_progress_queue: Any = None  # the worker's end of the driver's progress queue
_driver_pid = 0


def _init_local_worker(progress: Any, threads: int, driver_pid: int) -> None:
    global _progress_queue, _driver_pid
    os.environ.update(_worker_environment(threads))
    _progress_queue, _driver_pid = progress, driver_pid
    # Ctrl-C is the driver's to handle: it stops the workers itself (LocalBackend._run_pool).
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _report_to_queue(run_id: str, done: int, matches: int) -> None:
    try:
        os.kill(_driver_pid, 0)
    except ProcessLookupError:  # the driver was killed: nobody will store this run
        os._exit(1)
    _progress_queue.put((run_id, done, matches))


def _local_task(task: TaskFn, job: Job, interval: float) -> Outcome:
    return task(job, _report_to_queue, interval)


WORKER_DIED = (
    "WorkerDied: the worker process running it died (killed, out of memory, or a crash in "
    "native code)"
)


class LocalBackend:
    """A pool of ``workers`` processes on this machine, each running one run at a time.

    Worker processes start from a fork server (no state inherited from the driver) and are
    reused across runs. When a worker dies (killed, out of memory, a crash in native code)
    the pool breaks and every run in flight stops: those runs are run again one at a time, so
    that only the run that kills its worker alone is recorded as failed; the rest go on.
    """

    name = "local"

    def __init__(
        self,
        workers: int,
        task: TaskFn = execute_job,
        progress_interval: float = PROGRESS_INTERVAL_S,
    ) -> None:
        self.workers = _check_workers(workers)
        self.threads = torch_threads()
        self.task = task  # a module-level function (tests swap in one that crashes)
        self.progress_interval = progress_interval
        self.failed = "a pool break"  # why workers last failed to start, for the error message

    def describe(self) -> str:
        return f"local, {self.workers} workers x {self.threads} torch threads"

    def prepare(self) -> None:
        """Nothing to connect to: worker processes start with the first runs."""

    def execute(self, jobs: Sequence[Job], on_progress: ProgressFn) -> Iterator[Outcome]:
        context = multiprocessing.get_context("forkserver")
        # Workers fork from a server that has imported torch once, so a pool (and a pool rebuilt
        # after a worker died) starts in a fraction of a second. Only libraries are preloaded: an
        # error in the project's code then fails runs, with its message, not the server.
        context.set_forkserver_preload(list(PRELOADED))
        progress = context.Queue()
        pending, suspects = list(jobs), list[Job]()
        unexplained = 0  # pool breaks with no run in flight to blame
        try:
            while pending or suspects:
                if suspects:  # alone in a pool of one, a run that breaks it is the one to blame
                    job = suspects.pop(0)
                    broken, _ = yield from self._run_pool(context, progress, [job], 1, on_progress)
                    if broken:
                        yield Outcome.failure(job, WORKER_DIED)
                    continue
                broken, pending = yield from self._run_pool(
                    context, progress, pending, self.workers, on_progress
                )
                suspects += broken
                unexplained += not broken and bool(pending)
                if unexplained >= MAX_POOL_BREAKS:
                    for job in pending:
                        yield Outcome.failure(
                            job, f"WorkerDied: worker processes die as they start ({self.failed})"
                        )
                    pending = []
        finally:
            progress.close()
            progress.join_thread()

    def _run_pool(
        self,
        context: Any,
        progress: Any,
        jobs: list[Job],
        workers: int,
        on_progress: ProgressFn,
    ) -> Generator[Outcome, None, tuple[list[Job], list[Job]]]:
        """Run ``jobs`` on one pool, yielding outcomes; if the pool breaks, return the runs that
        were in flight and those that had not started (else two empty lists)."""
        started: set[str] = set()

        def drain() -> None:
            while True:
                try:
                    run_id, done, matches = progress.get_nowait()
                except queue.Empty:
                    return
                started.add(run_id)
                on_progress(run_id, done, matches)

        pool = ProcessPoolExecutor(
            max_workers=min(workers, len(jobs)),
            mp_context=context,
            initializer=_init_local_worker,
            initargs=(progress, self.threads, os.getpid()),
        )
        futures: dict[Future[Outcome], Job] = {}
        try:
            for job in jobs:
                futures[pool.submit(_local_task, self.task, job, self.progress_interval)] = job
        except (BrokenProcessPool, EOFError, OSError) as error:  # no worker could be started
            self.failed = f"{type(error).__name__}: {error}"
            pool.shutdown(wait=True, cancel_futures=True)
            return [], list(jobs)
        unfinished: list[Job] = []
        finished = False
        try:
            while futures:
                done, _ = wait(futures, timeout=POLL_S, return_when=FIRST_COMPLETED)
                drain()
                for future in done:
                    job = futures.pop(future)
                    try:
                        outcome = future.result()
                    except BrokenProcessPool:
                        unfinished.append(job)
                        continue
                    started.discard(job.run_id)
                    yield outcome
            finished = True
        finally:  # after a break every future fails at once, so the loop above ends soon
            if not finished:  # interrupted (Ctrl-C, SIGTERM): stop the runs in flight now
                for process in list(getattr(pool, "_processes", {}).values()):
                    process.terminate()
            pool.shutdown(wait=True, cancel_futures=True)
        drain()  # the last messages of runs that were in flight
        in_flight = [job for job in unfinished if job.run_id in started]
        return in_flight, [job for job in unfinished if job.run_id not in started]


# --- Ray -----------------------------------------------------------------------------------------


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


def _ray_task(job: Job, board: Any, threads: int, interval: float) -> Outcome:
    """One run as a Ray task; progress goes to the board actor without waiting for it."""
    os.environ.update(_worker_environment(threads))

    import ray

    def report(run_id: str, done: int, matches: int) -> None:
        sent = board.update.remote(run_id, done, matches)
        if done == matches:  # the board has every report of the run before its outcome is ready
            ray.get(sent)

    return execute_job(job, report, interval)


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
    ) -> None:
        self.address = address
        self.progress_interval = progress_interval
        self.workers = None if workers is None else _check_workers(workers)
        self.threads = torch_threads()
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

    def describe(self) -> str:
        where = "a local instance" if self.address is None else f"the cluster at {self.resolved}"
        return f"ray on {where}, {self.threads} torch threads per task"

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
        finished = False
        try:
            # One board per driver (a job's namespace is its own), kept for its later sweeps.
            board: Any = (
                ray.remote(num_cpus=0)(_ProgressBoard)
                .options(name="practice_bench_progress", get_if_exists=True)
                .remote()
            )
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
                    in_flight[task.remote(job, board, self.threads, self.progress_interval)] = job
                ready, _ = ray.wait(list(in_flight), num_returns=1, timeout=POLL_S)
                drain(everything=bool(ready))
                for reference in ready:
                    job = in_flight.pop(reference)
                    try:
                        yield ray.get(reference)
                    except ray.exceptions.RayError as error:  # the worker died, or Ray failed
                        yield Outcome.failure(job, f"{type(error).__name__}: {error}")
            finished = True
        finally:
            if not finished:  # interrupted: a cluster would go on running the tasks otherwise
                for reference in in_flight:
                    ray.cancel(reference, force=True)
            if owns:
                ray.shutdown()


def make_backend(name: str, workers: int | None, address: str | None) -> LocalBackend | RayBackend:
    """The backend ``practice-bench run --backend NAME`` asks for, with clear errors."""
    if name == "local":
        if address is not None:
            raise BackendError("--address is for --backend ray; the local backend has none")
        return LocalBackend(workers if workers is not None else (os.cpu_count() or 1))
    if name == "ray":
        return RayBackend(address, workers)
    raise BackendError(f"unknown backend {name!r}; known backends: local, ray")
