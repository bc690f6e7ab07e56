"""The sandbox a worker slot runs in: bubblewrap (``bwrap``), where it is installed and works.

What a sandboxed process sees and may do, whatever user the driver is (root included):

* **as whom:** the unprivileged user ``nobody`` (65534) with no capabilities and no way to gain
  any (no new privileges, an empty bounding set). Where the driver is root, bwrap sets up the
  sandbox and ``setpriv`` (util-linux) then drops to nobody, a real unprivileged user of the
  host; otherwise bwrap maps nobody onto the driver's own user in a user namespace;
* **which files:** read-only, only what a run needs: ``/usr`` (the system's libraries), the
  Python installation and environment running the driver, and the project's own packages. No
  home folders, no other part of the repository (no leaderboards, no entries, no held-out list),
  nothing of ``/etc`` but the dynamic linker's cache, no host sockets. A private ``/tmp`` of
  bounded size in memory (TMPDIR and HOME), bubblewrap's minimal ``/dev`` and a ``/proc`` of
  the sandbox's own PID namespace (no process of the host's);
* **whom it can reach:** no network (an empty network namespace: no host abstract sockets
  either), its own PID, IPC and host-name namespaces, and an environment of a few variables;
* **how long:** it dies with the driver.

Each run inside the slot is set apart once more (backends/isolation.py, backends/zygote.py).
Debian and Ubuntu ship bwrap as ``bubblewrap`` and setpriv in ``util-linux``; :func:`find_sandbox`
says in one line why there is no sandbox where there is none.
"""

from __future__ import annotations

import functools
import importlib
import json
import os
import shutil
import site
import subprocess
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from .protocol import ISOLATE_VARIABLE

NOBODY = 65534
SLOT_TMP_BYTES = 256 * 1024**2  # the slot's own /tmp (the inspection of a method writes here)
# The host's choices of numerical kernels (numpy's OpenBLAS, torch's MKL and oneDNN): a machine
# that sets them runs the bench with those kernels, and a sandboxed run without them would take
# others and part ways from the bench's runs in the last bits (OPENBLAS_CORETYPE=Haswell on an
# AVX-512 host: Pong's match_only from its 145th match). They choose kernels, nothing else.
KERNEL_VARIABLES = (
    "OPENBLAS_CORETYPE",
    "OPENBLAS_L2_SIZE",
    "MKL_DEBUG_CPU_TYPE",
    "MKL_ENABLE_INSTRUCTIONS",
    "MKL_CBWR",
    "ATEN_CPU_CAPABILITY",
    "DNNL_MAX_CPU_ISA",
    "ONEDNN_MAX_CPU_ISA",
)
# The variables a sandboxed process gets, where the driver has them; the rest are not passed.
PASSED_VARIABLES = (
    "LANG",
    "LC_ALL",
    "TZ",
    "PYTHONHASHSEED",
    "SDL_VIDEODRIVER",
    "SDL_AUDIODRIVER",
    *KERNEL_VARIABLES,
)
LIBRARY_LINKS = ("bin", "lib", "lib32", "lib64", "libx32", "sbin")
ETC_FILES = ("/etc/ld.so.cache", "/etc/ld.so.conf", "/etc/ld.so.conf.d", "/etc/localtime")


def readable_paths() -> list[str]:
    """The folders a sandboxed run reads, beside /usr: this Python, its environment and site
    folders, and the project's packages (resolved; an editable install's sources)."""
    found = [sys.base_prefix, sys.prefix, sys.exec_prefix, *site.getsitepackages()]
    user_site = site.getusersitepackages()
    if site.ENABLE_USER_SITE and user_site in sys.path:
        found.append(user_site)
    # By name: mypy cannot follow practice_bench.agents and .games to the folders they install from.
    for package in ("practice_bench", "practice_bench.agents", "practice_bench.games"):
        found += list(importlib.import_module(package).__path__)
    paths: list[str] = []
    for path in sorted({str(Path(p).resolve()) for p in found if Path(p).is_dir()}):
        if path == "/" or path.startswith("/usr/") or path == "/usr":
            continue  # / is never bound whole; /usr is bound as a whole below
        if not any(path.startswith(kept + "/") for kept in paths):
            paths.append(path)
    return paths


def _parents(path: str) -> list[str]:
    parts = Path(path).parts[1:-1]
    return ["/" + "/".join(parts[: i + 1]) for i in range(len(parts))]


@dataclass(frozen=True)
class Sandbox:
    """bubblewrap at ``executable``; ``setpriv`` at its path where the driver is root."""

    executable: str
    setpriv: str | None = None

    def describe(self) -> str:
        return (
            "bubblewrap: as nobody without capabilities, only the interpreter and the project's "
            "code visible (read-only), private bounded /tmp, no network, own PID namespace, a "
            "namespace of its own per run"
        )

    def command(self, environment: Mapping[str, str] | None = None) -> list[str]:
        """The prefix that runs a command in the sandbox with ``environment`` (only these
        variables, and those of PASSED_VARIABLES the driver has, are set)."""
        binds: list[str] = ["--ro-bind", "/usr", "/usr"]
        for name in LIBRARY_LINKS:
            link = Path("/") / name
            if link.is_symlink():
                binds += ["--symlink", os.readlink(link), str(link)]
            elif link.is_dir():
                binds += ["--ro-bind", str(link), str(link)]
        binds += ["--perms", "0755", "--dir", "/etc"]  # bwrap would make it 0700, closed to nobody
        for file in ETC_FILES:
            if os.path.exists(file):
                binds += ["--ro-bind", file, file]
        made: set[str] = {"/tmp"}
        for path in readable_paths():
            for parent in _parents(path):
                if parent not in made:  # bwrap would make them 0700, closed to nobody
                    binds += ["--perms", "0755", "--dir", parent]
                    made.add(parent)
            binds += ["--ro-bind", path, path]
        variables = {name: os.environ[name] for name in PASSED_VARIABLES if name in os.environ}
        variables.update(environment or {})
        variables.update(
            {
                "PATH": "/usr/bin:/bin",
                "HOME": "/tmp",
                "TMPDIR": "/tmp",
                "PYTHONDONTWRITEBYTECODE": "1",
                ISOLATE_VARIABLE: "1",
            }
        )
        setenv = [
            part for name, value in sorted(variables.items()) for part in ("--setenv", name, value)
        ]
        who = (
            ["--cap-add", "CAP_SETUID", "--cap-add", "CAP_SETGID", "--cap-add", "CAP_SETPCAP"]
            if self.setpriv
            else ["--unshare-user", "--uid", str(NOBODY), "--gid", str(NOBODY)]
        )
        command = [
            self.executable,
            "--tmpfs", "/",
            # /tmp before the binds, so that a project cloned under /tmp stays visible.
            "--size", str(SLOT_TMP_BYTES), "--perms", "1777", "--tmpfs", "/tmp",
            *binds,
            "--proc", "/proc",
            "--dev", "/dev",
            "--remount-ro", "/",
            "--unshare-pid", "--unshare-net", "--unshare-ipc", "--unshare-uts",
            "--unshare-cgroup-try",
            "--hostname", "sandbox",
            "--die-with-parent",
            "--new-session",  # no terminal to inject keystrokes into
            "--clearenv", *setenv,
            "--chdir", "/tmp",
            "--cap-drop", "ALL", *who,
            "--",
        ]  # fmt: skip
        if self.setpriv:
            command += [
                self.setpriv,
                f"--reuid={NOBODY}",
                f"--regid={NOBODY}",
                "--clear-groups",
                "--inh-caps=-all",
                "--bounding-set=-all",
                "--no-new-privs",
            ]
        return command


def _probe(sandbox: Sandbox, environment: Mapping[str, str] | None = None) -> str | None:
    """None where the sandbox runs this Python as nobody without capabilities, can give a run
    namespaces of its own and computes as the driver does (the same CPU facts, torch build and
    numpy BLAS kernels, so that its runs equal the bench's bit for bit); else what went wrong.
    ``environment``: variables the probe's sandbox sets over the driver's."""
    from .jobs import machine_facts

    command = [
        *sandbox.command(environment),
        sys.executable,
        "-m",
        "practice_bench.backends.sandbox",
    ]
    try:
        done = subprocess.run(command, capture_output=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired) as error:
        return f"it does not start ({error})"
    lines = done.stdout.decode(errors="replace").strip().splitlines()
    try:
        facts = json.loads(lines[-1])
    except (IndexError, ValueError):
        return (
            f"it does not run Python here ({done.stderr.decode(errors='replace')[-200:].strip()})"
        )
    if facts.get("uid") != NOBODY or facts.get("capabilities") != 0:
        return f"it cannot drop privileges here (inside: {facts})"
    if facts.get("run_namespaces") is not True:
        return f"it cannot give each run namespaces of its own ({facts.get('run_namespaces')})"
    outside = json.loads(json.dumps(machine_facts()))
    if facts.get("machine") != outside:
        return (
            f"it computes on other kernels than the driver (inside: {facts.get('machine')}; "
            f"outside: {outside}), so its runs would part from the bench's"
        )
    return None


@functools.cache
def find_sandbox() -> tuple[Sandbox | None, str]:
    """bubblewrap if it is installed and works here, else None; and a sentence saying which."""
    executable = shutil.which("bwrap")
    if executable is None:
        return None, (
            "no sandbox: bubblewrap (bwrap) is not installed (Debian/Ubuntu: apt-get install "
            "bubblewrap); runs are contained by their own processes and limits only"
        )
    setpriv = None
    if os.geteuid() == 0:
        setpriv = shutil.which("setpriv")
        if setpriv is None:
            return None, (
                "no sandbox: the driver is root and setpriv (util-linux) is missing, so the "
                "sandbox could not drop to an unprivileged user"
            )
    sandbox = Sandbox(executable, setpriv)
    problem = _probe(sandbox)
    if problem is not None:
        return None, f"no sandbox: {executable} is installed but {problem}"
    return sandbox, f"sandboxed by {sandbox.describe()}"


def _facts_inside() -> dict[str, object]:
    """What the probe reports from inside the sandbox (``python -m ...sandbox``)."""
    status = Path("/proc/self/status").read_text().splitlines()
    capabilities = 0
    for line in status:
        if line.startswith(("CapEff:", "CapPrm:", "CapBnd:", "CapAmb:", "CapInh:")):
            capabilities |= int(line.split()[1], 16)
    facts: dict[str, object] = {"uid": os.getuid(), "capabilities": capabilities}
    child = os.fork()
    if child == 0:
        code = 1
        try:
            from .isolation import enter_run_namespaces

            enter_run_namespaces()
            code = 0
        finally:
            os._exit(code)
    _, status_code = os.waitpid(child, 0)
    facts["run_namespaces"] = os.waitstatus_to_exitcode(status_code) == 0
    from .jobs import machine_facts

    facts["machine"] = machine_facts()
    return facts


if __name__ == "__main__":
    print(json.dumps(_facts_inside()))
