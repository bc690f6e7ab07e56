"""A scored entry: ``leaderboards/<suite>-v<version>/entries/<name>/``.

``metrics.parquet`` holds the per-match metrics of every run (columns game and seed first),
``actions.parquet`` the actions every complete run recorded (game, seed, env, copy, the actions
as bytes: what verify replays every match from, practice_bench/match_replay.py),
``entry.json`` what the entry is and how it was made (the submission's files and their SHA-256,
the method's code, its options per game, the suite's identity, env ids, library versions, the
machine, the sandbox, each run's outcome, wall time, peak memory and limits), and
``MANIFEST.json`` the SHA-256 of both. An entry is written whole into a folder beside its place,
then renamed there: never half of one.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from practice_bench.results import atomic_write

ENTRY_FILE, METRICS_FILE, MANIFEST_FILE = "entry.json", "metrics.parquet", "MANIFEST.json"
ACTIONS_FILE = "actions.parquet"
ENTRY_FILES = (ENTRY_FILE, METRICS_FILE)


class EntryError(ValueError):
    """An entry that does not check out; the message names the entry and the file or run."""


def board_folder(root: Path, suite: Any) -> Path:
    """Where a suite's leaderboard lives: ``<root>/<suite>-v<version>``."""
    return Path(root) / f"{suite.name}-v{suite.version}"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def write_entry(
    folder: Path,
    record: Mapping[str, Any],
    metrics: pd.DataFrame,
    replace: bool = False,
    actions: pd.DataFrame | None = None,
) -> Path:
    """Write an entry into ``folder`` whole (module docstring); an existing one is refused
    unless ``replace``. ``actions``: the runs' recorded actions (none for entries made up by
    the tests, or scored before replays)."""
    folder = Path(folder)
    if folder.exists() and not replace:
        raise EntryError(f"{folder} exists: an entry is scored once (rescore with --replace)")
    folder.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=folder.parent))
    staging.chmod(0o777 & ~_umask())  # as mkdir would make it, not mkdtemp's 0700
    try:
        text = json.dumps(record, indent=2, sort_keys=True) + "\n"
        atomic_write(staging / ENTRY_FILE, lambda t: t.write_text(text))
        atomic_write(staging / METRICS_FILE, lambda t: metrics.to_parquet(t, index=False))
        names = list(ENTRY_FILES)
        if actions is not None:
            atomic_write(staging / ACTIONS_FILE, lambda t: actions.to_parquet(t, index=False))
            names.append(ACTIONS_FILE)
        manifest = {"files": {name: sha256(staging / name) for name in names}}
        manifest_text = json.dumps(manifest, indent=2, sort_keys=True) + "\n"
        atomic_write(staging / MANIFEST_FILE, lambda t: t.write_text(manifest_text))
        if folder.exists():
            retired = Path(tempfile.mkdtemp(prefix=f".{folder.name}.old.", dir=folder.parent))
            os.replace(folder, retired / folder.name)
            os.replace(staging, folder)
            shutil.rmtree(retired)
        else:
            os.replace(staging, folder)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return folder


def read_entry(folder: Path) -> tuple[dict[str, Any], pd.DataFrame]:
    """An entry's record and metrics, after checking its files against its manifest."""
    folder = Path(folder)
    manifest_path = folder / MANIFEST_FILE
    if not manifest_path.is_file():
        raise EntryError(f"entry {folder.name}: {MANIFEST_FILE} is missing")
    try:
        manifest = json.loads(manifest_path.read_text())["files"]
    except (ValueError, KeyError, TypeError):
        raise EntryError(f"entry {folder.name}: {MANIFEST_FILE} is not a manifest") from None
    present = sorted(p.name for p in folder.iterdir() if p.name != MANIFEST_FILE)
    if sorted(manifest) != present:
        raise EntryError(
            f"entry {folder.name}: its files {present} are not the manifest's {sorted(manifest)}"
        )
    for name, digest in manifest.items():
        path = folder / name
        if path.is_symlink() or sha256(path) != digest:
            raise EntryError(
                f"entry {folder.name}: {name} differs from its manifest (edited or replaced)"
            )
    record = json.loads((folder / ENTRY_FILE).read_text())
    return record, pd.read_parquet(folder / METRICS_FILE)


def read_actions(folder: Path) -> pd.DataFrame | None:
    """An entry's recorded actions (after read_entry checked its manifest); None where it has
    none."""
    path = Path(folder) / ACTIONS_FILE
    return pd.read_parquet(path) if path.is_file() and not path.is_symlink() else None


def entry_folders(board: Path) -> list[Path]:
    entries = Path(board) / "entries"
    if not entries.is_dir():
        return []
    return sorted(p for p in entries.iterdir() if p.is_dir() and not p.name.startswith("."))
