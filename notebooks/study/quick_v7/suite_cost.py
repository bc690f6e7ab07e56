"""The side-by-side cost of quick v7 against v6 on this machine, kept as suite_cost.json.

    python notebooks/study/quick_v7/suite_cost.py 10    # 10 % of every run's blocks

It runs what `practice-bench perf --only suite-cost --seconds PERCENT` runs (one run of every
game x method of each version on seed 100, prefixes scaled to the whole suites, the two
versions alternating) and writes its figures with the machine and the prefix, for the docs'
cost sentence (docs/_ext/bench_docs.py) to read.
"""

from __future__ import annotations

import json
import sys
from datetime import date
from pathlib import Path

from practice_bench.leaderboard.machine import machine
from practice_bench.perf.suite_cost import suite_cost


def main() -> None:
    percent = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0
    figures = suite_cost(percent)
    host = machine()
    made = {
        "machine": f"{host['cpu_model']}, {host['torch_capability']}",
        "measured": date.today().isoformat(),
        "seconds": percent,
        **{figure.key: round(figure.value, 4) for figure in figures},
    }
    target = Path(__file__).parent / "suite_cost.json"
    target.write_text(json.dumps(made, indent=2) + "\n")
    print(json.dumps(made, indent=2))


if __name__ == "__main__":
    main()
