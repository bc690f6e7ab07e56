"""What every run's process gets: a time limit, a memory limit, and death with the driver.

A run's process is the run's alone (no state carried between runs). In it, before the run starts,
:func:`enter_run_process` makes the process die with its parent (Linux's parent-death signal, so
a driver killed with SIGKILL leaves nothing running), ignores Ctrl-C (the driver stops its runs
itself), caps its address space at the memory limit (a run past it fails with a MemoryError
inside, named as the limit) and, locally, gives it a process group of its own, which its worker
slot kills when the run ends (:func:`end_group`: a process a method forked goes with it). The
time limit is kept by the worker slot (backends/zygote.py) or the Ray driver: a run still going
after ``timeout`` seconds is ended.
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import math
import os
import signal
import sys
from dataclasses import dataclass
from typing import Annotated, Any

from annotated_types import Gt

from practice_bench.agents.settings import check_fields

GIB = 1024**3
PR_SET_PDEATHSIG = 1  # from <sys/prctl.h>
# Generous defaults: the paper suite's longest runs on a CPU take many hours, and its largest
# (pixels, a 12,000-frame replay buffer) about 1.4 GB.
DEFAULT_TIMEOUT_S, DEFAULT_MEMORY_GIB = 48 * 3600.0, 16.0


@dataclass(frozen=True)
class RunLimits:
    """Limits of one run's process: wall-clock seconds and address space in GiB."""

    timeout_s: Annotated[float, Gt(0)] = DEFAULT_TIMEOUT_S
    memory_gib: Annotated[float, Gt(0)] = DEFAULT_MEMORY_GIB

    def __post_init__(self) -> None:
        check_fields(self)

    def to_dict(self) -> dict[str, Any]:
        return {"timeout_s": self.timeout_s, "memory_gib": self.memory_gib}

    def timeout_message(self) -> str:
        return f"timeout after {self.timeout_s:g} s (the run's time limit)"

    def memory_message(self) -> str:
        return f"memory limit {self.memory_gib:g} GiB (the run's address space) exceeded"

    def cpu_message(self) -> str:
        return (
            f"CPU time over {self.timeout_s:g} s (the run's time limit, its threads and "
            "processes together)"
        )

    def isolation(self) -> Any:
        """The limits a sandboxed run's process seals itself with (backends/isolation.py): its
        address space, and its time limit as CPU seconds (threads a method starts count)."""
        from .isolation import Limits

        return Limits(int(self.memory_gib * GIB), max(1, math.ceil(self.timeout_s)))

    def name_memory_error(self, outcome: Any) -> Any:
        """``outcome`` (a jobs.Outcome), its error named as the memory limit where it is an
        allocation refused at the cap."""
        kind, _, message = (outcome.error or "").partition(": ")
        refused = MemoryError(message) if kind == "MemoryError" else RuntimeError(message)
        if outcome.records is not None or not is_memory_error(refused):
            return outcome
        return dataclasses.replace(
            outcome, error=f"MemoryError: {self.memory_message()}: {outcome.error}"
        )


def die_with_parent(signal_number: int = signal.SIGKILL) -> None:
    """Ask Linux to send this process ``signal_number`` (SIGKILL) when its parent dies (a no-op
    elsewhere)."""
    if not sys.platform.startswith("linux"):
        return
    parent = os.getppid()
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(PR_SET_PDEATHSIG, signal_number, 0, 0, 0)
    if os.getppid() != parent:  # the parent died before the request was made
        os._exit(1)


def enter_run_process(limits: RunLimits, own_group: bool = False) -> None:
    """Set up a fresh process for one run: death with its parent, no Ctrl-C, the memory cap;
    with ``own_group``, a process group of its own, so that whatever it starts ends with it
    (:func:`end_group`)."""
    import resource

    die_with_parent()
    if own_group:
        os.setpgid(0, 0)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not its worker slot's handler
    cap = int(limits.memory_gib * GIB)
    resource.setrlimit(resource.RLIMIT_AS, (cap, cap))


def end_group(pid: int) -> None:
    """SIGKILL the process group of a run's process ``pid``: the run and anything it started."""
    with contextlib.suppress(ProcessLookupError, PermissionError):  # already gone
        os.killpg(pid, signal.SIGKILL)


def is_memory_error(error: BaseException) -> bool:
    """Whether an error is an allocation refused at the memory cap (Python's or torch's)."""
    if isinstance(error, MemoryError):
        return True
    text = str(error)
    return isinstance(error, RuntimeError) and (
        "can't allocate memory" in text or "not enough memory" in text
    )
