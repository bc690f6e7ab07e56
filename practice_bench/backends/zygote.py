"""A worker slot of the local backend: a process that forks one fresh process per run.

``python -m practice_bench.backends.zygote`` (inside a sandbox, or not) imports the libraries and
the training code once, says it is ready, then serves the driver over its stdin and stdout, one
run at a time: for each job it forks the run's process, which sets up its limits and runs the
job, sending its progress and outcome through a pipe of its own; the zygote relays whole
messages only (protocol.py: JSON of bounded size), so a run killed mid-message never garbles
the stream, and a run that sends what is not a message fails as a protocol violation. The zygote
enforces the run's time limit, ends every process the run started when it ends, and reports how
the run ended and its peak memory.

In a sandboxed slot (``PRACTICE_BENCH_ISOLATE_RUNS=1``, backends/sandbox.py) each run is set
apart further (backends/isolation.py): the zygote forks a helper that enters a user, PID, mount
and IPC namespace of the run's own, and the helper's child, process 1 there, seals itself (a
private /tmp and /dev/shm of bounded size, no capabilities, no further namespaces, resource
limits) before it runs the job. When that process ends, the kernel ends every process of the
run. The zygote also watches the run's processes together (their memory and CPU time) and ends
the run past its limits. The zygote and the helper are closed to the run (not dumpable).

Messages (backends/protocol.py; the driver checks what it reads, backends/messages.py):

* driver -> zygote: ``{"kind": "run", "job", "task", "interval", "limits", "limit"}``,
  ``{"kind": "stop"}``;
* zygote -> driver: ``{"kind": "ready"}``, ``{"kind": "progress", "done"}``, ``{"kind":
  "outcome", "outcome", "peak_rss_mb"}``.

For the perf benchmark only (practice_bench/perf/harness.py, ``fresh_process``), a slot started
with ``PRACTICE_BENCH_REUSE_PROCESS=1`` runs each job in its own process instead, one after
another, as workers did before a process per run: no fork, no limits, state carried from run to
run; what a fresh process per run costs is the difference.

Linux sends the zygote SIGTERM when the driver dies; it then kills the running run and exits, so
a driver killed with SIGKILL leaves nothing running.
"""

from __future__ import annotations

import contextlib
import gc
import importlib
import os
import select
import shutil
import signal
import time
from pathlib import Path
from typing import Any, BinaryIO

from practice_bench.backends.protocol import (
    ISOLATE_VARIABLE,
    REUSE_VARIABLE,
    SCRATCH_VARIABLE,
    ProtocolError,
    Relay,
    receive,
    send,
)

POLL_S = 0.05  # how often the zygote looks at a running run
WATCH_S = 0.25  # how often it adds up the run's memory and CPU time (sandboxed runs)


def _load_task(path: str) -> Any:
    module, name = path.split(":")
    return getattr(importlib.import_module(module), name)


def _outcome_message(outcome: Any, peak: float | None = None) -> dict[str, Any]:
    from practice_bench.backends.messages import outcome_body

    message: dict[str, Any] = {"kind": "outcome", "outcome": outcome_body(outcome)}
    if peak is not None:
        message["peak_rss_mb"] = peak
    return message


def _child(job: Any, task: str, interval: float, limits: Any, writer: int, isolated: bool) -> None:
    """The run's process: limits, then the job; progress and outcome go to ``writer``."""
    from practice_bench.backends.jobs import Outcome
    from practice_bench.backends.limits import enter_run_process

    enter_run_process(limits, own_group=not isolated)
    stream = os.fdopen(writer, "wb")

    def report(run_id: str, done: int, matches: int) -> None:
        send(stream, {"kind": "progress", "done": done})

    try:
        outcome = _load_task(task)(job, report, interval)
    except BaseException as error:  # a stand-in task that raises (execute_job never does)
        outcome = Outcome.failure(job, f"{type(error).__name__}: {error}")
    send(stream, _outcome_message(limits.name_memory_error(outcome)))
    stream.close()


def _say_failure(writer: int, job: Any, error: str) -> None:
    """A run's failure, from the zygote's own side of the pipe (best effort: it may be closed)."""
    from practice_bench.backends.jobs import Outcome

    with contextlib.suppress(OSError), os.fdopen(writer, "wb", closefd=False) as stream:
        send(stream, _outcome_message(Outcome.failure(job, error)))


def _end(pid: int, isolated: bool) -> None:
    """End a run: its process group, or (isolated) its PID namespace's first process."""
    from practice_bench.backends.limits import end_group

    if isolated:
        if pid > 0:  # never kill(-1): the helper may have failed before the run's process began
            with contextlib.suppress(ProcessLookupError):  # gone already
                os.kill(pid, signal.SIGKILL)
    else:
        end_group(pid)


def _start_isolated(
    job: Any, task: str, interval: float, limits: Any, writer: int
) -> tuple[int, int]:
    """Fork the helper and, through it, the run's process (module docstring); (helper, run)."""
    from practice_bench.backends import isolation

    control_reader, control_writer = os.pipe()
    helper = os.fork()
    if helper == 0:
        code = 1
        try:
            os.close(control_reader)
            isolation.enter_run_namespaces()
            run = os.fork()
            if run == 0:
                os.close(control_writer)
                try:
                    isolation.seal_run(limits.isolation())
                    isolation.close_other_descriptors((writer,))
                except OSError as error:  # not contained: the run does not start
                    _say_failure(writer, job, f"IsolationError: {error}")
                    os._exit(1)
                _child(job, task, interval, limits, writer, True)
                os._exit(0)
            os.write(control_writer, str(run).encode())
            os.close(control_writer)
            os.close(writer)
            isolation.close_other_descriptors(())
            _, status = os.waitpid(run, 0)
            code = os.waitstatus_to_exitcode(status)
            code = 128 - code if code < 0 else code  # a signal as a shell says it
        except OSError as error:  # the namespaces could not be made: the run does not start
            _say_failure(writer, job, f"IsolationError: {error}")
        finally:
            os._exit(code)
    os.close(control_writer)
    with os.fdopen(control_reader, "rb") as control:
        said = control.read(32)
    return helper, int(said) if said.strip().isdigit() else -1


def _run(
    job: Any,
    task: str,
    interval: float,
    limits: Any,
    limit: int,
    streams: tuple[BinaryIO, BinaryIO],
    isolated: bool,
) -> None:
    """One run: fork it, relay its messages, end it, report how it ended."""
    from practice_bench.backends.jobs import Outcome

    out = streams[1]
    reader, writer = os.pipe()
    run_pid = -1
    if isolated:
        pid, run_pid = _start_isolated(job, task, interval, limits, writer)
    else:
        pid = os.fork()
        if pid == 0:  # the run's process: the driver's stream is not its to touch
            os.close(reader)
            for stream in streams:
                os.close(stream.fileno())
            try:
                _child(job, task, interval, limits, writer, False)
            finally:
                os._exit(0)
        run_pid = pid
    os.close(writer)
    os.set_blocking(reader, False)
    global _running
    _running = (run_pid, isolated)
    relay = Relay(reader, limit)
    started, watched = time.monotonic(), 0.0
    monitor = _monitor() if isolated else None
    # The run's own outcome message (relayed as it is: the driver checks it), or the zygote's
    # failure where the run broke the protocol or a limit.
    said: dict[str, Any] | None = None
    failure = None
    ended = False
    while not ended and said is None and failure is None:
        select.select([reader], [], [], POLL_S)
        try:
            messages, ended = relay.messages()
        except ProtocolError as error:
            failure = Outcome.failure(job, f"ProtocolViolation: {error}")
            break
        for message in messages:
            if message["kind"] == "outcome":
                said = message
                break
            if message["kind"] != "progress":
                failure = Outcome.failure(job, "ProtocolViolation: a message of an unknown kind")
                break
            send(out, {"kind": "progress", "done": message.get("done")})
        now = time.monotonic()
        if said is None and failure is None:
            if now - started > limits.timeout_s:
                failure = Outcome.failure(job, f"Timeout: {limits.timeout_message()}")
            elif monitor is not None and now - watched > WATCH_S:
                watched = now
                failure = _over_limits(job, monitor, limits)
    _end(run_pid, isolated)
    _, status, usage = os.wait4(pid, 0)
    _running = None
    os.close(reader)
    peak = round(usage.ru_maxrss / 1024, 1)
    if said is not None:
        send(out, {**said, "peak_rss_mb": peak})
    else:
        if failure is None:
            failure = Outcome.failure(job, _died(os.waitstatus_to_exitcode(status), isolated))
        send(out, _outcome_message(failure, peak))
    if not isolated:
        _wipe_scratch()


def _monitor() -> Any:
    from practice_bench.backends.isolation import RunMonitor

    return RunMonitor()


def _over_limits(job: Any, monitor: Any, limits: Any) -> Any:
    """A failure where the run's processes together are past its memory or CPU limit."""
    from practice_bench.backends.jobs import Outcome

    resident, cpu = monitor.usage()
    if resident > limits.memory_gib * 1024**3:
        return Outcome.failure(job, f"MemoryError: {limits.memory_message()} by its processes")
    if cpu > limits.timeout_s:
        return Outcome.failure(job, f"Timeout: {limits.cpu_message()}")
    return None


def _died(code: int, isolated: bool) -> str:
    """Why a run whose process ended without an outcome failed, from its exit code."""
    if isolated and code > 128:  # the helper says the signal that ended the run as 128 + n
        code = -(code - 128)
    if code == -signal.SIGXCPU:
        return "Timeout: its CPU time limit (its threads together) was reached"
    how = f"signal {-code}" if code < 0 else f"exit code {code}"
    return (
        f"WorkerDied: the run's process died ({how}) without an outcome: killed, out of "
        "memory, or a crash in native code"
    )


def _run_in_place(job: Any, task: str, interval: float, out: BinaryIO) -> None:
    """Perf only: the run in this process, as a reused worker ran it (module docstring)."""
    import resource

    from practice_bench.backends.jobs import Outcome

    def report(run_id: str, done: int, matches: int) -> None:
        send(out, {"kind": "progress", "done": done})

    try:
        outcome = _load_task(task)(job, report, interval)
    except Exception as error:  # a stand-in task that raises (execute_job never does)
        outcome = Outcome.failure(job, f"{type(error).__name__}: {error}")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    send(out, _outcome_message(outcome, round(peak / 1024, 1)))


def _warm_up() -> None:
    """Do once here what every run's process would otherwise do first: import the games, the
    learners and the built-in methods, read the machine's facts, and take torch's first forward,
    backward, optimiser and forward-mode steps (its lazy set-up), so that the forked runs start
    from it. The first torch.optim optimiser a process makes imports torch._dynamo (some 800
    modules, about a second): without it here, every run of a method with an optimiser of its own
    paid that."""
    import torch

    import practice_bench.agents.learners
    import practice_bench.agents.methods
    import practice_bench.backends.messages  # noqa: F401  (the learners; how outcomes travel)
    from practice_bench.backends.jobs import machine_facts
    from practice_bench.games.registry import GAMES

    for spec in GAMES.values():
        spec.load()
    machine_facts()
    layer = torch.nn.Linear(4, 2)
    for optimiser in (torch.optim.Adam, torch.optim.RMSprop, torch.optim.SGD):
        step = optimiser(layer.parameters(), lr=1e-3)
        layer(torch.zeros(3, 4)).sum().backward()
        step.step()
        step.zero_grad()
    with torch.autograd.forward_ad.dual_level():  # the meta-gradients' forward mode
        dual = torch.autograd.forward_ad.make_dual(torch.zeros(3, 4), torch.ones(3, 4))
        torch.autograd.forward_ad.unpack_dual(torch.tanh(layer(dual)))


def _wipe_scratch() -> None:
    """Empty the slot's own scratch folder (PRACTICE_BENCH_SCRATCH, where TMPDIR points), so
    that the next run starts from nothing a run left there (sandboxed runs have their own)."""
    folder = os.environ.get(SCRATCH_VARIABLE)
    if not folder:
        return
    for leftover in Path(folder).iterdir():
        if leftover.is_dir() and not leftover.is_symlink():
            shutil.rmtree(leftover, ignore_errors=True)
        else:
            leftover.unlink(missing_ok=True)


_running: tuple[int, bool] | None = None  # the run running now, for the SIGTERM handler


def _remove_scratch() -> None:
    """Remove the slot's scratch folder as the slot ends: the driver does too when it stops the
    slot, but a driver that dies (a Ray worker killed, kill -9) leaves that to the slot."""
    folder = os.environ.get(SCRATCH_VARIABLE)
    if folder:
        shutil.rmtree(folder, ignore_errors=True)


def _stop(signum: int, frame: object) -> None:
    if _running is not None:
        _end(*_running)
    _remove_scratch()
    os._exit(0)


def main() -> None:
    from practice_bench.backends.jobs import Job
    from practice_bench.backends.limits import RunLimits, die_with_parent

    signal.signal(signal.SIGTERM, _stop)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the driver stops its runs itself
    die_with_parent(signal.SIGTERM)
    isolated = os.environ.get(ISOLATE_VARIABLE) == "1"
    if isolated:
        from practice_bench.backends.isolation import not_dumpable

        not_dumpable()
    # The protocol moves to descriptors of its own; 0 and 1 become /dev/null and stderr, so that
    # nothing the run's code prints or reads reaches the driver's stream.
    source = os.fdopen(os.dup(0), "rb")
    out = os.fdopen(os.dup(1), "wb")
    os.dup2(os.open(os.devnull, os.O_RDONLY), 0)
    os.dup2(2, 1)
    try:  # an error in the project's code fails each run with its message, not the slot
        import practice_bench.backends.jobs
        import practice_bench.training  # noqa: F401

        _warm_up()
    except Exception:  # pragma: no cover - reported by the runs themselves
        pass
    # Objects alive now are never collected, so a child's garbage collector does not write to
    # (and so copy) the pages it shares with this process.
    gc.freeze()
    send(out, {"kind": "ready"})
    reuse = os.environ.get(REUSE_VARIABLE) == "1"
    while True:
        try:
            message = receive(source, 1 << 30)
        except EOFError:  # the driver is gone
            _remove_scratch()
            return
        if message["kind"] == "stop":
            _remove_scratch()
            return
        job = Job.from_dict(message["job"])
        limits = RunLimits(**message["limits"])
        if reuse:
            _run_in_place(job, message["task"], message["interval"], out)
        else:
            streams = (source, out)
            _run(
                job,
                message["task"],
                message["interval"],
                limits,
                message["limit"],
                streams,
                isolated,
            )


if __name__ == "__main__":
    main()
