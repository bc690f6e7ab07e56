"""The sandbox a run's worker slot can run in: bubblewrap (``bwrap``), where it is installed.

Inside it, the run sees the whole file system read-only, a private writable scratch folder (its
TMPDIR and HOME, emptied between runs), no network, and a PID namespace of its own that ends with
the slot (bwrap's --die-with-parent and --unshare-pid). Debian and Ubuntu ship it as the package
``bubblewrap``; :func:`find_sandbox` says in one line why there is none where there is not.
"""

from __future__ import annotations

import functools
import shutil
import subprocess
from dataclasses import dataclass


@dataclass(frozen=True)
class Sandbox:
    """bubblewrap at ``executable``."""

    executable: str

    def describe(self) -> str:
        return "bubblewrap: read-only file system, private scratch, no network, own PID namespace"

    def command(self, scratch: str) -> list[str]:
        """The prefix that runs a command in the sandbox, ``scratch`` its writable folder."""
        return [
            self.executable,
            *("--ro-bind", "/", "/"),
            *("--dev", "/dev"),
            *("--proc", "/proc"),
            # /tmp stays read-only like the rest (the repository itself may live there): the
            # scratch folder, bound over itself, is the one writable place.
            *("--bind", scratch, scratch),
            *("--setenv", "TMPDIR", scratch),
            *("--setenv", "HOME", scratch),
            "--unshare-all",  # network, PIDs, IPC, host name, cgroups, users
            "--die-with-parent",
            "--new-session",  # no terminal to inject keystrokes into
            "--",
        ]


@functools.cache
def find_sandbox() -> tuple[Sandbox | None, str]:
    """bubblewrap if it is installed and works here, else None; and a sentence saying which."""
    executable = shutil.which("bwrap")
    if executable is None:
        return None, (
            "no sandbox: bubblewrap (bwrap) is not installed (Debian/Ubuntu: apt-get install "
            "bubblewrap); runs are contained by their own processes and limits only"
        )
    probe = [*Sandbox(executable).command("/tmp"), "true"]
    try:
        works = subprocess.run(probe, capture_output=True, timeout=30).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        works = False
    if not works:
        return None, (
            f"no sandbox: {executable} is installed but cannot make namespaces here (user "
            "namespaces disabled?); runs are contained by their own processes and limits only"
        )
    return Sandbox(executable), f"sandboxed by {Sandbox(executable).describe()}"
