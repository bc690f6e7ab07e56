"""Baselines shipped with practice-bench: the built-in methods' entries on the smoke suite.

A local trial scores a submission on the smoke suite in seconds, but its board compares it with
nothing until match_only is scored there too. So the built-in methods' entries on the smoke
suite ship in ``leaderboards/baselines/<suite>-v<version>/<name>/`` (tracked; the trial boards
``leaderboards/smoke-v*/`` are not), made by ``practice-bench leaderboard baselines``: it scores
every built-in submission of ``leaderboards/submissions/`` exactly as ``leaderboard score``
does (sandboxed, every match replayed), in a scratch leaderboards folder, and replaces the
shipped folder with the entries made.

``leaderboard build`` adds them to a board of that suite version (add_baselines): each where the
board has no entry of its name (the board's own is never replaced), and only where it then
passes verify's file checks there like any entry (its manifest, its submission's files against
their recorded SHA-256, the suite's digest, its runs); one that fails is removed again and said.
A shipped entry earns no more trust than any other: ``practice-bench leaderboard verify`` re-derives
its claims, replays its matches and re-runs its runs as for any entry, and the board says which
entries are the shipped ones (their time is another machine's, so it is compared with none).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

from practice_bench.suites import get_suite

from .entry import MANIFEST_FILE, EntryError, board_folder, entry_folders, sha256
from .submission import BUILTINS, LEADERBOARDS, SCHEMA, SUBMISSIONS

BASELINES = LEADERBOARDS / "baselines"
TRIAL_SUITE = "smoke"  # the suite of local trials: seconds to score, never published
COMMAND = "practice-bench leaderboard baselines"


def shipped_manifests(baselines: Path, board_name: str) -> dict[str, str]:
    """Each baseline shipped for the board ``board_name``: its name -> its MANIFEST.json's
    SHA-256 (the entry digest an entry of the board has when it is that baseline)."""
    return {
        folder.name: sha256(folder / MANIFEST_FILE)
        for folder in _shipped(baselines, board_name)
        if (folder / MANIFEST_FILE).is_file()
    }


def _shipped(baselines: Path, board_name: str) -> list[Path]:
    folder = Path(baselines) / board_name
    if not folder.is_dir():
        return []
    return sorted(p for p in folder.iterdir() if p.is_dir() and not p.name.startswith("."))


def add_baselines(board: Path, baselines: Path, say: Callable[[str], None]) -> list[str]:
    """Add the baselines shipped for ``board`` to it (module docstring); the names added."""
    from .verify import check_files

    entries = Path(board) / "entries"
    added = []
    for source in _shipped(baselines, Path(board).name):
        target = entries / source.name
        if target.exists():
            continue
        entries.mkdir(parents=True, exist_ok=True)
        # Copied beside its place and renamed there: a build never meets half an entry.
        staging = Path(tempfile.mkdtemp(prefix=f".{source.name}.", dir=entries))
        try:
            shutil.copytree(source, staging / source.name)
            os.replace(staging / source.name, target)
        finally:
            shutil.rmtree(staging, ignore_errors=True)
        try:
            check_files(target)
        except EntryError as error:
            shutil.rmtree(target)
            say(f"shipped baseline {source.name} not added to {Path(board).name}: {error}")
            continue
        added.append(source.name)
    if added:
        say(
            f"added the baselines shipped with practice-bench to {Path(board).name}: "
            f"{', '.join(added)} (`practice-bench leaderboard verify` re-checks them)"
        )
    return added


def make_baselines(
    suite_name: str = TRIAL_SUITE,
    baselines: Path = BASELINES,
    submissions: Path = SUBMISSIONS,
    workers: int | None = None,
    say: Callable[[str], None] = print,
) -> Path:
    """Score every built-in submission on the suite and ship the entries (module docstring);
    the shipped folder. Other versions' shipped folders of the suite are removed: no board of
    theirs can take them."""
    from .scoring import rescore

    suite = get_suite(suite_name)
    names = [name for name in BUILTINS if (Path(submissions) / name / "submission.toml").is_file()]
    if not names:
        raise EntryError(f"{submissions} holds no built-in submission ({', '.join(BUILTINS)})")
    baselines = Path(baselines)
    with tempfile.TemporaryDirectory(prefix="practice_bench_baselines_") as scratch:
        root = Path(scratch) / "leaderboards"
        (root / "submissions").mkdir(parents=True)
        shutil.copy(SCHEMA, root)
        for name in names:
            shutil.copytree(Path(submissions) / name, root / "submissions" / name)
        rescore(names, suite_name, workers, root=root, say=say)
        board = board_folder(root, suite)
        baselines.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{board.name}.", dir=baselines))
        try:
            for folder in entry_folders(board):
                shutil.copytree(folder, staging / board.name / folder.name)
            target = baselines / board.name
            retired = Path(tempfile.mkdtemp(prefix=f".{board.name}.old.", dir=baselines))
            if target.exists():
                os.replace(target, retired / board.name)
            os.replace(staging / board.name, target)
            shutil.rmtree(retired)
        finally:
            shutil.rmtree(staging, ignore_errors=True)
    for older in baselines.glob(f"{suite.name}-v*"):
        if older.name != board.name and older.is_dir():
            shutil.rmtree(older)
    say(f"shipped {len(names)} baseline entries in {target}: {', '.join(names)}")
    return target
