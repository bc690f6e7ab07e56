"""One sweep at a time writes a results directory: an OS lock on ``DIR/.lock``.

The lock (``flock``) goes with the process that holds it, on any exit, kill -9 included; the file
names the holder (its PID and command) so that a second sweep can say who has it. This module is
light (no pandas, no torch) so that the command line checks the lock before it loads anything.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import sys
from collections.abc import Iterator
from pathlib import Path

LOCK_FILE = ".lock"


class ResultsError(ValueError):
    """A results directory that cannot be read as results (missing, empty or corrupted), or
    that is in use."""


def _refusal(out: Path, holder: str) -> ResultsError:
    return ResultsError(
        f"{out} is in use by another sweep ({holder}); wait for it to end, or use another --out"
    )


def lock_holder(out: Path) -> str | None:
    """Who holds ``out``'s lock now ("pid 42: practice-bench run ..."), or None when nobody."""
    path = Path(out) / LOCK_FILE
    if not path.is_file():
        return None
    with open(path) as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return handle.read().strip() or "another process"
        except OSError:  # a file system without locks: the sweep itself will say so
            return None
    return None


@contextlib.contextmanager
def results_lock(out: Path) -> Iterator[None]:
    """Hold ``out``'s lock for a sweep; a ResultsError naming the holder if another has it."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    handle = open(out / LOCK_FILE, "a+")  # noqa: SIM115 - held open for the sweep's lifetime
    try:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "another process"
            raise _refusal(out, holder) from None
        handle.seek(0)
        handle.truncate()
        handle.write(f"pid {os.getpid()}: {' '.join(sys.argv)[:300]}\n")
        handle.flush()
        yield
    finally:
        handle.close()  # releases the lock
