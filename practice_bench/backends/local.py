"""The local backend: every run in a fresh process of its own, ``workers`` at a time.

Each of the ``workers`` slots is a zygote (backends/zygote.py): a process that has imported the
libraries and the training code once and forks one fresh process per run, so a run starts in a
few milliseconds and nothing one run does (a patched class, a global, a leaked thread) reaches
another. A slot runs in a sandbox where one is given (backends/sandbox.py). Every run process
dies with the driver, runs under the time and memory limits of backends/limits.py and reports
its progress and outcome through its slot; a run that dies without an outcome (killed, out of
memory, a crash in native code) fails alone, and a slot that dies is replaced.
"""

from __future__ import annotations

import contextlib
import os
import selectors
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

from practice_bench.threads import worker_environment

from . import protocol
from .errors import WORKERS_PER_CORE, check_workers, threads_or_error
from .jobs import PROGRESS_INTERVAL_S, Job, Outcome, ProgressFn, execute_job
from .limits import RunLimits
from .messages import check_outcome, check_progress, clean_text, outcome_limit
from .sandbox import Sandbox


def protocol_text(data: bytes) -> str:
    """The end of what a slot wrote to stderr, as one clean line."""
    return clean_text(data.decode(errors="replace").strip()[-500:], 500, newlines=False)


TaskFn = Callable[[Job, ProgressFn, float], Outcome]  # execute_job, or a stand-in in tests
GRACE_S = 60.0  # past a run's time limit, a slot that says nothing is presumed stuck
MAX_FAILED_STARTS = 3  # slots dying before any run ends before the sweep gives up on them
STDERR_KEPT = 8192  # bytes of a sandboxed slot's stderr kept, to say why it died


@dataclass
class _Slot:
    process: subprocess.Popen[bytes]
    scratch: str | None  # the host folder an unsandboxed slot's runs write in
    relay: protocol.Relay
    ready: bool = False
    job: Job | None = None
    started: float = 0.0
    stderr: bytes = b""  # the last STDERR_KEPT bytes a sandboxed slot wrote there
    ended: bool = False  # ended by the driver (it broke the protocol): replaced, not a failure


class LocalBackend:
    """``workers`` runs at a time on this machine, each in a fresh process (module docstring).

    Args:
        workers: runs at once, >= 1, at most four per core.
        task: what a run's process runs (tests swap in module-level stand-ins that crash).
        progress_interval: seconds between a run's progress reports.
        limits: each run's time and memory limits.
        sandbox: where each slot runs (backends/sandbox.find_sandbox()), or None: unsandboxed.
        reuse_process: perf only: each slot runs its runs in its own process, one after another,
            without limits or isolation (backends/zygote.py), to measure what a fresh process
            per run costs.
        keep_slots: slots that end an ``execute`` idle and whole serve the next one (a Ray
            worker keeps one for all its runs: backends/ray_cluster.py); :meth:`close` ends them.
            Each run still has a fresh process of its own.
    """

    name = "local"

    def __init__(
        self,
        workers: int,
        task: TaskFn = execute_job,
        progress_interval: float = PROGRESS_INTERVAL_S,
        limits: RunLimits | None = None,
        sandbox: Sandbox | None = None,
        reuse_process: bool = False,
        keep_slots: bool = False,
    ) -> None:
        # More runs at once than a few per core only make each slower (and cost memory).
        self.workers = check_workers(workers, WORKERS_PER_CORE * (os.cpu_count() or 1))
        self.threads = threads_or_error()
        self.task = protocol.task_path(task)
        self.progress_interval = progress_interval
        self.limits = limits or RunLimits()
        self.sandbox = sandbox
        self.reuse_process = reuse_process
        self.keep_slots = keep_slots
        self.starts_failed = 0  # slots that died before a run ended in them, in a row
        self._started: list[_Slot] = []  # slots started by prepare(), for the next execute()

    def describe(self, per_run: bool = False) -> str:
        where = "sandboxed" if self.sandbox is not None else "a process per run"
        if self.reuse_process:
            where = "runs reusing their slot's process (perf only)"
        limits = f" (limits {self.limits.timeout_s:g} s, {self.limits.memory_gib:g} GiB)"
        return f"local, {self.workers} workers x {self.threads} torch threads, {where}" + (
            "" if per_run else limits
        )

    def prepare(self) -> None:
        """Start the worker slots now (each imports the libraries, seconds), so that the caller
        can do other work meanwhile (scoring inspects the method); ``execute`` takes them.
        Idempotent; :meth:`close` ends slots that no ``execute`` took."""
        if not self._started:
            self._started = [self._start_slot() for _ in range(self.workers)]

    def close(self) -> None:
        """End the slots prepare() started that no execute() took."""
        started, self._started = self._started, []
        for slot in started:
            self._stop(slot)

    def _take_slots(self, count: int) -> list[_Slot]:
        started, self._started = self._started[:count], self._started[count:]
        self.close()
        return started + [self._start_slot() for _ in range(count - len(started))]

    def _start_slot(self) -> _Slot:
        variables = {
            **worker_environment(self.threads),
            protocol.REUSE_VARIABLE: "1" if self.reuse_process else "0",
        }
        command = [sys.executable, "-m", "practice_bench.backends.zygote"]
        scratch = None
        if self.sandbox is not None:
            # The sandbox passes only these (and a few harmless ones): no secrets in variables.
            command = [*self.sandbox.command(variables), *command]
            environment, stderr = None, subprocess.PIPE
        else:
            scratch = tempfile.mkdtemp(prefix="practice_bench_scratch_")
            environment = {
                **os.environ,
                **variables,
                protocol.SCRATCH_VARIABLE: scratch,
                "TMPDIR": scratch,
            }
            stderr = None  # an honest sweep's warnings go to the terminal
        process = subprocess.Popen(
            command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=stderr, env=environment
        )
        assert process.stdout is not None
        os.set_blocking(process.stdout.fileno(), False)
        if process.stderr is not None:
            os.set_blocking(process.stderr.fileno(), False)
        return _Slot(process, scratch, protocol.Relay(process.stdout.fileno()))

    def _watch(self, selector: selectors.BaseSelector, slot: _Slot) -> None:
        assert slot.process.stdout is not None
        selector.register(slot.process.stdout, selectors.EVENT_READ, slot)
        if slot.process.stderr is not None:
            selector.register(slot.process.stderr, selectors.EVENT_READ, slot)

    def _forget(self, selector: selectors.BaseSelector, slot: _Slot) -> None:
        for stream in (slot.process.stdout, slot.process.stderr):
            if stream is not None:
                with contextlib.suppress(KeyError, ValueError):
                    selector.unregister(stream)

    def execute(self, jobs: Sequence[Job], on_progress: ProgressFn) -> Iterator[Outcome]:
        waiting = list(jobs)
        slots = self._take_slots(min(self.workers, len(waiting)))
        selector = selectors.DefaultSelector()
        for slot in slots:
            self._watch(selector, slot)
        try:
            while waiting or any(slot.job is not None for slot in slots):
                for slot in slots:
                    if slot.ready and slot.job is None and waiting:
                        self._give(slot, waiting.pop(0))
                for key, _ in selector.select(timeout=0.2):
                    slot = key.data
                    if key.fileobj is slot.process.stderr:
                        self._keep_stderr(slot)
                        continue
                    if slot not in slots:
                        continue
                    yield from self._receive(slot, on_progress)
                    if slot.process.poll() is not None and slot.job is None and not slot.ready:
                        self._forget(selector, slot)  # a slot gone between runs
                        self.starts_failed += 0 if slot.ended else 1
                        if self.starts_failed > MAX_FAILED_STARTS:
                            said = protocol_text(slot.stderr)
                            for job in waiting:
                                yield Outcome.failure(
                                    job,
                                    "WorkerDied: worker slots die as they start"
                                    + (f" ({said})" if said else " (see above)"),
                                )
                            waiting = []
                            slots.remove(slot)
                            self._stop(slot)
                            continue
                        self._watch(selector, self._replace(slot, slots))
                now = time.monotonic()
                for slot in slots:
                    if slot.job is None:
                        continue
                    limits = slot.job.limits or self.limits
                    if now - slot.started > limits.timeout_s + GRACE_S:
                        job = slot.job
                        slot.process.kill()  # stuck: its own time limit did not end the run
                        slot.process.wait()
                        slot.job, slot.ready = None, False
                        yield Outcome.failure(job, f"Timeout: {limits.timeout_message()}")
        finally:  # done, or interrupted (Ctrl-C, SIGTERM): no slot outlives the sweep
            for slot in slots:
                if self.keep_slots and self._idle(slot):
                    self._started.append(slot)
                else:
                    self._stop(slot)
            selector.close()

    @staticmethod
    def _idle(slot: _Slot) -> bool:
        """Whether a slot can serve another run: alive, ready and running none."""
        return slot.ready and slot.job is None and not slot.ended and slot.process.poll() is None

    def _keep_stderr(self, slot: _Slot) -> None:
        assert slot.process.stderr is not None
        with contextlib.suppress(BlockingIOError, OSError):
            chunk = os.read(slot.process.stderr.fileno(), 1 << 16)
            slot.stderr = (slot.stderr + chunk)[-STDERR_KEPT:]

    def _give(self, slot: _Slot, job: Job) -> None:
        assert slot.process.stdin is not None
        limit = outcome_limit(job)
        message = {
            "kind": "run",
            "job": job.to_dict(),
            "task": self.task,
            "interval": self.progress_interval,
            "limits": (job.limits or self.limits).to_dict(),
            "limit": limit,
        }
        slot.relay.limit = limit + protocol.CONTROL_LIMIT
        with contextlib.suppress(BrokenPipeError, OSError):  # a slot gone: its EOF fails the run
            protocol.send(slot.process.stdin, message)
        slot.job, slot.started = job, time.monotonic()

    def _receive(self, slot: _Slot, on_progress: ProgressFn) -> Iterator[Outcome]:
        """Handle what a slot sent; the run's outcome when it is among it (or the slot died, or
        broke the protocol: then it is ended, and replaced by the caller)."""
        try:
            messages, ended = slot.relay.messages()
        except protocol.ProtocolError as error:
            yield from self._violation(slot, str(error))
            return
        except OSError:
            messages, ended = [], True
        for message in messages:
            try:
                outcome = self._handle(slot, message, on_progress)
            except protocol.ProtocolError as error:
                yield from self._violation(slot, str(error))
                return
            if outcome is not None:
                yield outcome
        if ended:
            slot.process.wait()
            job, slot.job, slot.ready = slot.job, None, False
            if job is not None:
                yield Outcome.failure(
                    job,
                    f"WorkerDied: the worker slot running it died (exit code "
                    f"{slot.process.returncode}): killed, out of memory, or a crash in native code",
                )

    def _handle(
        self, slot: _Slot, message: dict[str, object], on_progress: ProgressFn
    ) -> Outcome | None:
        kind = message["kind"]
        if kind == "ready" and slot.job is None and not slot.ready:
            slot.ready = True
            return None
        job = slot.job
        if job is None:
            raise protocol.ProtocolError(f"a {str(kind)[:40]!r} message with no run given")
        if kind == "progress":
            done, matches = check_progress(message, job)
            on_progress(job.run_id, done, matches)
            return None
        if kind == "outcome":
            slot.job, self.starts_failed = None, 0
            slot.relay.limit = protocol.CONTROL_LIMIT
            try:
                return check_outcome(message.get("outcome"), job, message.get("peak_rss_mb"))
            except protocol.ProtocolError as error:
                # The run's own outcome, framed by its slot as every message: the run broke the
                # protocol, the slot did not (its stream is whole), so it serves the next run.
                return Outcome.failure(job, f"ProtocolViolation: {error}")
        raise protocol.ProtocolError(f"a message of kind {str(kind)[:40]!r}")

    def _violation(self, slot: _Slot, what: str) -> Iterator[Outcome]:
        """A slot that broke the protocol is believed no more: ended, its run failed."""
        job, slot.job, slot.ready, slot.ended = slot.job, None, False, True
        slot.process.kill()
        slot.process.wait()
        if job is not None:
            yield Outcome.failure(job, f"ProtocolViolation: {what}")

    def _replace(self, slot: _Slot, slots: list[_Slot]) -> _Slot:
        self._stop(slot)
        replacement = self._start_slot()
        slots[slots.index(slot)] = replacement
        return replacement

    def _stop(self, slot: _Slot) -> None:
        """End a slot (its SIGTERM handler ends the run it is running) and its scratch folder."""
        if slot.process.poll() is None:
            slot.process.terminate()
            try:
                slot.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                slot.process.kill()
                slot.process.wait()
        for stream in (slot.process.stdin, slot.process.stdout, slot.process.stderr):
            if stream is not None:
                stream.close()
        if slot.scratch is not None:
            shutil.rmtree(slot.scratch, ignore_errors=True)
