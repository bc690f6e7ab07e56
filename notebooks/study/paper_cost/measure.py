"""The paper suite's cost a run on this machine, estimated (issue 34), kept as paper_cost.json.

    python notebooks/study/paper_cost/measure.py

It runs what `practice-bench perf --only paper-cost` runs (practice_bench/perf/paper_cost.py:
a few blocks of every Pong and PacMan method on pixels, step costs scaled to the paper's
schedules, the corridor played whole) and writes its figures with the machine and the date, which
the README and the suites page read.
"""

from __future__ import annotations

import json
from datetime import date
from pathlib import Path

from practice_bench.leaderboard.machine import machine
from practice_bench.perf.paper_cost import paper_cost

HERE = Path(__file__).parent


def main() -> None:
    host = machine()
    made = {
        "machine": f"{host['cpu_model']}, {host['torch_capability']}",
        "measured": date.today().isoformat(),
        **{
            figure.key: float(f"{figure.value:.6g}")  # six figures: the corridor has 1e-4 h
            for figure in paper_cost(0)
            if figure.value is not None
        },
    }
    (HERE / "paper_cost.json").write_text(json.dumps(made, indent=2) + "\n")
    print(json.dumps(made, indent=2))


if __name__ == "__main__":
    main()
