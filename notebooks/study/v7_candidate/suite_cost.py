"""The side-by-side cost of the quick v7 candidate against v6 on this machine, kept as
suite_cost.json.

    python notebooks/study/v7_candidate/suite_cost.py 10    # 10 % of every run's blocks
    python notebooks/study/v7_candidate/suite_cost.py 100 DIR   # whole runs, DIR's suite

It measures what `practice-bench perf --only suite-cost --seconds PERCENT` measures (one run of
every game x method of each suite on seed 100, prefixes scaled to the whole suites, the two
alternating), with the candidate as its sweep ran it (suite.json here) in place of the shipped
quick suite (or the suite of the results directory DIR), and writes the figures with the
machine and the prefix into that folder.
"""

from __future__ import annotations

import json
import sys
from datetime import date
from pathlib import Path

from practice_bench.leaderboard.machine import machine
from practice_bench.perf.suite_cost import figures, measure
from practice_bench.results import read_suite_record
from practice_bench.suites import Suite

HERE = Path(__file__).parent


def main() -> None:
    percent = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0
    folder = Path(sys.argv[2]) if len(sys.argv) > 2 else HERE
    candidate = Suite.from_dict(read_suite_record(folder)["suite"])
    made_figures = figures(measure(percent, candidate.validate()), percent)
    host = machine()
    made = {
        "machine": f"{host['cpu_model']}, {host['torch_capability']}",
        "measured": date.today().isoformat(),
        "seconds": percent,
        **{
            figure.key: round(figure.value, 4)
            for figure in made_figures
            if figure.value is not None
        },
    }
    target = folder / "suite_cost.json"
    target.write_text(json.dumps(made, indent=2) + "\n")
    print(json.dumps(made, indent=2))


if __name__ == "__main__":
    main()
