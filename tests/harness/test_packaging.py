"""Packaging: games/ and agents/ install as practice_bench.games and practice_bench.agents."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

# End to end (fresh processes, sandboxes, kernels, installs): `make test-integration`; CI runs it.
pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[2]
FOLDERS = ("practice_bench", "games", "agents")  # the folders pyproject.toml's package-dir maps


def test_every_package_folder_is_in_the_distribution(tmp_path: Path) -> None:
    # setup.py finds the packages, so a new folder (a new game's) ships with no list to edit.
    # egg_info writes the distribution's file list afresh, where an install may reuse build/.
    subprocess.run(
        [sys.executable, "setup.py", "-q", "egg_info", "--egg-base", str(tmp_path)],
        cwd=ROOT,
        check=True,
        capture_output=True,
    )
    shipped = set((tmp_path / "practice_bench.egg-info" / "SOURCES.txt").read_text().split())
    inits = [init for folder in FOLDERS for init in (ROOT / folder).rglob("__init__.py")]
    missing = [
        str(init.parent) for init in inits if init.relative_to(ROOT).as_posix() not in shipped
    ]
    assert not missing, f"setup.py's mapped_packages() leaves out {missing}"


def test_editable_install_imports_the_mapped_packages() -> None:
    import practice_bench.agents
    import practice_bench.games

    assert Path(practice_bench.games.__file__).parent == ROOT / "games"
    assert Path(practice_bench.agents.__file__).parent == ROOT / "agents"


def test_regular_install_imports_the_mapped_packages(tmp_path: Path) -> None:
    target = tmp_path / "site"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "--target",
            str(target),
            str(ROOT),
        ],
        check=True,
        capture_output=True,
    )
    code = (
        "import practice_bench.games as g, practice_bench.agents as a, pathlib;"
        "print(pathlib.Path(g.__file__).parent.parent, pathlib.Path(a.__file__).parent.name)"
    )
    result = subprocess.run(
        [sys.executable, "-c", code],
        check=True,
        capture_output=True,
        text=True,
        env={"PYTHONPATH": str(target), "SDL_VIDEODRIVER": "dummy"},
        cwd=tmp_path,
    )
    installed_root, agents_folder = result.stdout.split()
    assert Path(installed_root) == target / "practice_bench"
    assert agents_folder == "agents"
    assert not (target / "games").exists(), "games/ must not install as a top-level package"
    shipped = sorted(path.name for path in (ROOT / "games/pacman/layouts").glob("*.txt"))
    installed = target / "practice_bench/games/pacman/layouts"
    assert shipped and sorted(path.name for path in installed.glob("*.txt")) == shipped, (
        "PacMan's layout files must install with the package"
    )
