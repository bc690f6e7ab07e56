"""Held-out seeds: a secret seed list committed by its salted SHA-256 before anything is scored.

Scoring seeds that every submitter knows invite tuning to them. A maintainer therefore draws a
second seed list, keeps it in a file outside the repository and commits only its commitment::

    practice-bench leaderboard held-out new ~/quick-held-out.json --seeds 5 --suite quick
    # writes the list (mode 0600) and leaderboards/quick-v<N>/held-out.json, the commitment
    # (N: the suite's current version)

The list file is ``{"salt": "<64 hex digits>", "seeds": [...]}``; its commitment is the SHA-256
of ``"<salt>:<seed>,<seed>,..."`` (the seeds in the file's order), which ``sha256sum`` can
recompute by hand. The salt is secret with the seeds: without it nobody can test a guessed list
against the committed hash. ``practice-bench leaderboard score --held-out FILE`` refuses a list
whose commitment is not the committed one and scores its seeds beside the scoring seeds; the
entry records the held-out runs by their position in the list, never the seeds themselves. When
the version closes, ``held-out publish FILE`` copies the list into the leaderboard
(``held-out-seeds.json``), where ``verify`` checks it against the committed hash.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import secrets
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from practice_bench.results import atomic_write

COMMITMENT_FILE = "held-out.json"  # in the leaderboard's folder: the committed hash
PUBLISHED_FILE = "held-out-seeds.json"  # in the leaderboard's folder once the version closes
SALT_HEX_DIGITS = 64  # 256 bits: a guessed list cannot be tested against the hash
MIN_SALT_HEX_DIGITS = 32
MAX_SEEDS = 100  # a held-out column is a handful of seeds per game, as the scoring seeds are
# New seeds are drawn far above the suites' seeds (0-9) and the tuning seeds (100 and up) that
# submissions name, below 2**31 so that every seeded library takes them.
SEED_LOW, SEED_HIGH = 10**6, 2**31
# metrics.parquet's column marking held-out rows, present only in entries that have them; their
# seed column holds the run's position in the list, so the entry never publishes a secret seed.
HELD_OUT_COLUMN = "held_out"


class HeldOutError(ValueError):
    """A held-out list or commitment that does not check out; the message names the file."""


@dataclass(frozen=True)
class HeldOut:
    """A held-out seed list as its file holds it."""

    salt: str
    seeds: tuple[int, ...]

    def commitment(self) -> str:
        """The salted SHA-256 a leaderboard commits to (module docstring)."""
        text = f"{self.salt}:{','.join(str(seed) for seed in self.seeds)}"
        return hashlib.sha256(text.encode()).hexdigest()

    def to_text(self) -> str:
        return json.dumps({"salt": self.salt, "seeds": list(self.seeds)}, indent=2) + "\n"


def parse_held_out(text: str, where: str) -> HeldOut:
    """A held-out list from its file's text; HeldOutError names ``where`` and what is wrong."""
    try:
        data = json.loads(text)
    except ValueError:
        raise HeldOutError(f"held-out list {where}: not JSON") from None
    if not isinstance(data, dict) or set(data) != {"salt", "seeds"}:
        keys = sorted(data) if isinstance(data, dict) else type(data).__name__
        raise HeldOutError(
            f"held-out list {where}: holds {keys}, not exactly the keys salt and seeds"
        )
    salt, seeds = data["salt"], data["seeds"]
    if not isinstance(salt, str) or not re.fullmatch(f"[0-9a-f]{{{MIN_SALT_HEX_DIGITS},}}", salt):
        raise HeldOutError(
            f"held-out list {where}: salt {salt!r} must be at least {MIN_SALT_HEX_DIGITS} "
            "lower-case hex digits"
        )
    if (
        not isinstance(seeds, list)
        or not seeds
        or any(isinstance(s, bool) or not isinstance(s, int) or s < 0 for s in seeds)
    ):
        raise HeldOutError(
            f"held-out list {where}: seeds {seeds!r} must be a non-empty list of integers >= 0"
        )
    if len(seeds) > MAX_SEEDS:
        raise HeldOutError(f"held-out list {where}: {len(seeds)} seeds; at most {MAX_SEEDS}")
    if len(set(seeds)) != len(seeds):
        raise HeldOutError(f"held-out list {where}: seeds {seeds} repeat")
    return HeldOut(salt, tuple(seeds))


def read_held_out(path: Path) -> HeldOut:
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as error:
        raise HeldOutError(f"held-out list {path}: cannot be read ({error.strerror})") from None
    return parse_held_out(text, str(path))


def read_commitment(board: Path) -> dict[str, Any] | None:
    """The leaderboard's committed held-out hash and seed count, or None where it has none."""
    path = Path(board) / COMMITMENT_FILE
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text())
        digest, count = data["sha256"], data["seeds"]
    except (ValueError, KeyError, TypeError):
        raise HeldOutError(f"{path}: not a held-out commitment (sha256 and seeds)") from None
    if not isinstance(digest, str) or not re.fullmatch("[0-9a-f]{64}", digest):
        raise HeldOutError(f"{path}: sha256 {digest!r} is not a SHA-256 in hex")
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= MAX_SEEDS:
        raise HeldOutError(f"{path}: seeds {count!r} must be a count from 1 to {MAX_SEEDS}")
    return {"sha256": digest, "seeds": count}


def check_against_commitment(held: HeldOut, board: Path, where: str) -> dict[str, Any]:
    """The commitment ``held`` matches; HeldOutError where the board has none or another."""
    committed = read_commitment(board)
    if committed is None:
        raise HeldOutError(
            f"held-out list {where}: {Path(board) / COMMITMENT_FILE} does not exist; commit a "
            "list first (practice-bench leaderboard held-out new)"
        )
    if held.commitment() != committed["sha256"]:
        raise HeldOutError(
            f"held-out list {where}: its salted SHA-256 {held.commitment()} is not the one "
            f"committed in {Path(board) / COMMITMENT_FILE} ({committed['sha256']})"
        )
    if len(held.seeds) != committed["seeds"]:  # the same hash with another count is a forgery
        raise HeldOutError(
            f"held-out list {where}: {len(held.seeds)} seeds, the commitment says "
            f"{committed['seeds']}"
        )
    return committed


def published(board: Path) -> HeldOut | None:
    """The published list of a closed version, checked against the commitment; None before."""
    path = Path(board) / PUBLISHED_FILE
    if not path.is_file():
        return None
    held = read_held_out(path)
    check_against_commitment(held, board, str(path))
    return held


def scoring_rows(metrics: pd.DataFrame) -> pd.DataFrame:
    """An entry's metrics of its scoring seeds (all of them where it has no held-out runs)."""
    if HELD_OUT_COLUMN not in metrics:
        return metrics
    return metrics[~metrics[HELD_OUT_COLUMN]].drop(columns=HELD_OUT_COLUMN)


def held_out_rows(metrics: pd.DataFrame) -> pd.DataFrame:
    """An entry's metrics of its held-out runs, their seed column the position in the list."""
    if HELD_OUT_COLUMN not in metrics:
        return metrics.iloc[0:0]
    return metrics[metrics[HELD_OUT_COLUMN]].drop(columns=HELD_OUT_COLUMN)


def draw_seeds(count: int, avoid: Sequence[int]) -> tuple[int, ...]:
    """``count`` distinct seeds from the operating system's generator, none of ``avoid``."""
    chosen: list[int] = []
    while len(chosen) < count:
        seed = SEED_LOW + secrets.randbelow(SEED_HIGH - SEED_LOW)
        if seed not in chosen and seed not in avoid:
            chosen.append(seed)
    return tuple(chosen)


def _inside(path: Path, folder: Path) -> bool:
    return path.resolve().is_relative_to(folder.resolve())


def new_held_out(
    path: Path, board: Path, count: int, avoid: Sequence[int], private: Sequence[Path]
) -> str:
    """Write a fresh list to ``path`` (outside every folder of ``private``, the repository and
    the leaderboards, readable by its owner only) and its commitment into ``board``; the
    commitment."""
    path = Path(path)
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= MAX_SEEDS:
        raise HeldOutError(f"--seeds {count!r}: a held-out list has 1 to {MAX_SEEDS} seeds")
    for folder in private:
        if _inside(path, Path(folder)):
            raise HeldOutError(
                f"held-out list {path} is inside {folder}: keep the list outside the repository "
                "and commit only its hash"
            )
    if path.exists():
        raise HeldOutError(f"held-out list {path} exists: a list is written once, never replaced")
    commitment_path = Path(board) / COMMITMENT_FILE
    if commitment_path.exists():
        raise HeldOutError(
            f"{commitment_path} exists: a leaderboard version commits to one held-out list"
        )
    held = HeldOut(secrets.token_hex(SALT_HEX_DIGITS // 2), draw_seeds(count, avoid))
    path.parent.mkdir(parents=True, exist_ok=True)
    # Created readable by its owner alone: the list is the secret the commitment hides.
    handle = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(handle, "w") as file:
        file.write(held.to_text())
    record = {"sha256": held.commitment(), "seeds": count}
    text = json.dumps(record, indent=2, sort_keys=True) + "\n"
    atomic_write(commitment_path, lambda temporary: temporary.write_text(text))
    return held.commitment()


def publish(path: Path, board: Path) -> Path:
    """Copy a closed version's list into its leaderboard after checking it; the copy's path."""
    held = read_held_out(Path(path))
    check_against_commitment(held, board, str(path))
    target = Path(board) / PUBLISHED_FILE
    if target.exists():
        raise HeldOutError(f"{target} exists: the held-out list is published once")
    atomic_write(target, lambda temporary: temporary.write_text(held.to_text()))
    return target
