"""A worker slot of the local backend: a process that forks one fresh process per run.

``python -m practice_bench.backends.zygote`` (inside a sandbox, or not) imports the libraries and
the training code once, says it is ready, then serves the driver over its stdin and stdout, one
run at a time: for each job it forks a child, which sets up its limits (backends/limits.py) and
runs the job, sending its progress and outcome through a pipe of its own; the zygote relays whole
messages only, so a child killed mid-message never garbles the stream. The zygote enforces the
run's time limit, kills the child's process group when the run ends (a process the method forked
goes with it), wipes its scratch folder, and reports how the run ended and its peak memory.

Messages are length-prefixed pickles (backends/protocol.py):

* driver -> zygote: ``("run", job, task, interval, limits)``, ``("stop",)``;
* zygote -> driver: ``("ready",)``, ``("progress", run_id, done, matches)``, ``("outcome",
  outcome, peak_rss_mb)``.

For the perf benchmark only (practice_bench/perf/harness.py, ``fresh_process``), a slot started
with ``PRACTICE_BENCH_REUSE_PROCESS=1`` runs each job in its own process instead, one after
another, as workers did before a process per run: no fork, no limits, state carried from run to
run; what a fresh process per run costs is the difference.

Linux sends the zygote SIGTERM when the driver dies; it then kills the running child's group and
exits, so a driver killed with SIGKILL leaves nothing running.
"""

from __future__ import annotations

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
    REUSE_VARIABLE,
    SCRATCH_VARIABLE,
    Relay,
    receive,
    send,
)

POLL_S = 0.05  # how often the zygote looks at a running child


def _load_task(path: str) -> Any:
    module, name = path.split(":")
    return getattr(importlib.import_module(module), name)


def _child(job: Any, task: str, interval: float, limits: Any, writer: int) -> None:
    """The run's process: limits, then the job; progress and outcome go to ``writer``."""
    from practice_bench.backends.jobs import Outcome
    from practice_bench.backends.limits import enter_run_process

    enter_run_process(limits, own_group=True)
    stream = os.fdopen(writer, "wb")

    def report(run_id: str, done: int, matches: int) -> None:
        send(stream, ("progress", run_id, done, matches))

    try:
        outcome = _load_task(task)(job, report, interval)
    except BaseException as error:  # a stand-in task that raises (execute_job never does)
        outcome = Outcome.failure(job, f"{type(error).__name__}: {error}")
    send(stream, ("outcome", limits.name_memory_error(outcome)))
    stream.close()


def _end_group(pid: int) -> None:
    from practice_bench.backends.limits import end_group

    end_group(pid)


def _run(
    job: Any, task: str, interval: float, limits: Any, streams: tuple[BinaryIO, BinaryIO]
) -> None:
    """One run: fork the child, relay its messages, end it, report how it ended."""
    from practice_bench.backends.jobs import Outcome

    out = streams[1]
    reader, writer = os.pipe()
    pid = os.fork()
    if pid == 0:  # the run's process: the driver's stream is not its to touch
        os.close(reader)
        for stream in streams:
            os.close(stream.fileno())
        try:
            _child(job, task, interval, limits, writer)
        finally:
            os._exit(0)
    os.close(writer)
    os.set_blocking(reader, False)
    global _running
    _running = pid
    relay, started, outcome, ended = Relay(reader), time.monotonic(), None, False
    while not ended and outcome is None:
        select.select([reader], [], [], POLL_S)
        messages, ended = relay.messages()
        for message in messages:
            if message[0] == "outcome":
                outcome = message[1]
            else:
                send(out, message)
        if outcome is None and time.monotonic() - started > limits.timeout_s:
            outcome = Outcome.failure(job, f"Timeout: {limits.timeout_message()}")
            break
    _end_group(pid)
    _, status, usage = os.wait4(pid, 0)
    _running = None
    os.close(reader)
    if outcome is None:
        code = os.waitstatus_to_exitcode(status)
        how = f"signal {-code}" if code < 0 else f"exit code {code}"
        outcome = Outcome.failure(
            job,
            f"WorkerDied: the run's process died ({how}) without an outcome: killed, out of "
            "memory, or a crash in native code",
        )
    _wipe_scratch()
    send(out, ("outcome", outcome, round(usage.ru_maxrss / 1024, 1)))


def _run_in_place(job: Any, task: str, interval: float, out: BinaryIO) -> None:
    """Perf only: the run in this process, as a reused worker ran it (module docstring)."""
    import resource

    from practice_bench.backends.jobs import Outcome

    def report(run_id: str, done: int, matches: int) -> None:
        send(out, ("progress", run_id, done, matches))

    try:
        outcome = _load_task(task)(job, report, interval)
    except Exception as error:  # a stand-in task that raises (execute_job never does)
        outcome = Outcome.failure(job, f"{type(error).__name__}: {error}")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    send(out, ("outcome", outcome, round(peak / 1024, 1)))


def _warm_up() -> None:
    """Do once here what every run's process would otherwise do first: import the games, the
    learners and the built-in methods, read the machine's facts, and take torch's first forward,
    backward, optimiser and forward-mode steps (its lazy set-up), so that the forked runs start
    from it. The first torch.optim optimiser a process makes imports torch._dynamo (some 800
    modules, about a second): without it here, every run of a method with an optimiser of its own
    paid that."""
    import torch

    import practice_bench.agents.methods
    import practice_bench.agents.registry  # noqa: F401  (the learners)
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
    that the next run starts from nothing a run left there."""
    folder = os.environ.get(SCRATCH_VARIABLE)
    if not folder:
        return
    for leftover in Path(folder).iterdir():
        if leftover.is_dir() and not leftover.is_symlink():
            shutil.rmtree(leftover, ignore_errors=True)
        else:
            leftover.unlink(missing_ok=True)


_running: int | None = None  # the child running now, for the SIGTERM handler


def _stop(signum: int, frame: object) -> None:
    if _running is not None:
        _end_group(_running)
    os._exit(0)


def main() -> None:
    from practice_bench.backends.limits import die_with_parent

    signal.signal(signal.SIGTERM, _stop)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the driver stops its runs itself
    die_with_parent(signal.SIGTERM)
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
    send(out, ("ready",))
    reuse = os.environ.get(REUSE_VARIABLE) == "1"
    while True:
        try:
            message = receive(source)
        except EOFError:  # the driver is gone
            return
        if message[0] == "stop":
            return
        _, job, task, interval, limits = message
        if reuse:
            _run_in_place(job, task, interval, out)
        else:
            _run(job, task, interval, limits, (source, out))


if __name__ == "__main__":
    main()
