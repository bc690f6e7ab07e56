"""Leaderboards the tests write without running anything: entries that pass verify's file checks,
with metrics made up from a seeded generator, so that building, ranking and the page can be
tested in a second on numbers chosen to show them (clear bands, an open entry, a failed run)."""

from __future__ import annotations

import hashlib
import json
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from practice_bench.leaderboard.entry import write_entry
from practice_bench.leaderboard.heldout import COMMITMENT_FILE, HELD_OUT_COLUMN, HeldOut
from practice_bench.leaderboard.submission import LEADERBOARDS
from practice_bench.suites import get_suite

BUILTIN = ("match_only", "extra_matches")
TOML = """name = "{name}"
method = "{method}"
authors = ["a tester"]
contact = "tests@example.org"
license = "MIT"
description = "{name}: a made-up entry of the tests."
link = "https://example.org/{name}"
division = "{division}"
tuning_seeds = [100]
"""
# A write-up that tries what a page must not do: run a script and fetch a remote image.
WRITEUP = """# {name}

A made-up entry. <script>document.title = "hacked"</script>

![a remote image](https://example.org/tracker.png) and a [link](https://example.org).
"""


@dataclass(frozen=True)
class Made:
    """An entry to make: its division, how well it plays (0 random .. 1 reference) and its
    failed runs (game, seed)."""

    division: str = "general"
    level: float = 0.5
    failed: frozenset[tuple[str, int]] = field(default_factory=frozenset)
    practice_steps: int = 40  # env steps spent practising before each match
    scored: str = "2026-01-02T03:04:05+00:00"  # when its entry says it was scored
    machine: str = "a test CPU"  # the CPU its entry says it was scored on


def suite_file(folder: Path, name: str = "made", version: int = 1, seeds: int = 5) -> Path:
    """The smoke suite's corridor and Pong, 10 and 8 matches, ``seeds`` seeds, as a file."""
    data = json.loads(get_suite("smoke").to_json())
    data["name"], data["version"] = name, version
    data["games"] = {game: data["games"][game] for game in ("corridor", "pong")}
    data["games"]["corridor"]["schedule"]["matches"] = 10
    data["games"]["pong"]["schedule"]["matches"] = 8
    data["seeds"] = list(range(seeds))
    path = Path(folder) / f"{name}-{version}.json"
    path.write_text(json.dumps(data))
    return path


def _submission(root: Path, name: str, division: str) -> dict[str, str]:
    folder = root / "submissions" / name
    if name in BUILTIN:
        # Another version's board of the same root may have copied it already.
        shutil.copytree(LEADERBOARDS / "submissions" / name, folder, dirs_exist_ok=True)
    else:
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "submission.toml").write_text(
            TOML.format(name=name, method=name, division=division)
        )
        (folder / "README.md").write_text(WRITEUP.format(name=name))
        (folder / "method.py").write_text("# never run: the tests make its entry up\n")
    return {
        path.name: hashlib.sha256(path.read_bytes()).hexdigest()
        for path in sorted(folder.iterdir())
    }


def _metrics(suite, game: str, seed: int, made: Made, rng: np.random.Generator) -> pd.DataFrame:
    entry = suite.games[game]
    low, high = entry.random_score, entry.reference_score
    matches = entry.schedule.matches
    progress = np.linspace(0.2, 1.0, matches)  # learning: later matches closer to the level
    returns = low + (high - low) * made.level * progress + rng.normal(0, 0.08, matches)
    lengths = rng.integers(40, 50, matches)
    spent = lengths + made.practice_steps
    frame = pd.DataFrame(
        {
            "match": np.arange(matches),
            "match_return": np.round(returns, 3),
            "match_length": lengths,
            "match_env_steps": lengths,
            "practice_env_steps": made.practice_steps,
            "extra_matches": 0,
            "env_steps": np.cumsum(spent),
            "practice_reward_mean": np.nan,
            "practice_reward_std": np.nan,
            "practice_reward_min": np.nan,
            "practice_reward_max": np.nan,
            "wall_time": np.full(matches, 0.01),
            "block": np.arange(matches),
        }
    )
    frame.insert(0, "seed", seed)
    frame.insert(0, "game", game)
    return frame


def _run(game: str, key: str, seed: int, failed: bool, frame: pd.DataFrame, made: Made) -> dict:
    return {
        "game": game,
        key: seed,
        "outcome": "failed" if failed else "complete",
        "error": "RuntimeError: boom" if failed else None,
        "seconds": 0.5 if failed else 0.001 * (1 + made.level) * float(frame["env_steps"].iloc[-1]),
        "peak_rss_mb": 200.0 + 10 * made.level,
        "matches_done": 0 if failed else len(frame),
        "timeout_s": 120.0,
    }


def make_entry(
    root: Path, suite_path: Path, name: str, made: Made, held_out: HeldOut | None = None
) -> Path:
    """Write ``name``'s submission and a made-up entry of it into ``root``'s leaderboard, with
    runs on the ``held_out`` list's seeds (recorded by position, as scoring records them)."""
    suite = get_suite(str(suite_path))
    files = _submission(root, name, made.division)
    rng = np.random.default_rng(int(hashlib.sha256(name.encode()).hexdigest()[:8], 16))
    runs, frames = [], []
    for game in suite.games:
        for seed in suite.seeds:
            failed = (game, seed) in made.failed
            frame = _metrics(suite, game, seed, made, rng)
            runs.append(_run(game, "seed", seed, failed, frame, made))
            if not failed:
                frames.append(frame.assign(**{HELD_OUT_COLUMN: False}) if held_out else frame)
    hidden = []
    for game in suite.games:
        for index in range(len(held_out.seeds) if held_out else 0):
            frame = _metrics(suite, game, index, made, rng)
            hidden.append(_run(game, "index", index, False, frame, made))
            frames.append(frame.assign(**{HELD_OUT_COLUMN: True}))
    record = {
        "entry": name,
        "scored": made.scored,
        "division": made.division,
        "submission": {
            "name": name,
            "method": name,
            "division": made.division,
            "options": {},
            "tuning_seeds": [100],
            "authors": ["a tester"],
            "contact": "tests@example.org",
            "license": "MIT",
            "description": f"{name}: a made-up entry of the tests.",
            "link": f"https://example.org/{name}",
            "files": files,
        },
        "method_source": {"origin": "file", "sha256": hashlib.sha256(name.encode()).hexdigest()},
        "options": {game: {} for game in suite.games},
        "suite": suite.identity(),
        "suite_source": str(suite_path),
        "env_ids": {},
        "versions": {
            "git_commit": "0123456789abcdef0123456789abcdef01234567",
            "git_dirty": False,
            "practice_bench": "0.1.0",
            "source_digest": "00000000deadbeef",
        },
        "machine": {
            "cpu_model": made.machine,
            "cores": 2,
            "architecture": "x86_64",
            "torch": "2.13.0+cpu",
            "torch_capability": "AVX2",
            "torch_threads": 1,
        },
        "sandboxed": True,
        "sandbox": "made up by the tests: nothing ran",
        "checks": "checksum",
        "limits": {"memory_gib": 4.0, "time_multiple_of_match_only": 30.0, "time_floor_s": 120.0},
        "runs": runs,
        "seconds": 1.0,
    }
    if held_out is not None:
        record["held_out"] = {
            "sha256": held_out.commitment(),
            "seeds": len(held_out.seeds),
            "runs": hidden,
        }
    folder = root / f"{suite.name}-v{suite.version}" / "entries" / name
    return write_entry(folder, record, pd.concat(frames, ignore_index=True))


# The tests' board: two clear bands in the general division, one open entry, a failed run, and
# the newest entry (the board's date) other than the last by name.
MADE = {
    "match_only": Made(level=0.3, practice_steps=0),
    "extra_matches": Made(level=0.35),
    "strong_test": Made(
        level=0.9, failed=frozenset({("pong", 4)}), scored="2026-01-05T06:07:08+00:00"
    ),
    "weak_test": Made(level=0.05),
    "open_test": Made(division="open", level=0.6),
}


# A held-out list of the tests (a real one is drawn by practice-bench leaderboard held-out new).
HELD_OUT = HeldOut("ab" * 32, (1_000_003, 1_000_004, 1_000_005))


def make_board(
    root: Path,
    suite_path: Path,
    entries: dict[str, Made] | None = None,
    held_out: HeldOut | None = None,
) -> Path:
    """A leaderboards folder under ``root`` with every entry of ``entries`` (default MADE), each
    with runs on the ``held_out`` list's seeds, committed to, where one is given."""
    (root / "submissions").mkdir(parents=True, exist_ok=True)
    shutil.copy(LEADERBOARDS / "submission.schema.json", root)
    suite = get_suite(str(suite_path))
    board = root / f"{suite.name}-v{suite.version}"
    if held_out is not None:
        board.mkdir(parents=True, exist_ok=True)
        commitment = {"sha256": held_out.commitment(), "seeds": len(held_out.seeds)}
        (board / COMMITMENT_FILE).write_text(json.dumps(commitment))
    for name, made in (MADE if entries is None else entries).items():
        make_entry(root, suite_path, name, made, held_out)
    return board
