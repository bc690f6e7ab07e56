"""Per-match metrics of a fixed set of runs, kept as a reference that refactors must reproduce.

The set: the whole smoke suite (every game, method and seed), seed 0 of the quick suite's
corridor, and a 32-match run of the quick suite's Pong and PacMan with every method. They are
made through the command line (``practice-bench run``), which stays the same whatever the code
behind it, and compared on every metric but the wall time — bit for bit on the machine they were
captured on (``machine.json``: CPU model and flags, torch build, threads). On another CPU,
float32 kernels of another vector width (AVX2 against AVX-512) round differently in the last
bits: the practice-reward statistics and the diagnostics, sums of float32 values, then differ by
up to about 1e-3 relative, so there those are compared within TOLERANCE while everything that
decides the trajectory (returns, lengths, steps) must still be identical. (Runs much longer than
these do part ways across such machines: a 640-match Pong run first differed at match 117.)::

    python -m tests.reference.metrics capture   # write tests/reference/*.parquet from this code
    python -m tests.reference.metrics check     # rerun and compare; exit 1 naming the first diff

A change that is meant to alter results (a game's dynamics, a suite's settings, a method's
arithmetic) recaptures the reference in the same commit and says so; tests/test_reference.py
runs ``check`` so that any other change that moves a number fails.
"""

from __future__ import annotations

import json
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
MACHINE = HERE / "machine.json"  # where the references were captured
# Columns that are float32 sums (compared within TOLERANCE on another machine), by prefix.
ROUNDED = ("practice_reward_", "diag_")
TOLERANCE = 1e-3  # relative, with an absolute floor of 1e-6 for values near 0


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


def same_machine_as_capture() -> bool:
    """Whether this machine is the one the references were captured on (bit for bit there)."""
    from practice_bench.leaderboard.machine import machine, same_machine

    return MACHINE.is_file() and same_machine(json.loads(MACHINE.read_text()), machine())


def first_difference(
    expected: pd.DataFrame, actual: pd.DataFrame, tolerance: float = 0.0
) -> str | None:
    """A sentence naming the first run, match and column that differ; None when identical.
    With ``tolerance``, the ROUNDED columns may differ by that much relative (1e-6 absolute
    near 0); every other column must be identical."""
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
        if tolerance and column.startswith(ROUNDED):
            same = np.isclose(
                left.astype(float), right.astype(float), rtol=tolerance, atol=1e-6, equal_nan=True
            )
        elif left.dtype.kind == "f" or right.dtype.kind == "f":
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
    from practice_bench.leaderboard.machine import machine

    failed = False
    tolerance = 0.0 if same_machine_as_capture() else TOLERANCE
    with tempfile.TemporaryDirectory() as scratch:
        for name in SWEEPS:
            metrics = run_sweep(name, Path(scratch) / name)
            path = HERE / f"{name}.parquet"
            if argv == ["capture"]:
                metrics.to_parquet(path, index=False)
                print(f"wrote {path.relative_to(HERE.parent.parent)} ({len(metrics)} matches)")
                continue
            difference = first_difference(pd.read_parquet(path), metrics, tolerance)
            print(f"{name}: {'identical' if difference is None else difference}")
            failed |= difference is not None
    if argv == ["capture"]:
        MACHINE.write_text(json.dumps(machine(), indent=2, sort_keys=True) + "\n")
        print(f"wrote {MACHINE.relative_to(HERE.parent.parent)}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
