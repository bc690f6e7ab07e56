"""A whole run of a screening candidate (screen.py) on PacMan, and its normalised final.

    python notebooks/study/v7_screen/learn.py mlp match_only 100

prints one JSON line (learn.jsonl holds those of 2026-12-24): CPU seconds, the final score (the
mean of the last 10 % of matches), the anchors measured on tuning seeds 100-102 and the curve
at 10 / 30 / 75 / 100 % of the run. Tuning seeds only: nothing here is an evaluation.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from screen import CANDIDATES

from practice_bench.anchors import measure_entry
from practice_bench.backends.allocator import keep_freed_memory
from practice_bench.runner import make_run_config
from practice_bench.threads import set_torch_threads
from practice_bench.training import run


def main() -> None:
    keep_freed_memory()
    set_torch_threads()
    name, method, seed = sys.argv[1], sys.argv[2], int(sys.argv[3])
    entry = CANDIDATES[name].entry("pacman")
    anchors = measure_entry(entry, [100, 101, 102])
    started = time.process_time()
    returns = np.array([r.match_return for r in run(make_run_config(entry, method, seed))])
    spent = time.process_time() - started
    n = len(returns)
    curve = {
        f"{p}%": float(returns[max(0, n * p // 100 - n // 10) : n * p // 100].mean())
        for p in (10, 30, 75, 100)
    }
    final = float(returns[-n // 10 :].mean())
    low, high = anchors.random_score, anchors.reference_score
    print(
        json.dumps(
            {
                "candidate": name,
                "method": method,
                "seed": seed,
                "cpu_s": round(spent, 1),
                "final": round(final, 1),
                "normalised": round((final - low) / (high - low), 3),
                "anchors": [low, high],
                "curve": curve,
            }
        ),
        flush=True,
    )


if __name__ == "__main__":
    main()
