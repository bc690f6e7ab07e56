"""The local backend: a pool of worker processes on this machine, one run at a time each.

Local workers fork from a server process that has imported torch and the libraries once; each
worker's initializer sets the thread variables (practice_bench.threads), and ``training.run``
applies them to torch. This module does not import torch itself.
"""

from __future__ import annotations

import multiprocessing
import os
import queue
import signal
from collections.abc import Callable, Generator, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from practice_bench.threads import worker_environment

from .errors import POLL_S, check_workers, threads_or_error
from .jobs import PROGRESS_INTERVAL_S, Job, Outcome, ProgressFn, execute_job

TaskFn = Callable[[Job, ProgressFn, float], Outcome]  # execute_job, or a stand-in in tests
PRELOADED = ("torch", "numpy", "gymnasium", "pettingzoo", "pymunk")  # into the fork server
# Pool breaks with no run in flight (workers dying as they start) before the sweep gives up.
MAX_POOL_BREAKS = 3


_progress_queue: Any = None  # the worker's end of the driver's progress queue
_driver_pid = 0


def _init_local_worker(progress: Any, threads: int, driver_pid: int) -> None:
    global _progress_queue, _driver_pid
    os.environ.update(worker_environment(threads))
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
        self.workers = check_workers(workers)
        self.threads = threads_or_error()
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
