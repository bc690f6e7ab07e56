"""Leaderboard versions: one folder per suite version, the older ones read-only.

A suite's version goes up whenever its content does (practice_bench.suites), and results of two
versions never mix, so every version has a leaderboard of its own, ``<root>/<suite>-v<N>/``.
Once a newer version's folder exists the older one is closed: no entry is scored into it, no
score of it computed again and no held-out list committed (its ``leaderboard.json`` stays as it
was; building the current version only makes the closed one's page, tables and figures again
from it, so that it links the newer versions), and ``practice-bench leaderboard rescore --all``
re-scores every submission on the current version instead.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from .entry import board_folder


class ClosedLeaderboard(ValueError):
    """A write into a leaderboard whose suite has a newer version."""


def board_versions(root: Path, name: str) -> list[int]:
    """The versions of suite ``name`` that have a leaderboard folder under ``root``."""
    root = Path(root)
    if not root.is_dir():
        return []
    pattern = re.compile(rf"{re.escape(name)}-v(\d+)")
    found = (pattern.fullmatch(path.name) for path in root.iterdir() if path.is_dir())
    return sorted(int(match[1]) for match in found if match)


def check_writable(root: Path, suite: Any) -> Path:
    """The suite's leaderboard folder, unless a newer version of the suite has one."""
    newer = [v for v in board_versions(root, suite.name) if v > suite.version]
    if newer:
        raise ClosedLeaderboard(
            f"leaderboard {board_folder(root, suite).name} is read-only: "
            f"{suite.name}-v{max(newer)} is the current version (a suite's version bump starts "
            "a new leaderboard; rescore submissions there)"
        )
    return board_folder(root, suite)
