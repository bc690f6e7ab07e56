"""Helpers of the tests that watch processes: those below a pid, whether one is still alive, and
which of a snapshot still run (a start time tells a process from a later one with its pid)."""

from __future__ import annotations

from pathlib import Path


def descendants(pid: int) -> set[int]:
    """Every process below ``pid`` (from /proc's parent links)."""
    parents: dict[int, int] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        parents[int(stat.parent.name)] = int(fields[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {child for child, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def started(pid: int) -> tuple[str, int] | None:
    """A process's state letter and start time (which tells it from a later one with its pid)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = stat[stat.rindex(")") + 2 :].split()
    return fields[0], int(fields[19])


def living(snapshot: dict[int, int]) -> dict[int, str]:
    """The command lines of the processes in ``snapshot`` (pid: start time) still running; a
    zombie has ended."""
    found = {}
    for pid, start in snapshot.items():
        now = started(pid)
        if now is not None and now[1] == start and now[0] not in "ZX":
            command = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ")
            found[pid] = command.decode(errors="replace")[:200]
    return found
