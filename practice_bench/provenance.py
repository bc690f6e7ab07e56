"""What every result records of the code and libraries that made it.

The package version, the git commit of the source tree and whether it had local changes, a digest
of the package's source (which tells runs made by different code apart where the version and
commit do not), Python's and the libraries' versions. Results made with different ones are kept
but reported as drifted; results are only comparable across the same ones.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import platform
import subprocess
from importlib import metadata
from pathlib import Path
from typing import Any

# Libraries whose versions every run records.
RECORDED_LIBRARIES = (
    "torch",
    "numpy",
    "scipy",
    "pandas",
    "pyarrow",
    "pettingzoo",
    "gymnasium",
    "pymunk",
)


@functools.cache
def git_commit() -> dict[str, Any]:
    """The commit of the source tree the package runs from, and whether it has local changes.

    None when the package is not a file tracked by git (an installed wheel, even inside a venv
    that lies in some other repository).
    """
    source = Path(__file__).resolve()

    def git(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            ["git", *args], cwd=source.parent, capture_output=True, text=True, timeout=10
        )

    try:
        tracked = git("ls-files", "--error-unmatch", source.name)
        commit = git("rev-parse", "HEAD")
        if tracked.returncode != 0 or commit.returncode != 0:
            return {"git_commit": None, "git_dirty": None}
        status = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.TimeoutExpired):
        return {"git_commit": None, "git_dirty": None}
    return {"git_commit": commit.stdout.strip(), "git_dirty": bool(status.stdout.strip())}


@functools.cache
def source_digest() -> str:
    """SHA-256 (16 hex digits) of the package's code and data: the games, agents and harness."""
    import practice_bench

    digest = hashlib.sha256()
    roots = [Path(practice_bench.__file__).resolve().parent]
    for name in ("games", "agents"):
        module = importlib.import_module(f"practice_bench.{name}")
        roots += [Path(path).resolve() for path in module.__path__]
    for root in sorted(set(roots)):
        for path in sorted(root.rglob("*")):
            if path.suffix in (".py", ".txt", ".json") and "__pycache__" not in path.parts:
                digest.update(f"{path.relative_to(root.parent)}\n".encode())
                digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


@functools.cache
def library_versions() -> dict[str, Any]:
    from practice_bench import __version__

    versions: dict[str, Any] = {
        "practice_bench": __version__,
        **git_commit(),
        "source_digest": source_digest(),
    }
    versions["python"] = platform.python_version()
    for name in RECORDED_LIBRARIES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions
