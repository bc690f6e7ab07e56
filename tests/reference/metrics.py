"""Per-match metrics of a fixed set of runs, kept as a reference that refactors must reproduce.

The set: the whole smoke suite (every game, method and seed), seed 0 of the quick suite's
corridor, and a 32-match run of the quick suite's Pong and PacMan with every method. They are
made through the command line (``practice-bench run``), which stays the same whatever the code
behind it, and compared bit for bit on every metric but the wall time::

    python -m tests.reference.metrics capture   # write tests/reference/*.parquet from this code
    python -m tests.reference.metrics check     # rerun and compare; exit 1 naming the first diff

A change that is meant to alter results (a game's dynamics, a suite's settings, a method's
arithmetic) recaptures the reference in the same commit and says so; tests/test_reference.py
runs ``check`` so that any other change that moves a number fails.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

HERE = Path(__file__).resolve().parent
# (name, practice-bench run arguments): each becomes HERE/<name>.parquet.
SWEEPS = {
    "smoke": ["--suite", "smoke"],
    "quick_corridor": ["--suite", "quick", "--games", "corridor", "--seeds", "0"],
    "quick_atari_32": [
        *("--suite", "quick", "--games", "pong,pacman", "--seeds", "0", "--matches", "32")
    ],
}
KEYS = ["game", "method", "seed", "match"]
IGNORED = ("wall_time",)  # differs from run to run by nature


def run_sweep(name: str, out: Path, workers: int = 2) -> pd.DataFrame:
    """Run one sweep of SWEEPS into ``out``; its metrics, sorted, without the ignored columns."""
    from practice_bench.results import load_results

    command = [str(Path(sys.executable).parent / "practice-bench"), "run", *SWEEPS[name]]
    command += ["--workers", str(workers), "--out", str(out)]
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed:\n{done.stdout}\n{done.stderr}")
    results = load_results(out)
    metrics = [c for c in results.columns if c not in IGNORED]
    keep = [*KEYS, *[c for c in metrics if c not in KEYS]]
    keep = [c for c in keep if c not in ("env_id", "suite", "suite_version", "base_method")]
    return results[keep].sort_values(KEYS, ignore_index=True)


def first_difference(expected: pd.DataFrame, actual: pd.DataFrame) -> str | None:
    """A sentence naming the first run, match and column that differ; None when identical."""
    if list(expected.columns) != list(actual.columns):
        return f"columns differ: {list(expected.columns)} vs {list(actual.columns)}"
    ids = ["game", "method", "seed"]
    want = set(map(tuple, expected[ids].drop_duplicates().to_numpy().tolist()))
    have = set(map(tuple, actual[ids].drop_duplicates().to_numpy().tolist()))
    if want != have:
        return f"runs differ: missing {sorted(want - have)}, extra {sorted(have - want)}"
    if len(expected) != len(actual):
        return f"{len(actual)} matches where the reference has {len(expected)}"
    for column in expected.columns:
        left, right = expected[column].to_numpy(), actual[column].to_numpy()
        if left.dtype.kind == "f" or right.dtype.kind == "f":
            same = (left == right) | (np.isnan(left.astype(float)) & np.isnan(right.astype(float)))
        else:
            same = left == right
        if not same.all():
            row = int(np.flatnonzero(~same)[0])
            where = ", ".join(f"{key} {expected[key].iloc[row]}" for key in KEYS)
            now, then = right[row].item(), left[row].item()
            return f"{where}: {column} is {now!r}, the reference {then!r}"
    return None


def main(argv: list[str]) -> int:
    if argv not in (["capture"], ["check"]):
        print("usage: python -m tests.reference.metrics capture|check", file=sys.stderr)
        return 2
    failed = False
    with tempfile.TemporaryDirectory() as scratch:
        for name in SWEEPS:
            metrics = run_sweep(name, Path(scratch) / name)
            path = HERE / f"{name}.parquet"
            if argv == ["capture"]:
                metrics.to_parquet(path, index=False)
                print(f"wrote {path.relative_to(HERE.parent.parent)} ({len(metrics)} matches)")
                continue
            difference = first_difference(pd.read_parquet(path), metrics)
            print(f"{name}: {'identical' if difference is None else difference}")
            failed |= difference is not None
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
