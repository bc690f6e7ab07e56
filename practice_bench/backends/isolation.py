"""Namespaces and limits of one run inside a sandboxed worker slot (Linux only).

A sandboxed slot (backends/sandbox.py) runs its zygote as an unprivileged user with no
capabilities. Each run's process is then set apart from the slot and from every other run:

1. :func:`enter_run_namespaces`, in a helper process the zygote forks: a user namespace of its
   own (mapping only the slot's user, so nothing else can be become), and new PID, mount and
   IPC namespaces; the helper's next child is process 1 of the new PID namespace, so when it
   ends, the kernel ends every process the run started (setsid or not).
2. :func:`seal_run`, in that child before any of the run's code: a private ``/tmp`` and
   ``/dev/shm`` of bounded size (tmpfs ``size=``), no further namespaces of any kind (the user
   namespace's own ucount limits set to 0, so no nested mount can be made writable), every
   capability dropped (bounding set, permitted, effective, inheritable, ambient; and no new
   privileges), and resource limits: address space, processes and threads (RLIMIT_NPROC
   counts those of this user namespace only), file size, open files, CPU seconds (so that
   threads a method starts are charged to it) and no core files.

:class:`RunMonitor` is the zygote's view of a run: the memory (resident) and CPU time of every
process in its PID namespace together, so that forked processes cannot each take a limit meant
for the run.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import resource
from dataclasses import dataclass
from pathlib import Path

CLONE_NEWNS, CLONE_NEWIPC = 0x00020000, 0x08000000
CLONE_NEWUSER, CLONE_NEWPID = 0x10000000, 0x20000000
MS_NOSUID, MS_NODEV, MS_BIND, MS_REC, MS_PRIVATE = 0x2, 0x4, 0x1000, 0x4000, 1 << 18
PR_SET_PDEATHSIG, PR_SET_DUMPABLE, PR_CAPBSET_DROP = 1, 4, 24
PR_SET_NO_NEW_PRIVS, PR_CAP_AMBIENT, PR_CAP_AMBIENT_CLEAR_ALL = 38, 47, 4
LINUX_CAPABILITY_VERSION_3 = 0x20080522

# What one run may hold, beside its address space (RunLimits.memory_gib).
TMP_BYTES = 256 * 1024**2  # its /tmp (TMPDIR and HOME), in memory
SHM_BYTES = 16 * 1024**2  # its /dev/shm
PROCESSES = 64  # processes and threads together
FILE_BYTES = 256 * 1024**2  # the largest file it may write
OPEN_FILES = 1024


class IsolationError(OSError):
    """A step of setting a run apart failed; the run cannot be contained, so it does not run."""


_libc = ctypes.CDLL(None, use_errno=True)


def _call(result: int, what: str) -> None:
    if result != 0:
        number = ctypes.get_errno()
        raise IsolationError(number, f"{what}: {os.strerror(number)}")


def not_dumpable(dumpable: bool = False) -> None:
    """Make this process's memory and /proc files closed to processes of the same user (the
    zygote's and the helper's, against the runs they start); ``dumpable`` opens them again."""
    _call(_libc.prctl(PR_SET_DUMPABLE, int(dumpable), 0, 0, 0), "prctl(PR_SET_DUMPABLE)")


def enter_run_namespaces() -> None:
    """Step 1 of the module docstring, in the helper process, which ends up not dumpable. It
    writes its own /proc files, so it is dumpable meanwhile: no run's process exists yet."""
    not_dumpable(dumpable=True)
    uid, gid = os.getuid(), os.getgid()
    _call(
        _libc.unshare(CLONE_NEWUSER | CLONE_NEWPID | CLONE_NEWNS | CLONE_NEWIPC),
        "unshare(user, pid, mount, ipc namespaces)",
    )
    Path("/proc/self/setgroups").write_text("deny")
    Path("/proc/self/uid_map").write_text(f"{uid} {uid} 1")
    Path("/proc/self/gid_map").write_text(f"{gid} {gid} 1")
    not_dumpable()


def _mount_tmpfs(target: str, size: int, mode: str) -> None:
    options = f"size={size},mode={mode},nr_inodes=65536".encode()
    _call(
        _libc.mount(b"tmpfs", target.encode(), b"tmpfs", MS_NOSUID | MS_NODEV, options),
        f"mount tmpfs on {target}",
    )


def fresh_tmpfs(folder: str, size: int, mode: str) -> None:
    """A new tmpfs on ``folder``, with the mounts that were inside it bound again inside it (a
    project cloned under /tmp: the slot's read-only binds of its code and environment); a bind
    keeps the flags of its source, read-only among them."""
    kept = [(path, os.open(path, os.O_PATH | os.O_DIRECTORY)) for path in mounts_below(folder)]
    _mount_tmpfs(folder, size, mode)
    for path, descriptor in kept:
        os.makedirs(path, mode=0o755, exist_ok=True)
        source = f"/proc/self/fd/{descriptor}".encode()
        _call(_libc.mount(source, path.encode(), None, MS_BIND | MS_REC, None), f"bind {path}")
        os.close(descriptor)


def mounts_below(folder: str) -> list[str]:
    """The mount points strictly inside ``folder``, but none inside another of them."""
    points = []
    for line in Path("/proc/self/mountinfo").read_text().splitlines():
        point = line.split()[4]
        for escape in ("\\040", "\\011", "\\012", "\\134"):  # mountinfo's octal escapes
            point = point.replace(escape, chr(int(escape[1:], 8)))
        if point.startswith(folder.rstrip("/") + "/"):
            points.append(point)
    outermost: list[str] = []
    for point in sorted(set(points)):
        if not any(point.startswith(kept + "/") for kept in outermost):
            outermost.append(point)
    return outermost


def _drop_capabilities() -> None:
    last = int(Path("/proc/sys/kernel/cap_last_cap").read_text())
    for capability in range(last + 1):
        _call(_libc.prctl(PR_CAPBSET_DROP, capability, 0, 0, 0), "prctl(PR_CAPBSET_DROP)")
    _call(_libc.prctl(PR_CAP_AMBIENT, PR_CAP_AMBIENT_CLEAR_ALL, 0, 0, 0), "clear ambient caps")

    class Header(ctypes.Structure):
        _fields_ = [("version", ctypes.c_uint32), ("pid", ctypes.c_int)]

    class Data(ctypes.Structure):
        _fields_ = [
            ("effective", ctypes.c_uint32),
            ("permitted", ctypes.c_uint32),
            ("inheritable", ctypes.c_uint32),
        ]

    _call(_libc.capset(ctypes.byref(Header(LINUX_CAPABILITY_VERSION_3, 0)), (Data * 2)()), "capset")
    _call(_libc.prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0), "prctl(PR_SET_NO_NEW_PRIVS)")


@dataclass(frozen=True)
class Limits:
    """What :func:`seal_run` sets, from the run's RunLimits."""

    memory_bytes: int
    cpu_seconds: int


def seal_run(limits: Limits) -> None:
    """Step 2 of the module docstring, in process 1 of the run's PID namespace."""
    _call(_libc.mount(None, b"/", None, MS_REC | MS_PRIVATE, None), "make mounts private")
    fresh_tmpfs("/tmp", TMP_BYTES, "1777")
    _mount_tmpfs("/dev/shm", SHM_BYTES, "1777")
    for limit in sorted(Path("/proc/sys/user").iterdir()):  # no namespaces within the run
        limit.write_text("0")
    _drop_capabilities()
    for name, value in (
        (resource.RLIMIT_AS, limits.memory_bytes),
        (resource.RLIMIT_NPROC, PROCESSES),
        (resource.RLIMIT_FSIZE, FILE_BYTES),
        (resource.RLIMIT_NOFILE, OPEN_FILES),
        (resource.RLIMIT_CORE, 0),
        (resource.RLIMIT_MEMLOCK, 0),
        (resource.RLIMIT_MSGQUEUE, 0),
    ):
        resource.setrlimit(name, (value, value))
    # SIGXCPU at the limit, SIGKILL a little after: CPU seconds of every thread of the process.
    resource.setrlimit(resource.RLIMIT_CPU, (limits.cpu_seconds, limits.cpu_seconds + 5))


def close_other_descriptors(keep: tuple[int, ...]) -> None:
    """Close every descriptor but 0, 1, 2 and ``keep`` (the driver's pipes are not the run's)."""
    fds = sorted(int(name) for name in os.listdir("/proc/self/fd") if name.isdigit())
    for fd in fds:
        if fd > 2 and fd not in keep:
            with contextlib.suppress(OSError):  # the listing's own descriptor, closed already
                os.close(fd)


_TICKS = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def _nested_depth(status: str) -> int:
    for line in status.splitlines():
        if line.startswith("NSpid:"):
            return len(line.split()) - 1
    return 0


class RunMonitor:
    """The processes of the one run a zygote is running: every process whose PID namespace is
    nested in the zygote's (only the run's are), their resident memory and CPU time together."""

    def __init__(self) -> None:
        self.depth = _nested_depth(Path("/proc/self/status").read_text())

    def usage(self) -> tuple[int, float]:
        """(resident bytes, CPU seconds) of the run's processes now, those they waited for
        included."""
        resident, ticks = 0, 0
        for name in os.listdir("/proc"):
            if not name.isdigit():
                continue
            try:
                status = Path(f"/proc/{name}/status").read_text()
                stat = Path(f"/proc/{name}/stat").read_text()
            except OSError:  # gone meanwhile
                continue
            if _nested_depth(status) <= self.depth:
                continue
            for line in status.splitlines():
                if line.startswith("VmRSS:"):
                    resident += int(line.split()[1]) * 1024
            fields = stat[stat.rindex(")") + 2 :].split()
            ticks += sum(int(value) for value in fields[11:15])  # utime stime cutime cstime
        return resident, ticks / _TICKS
