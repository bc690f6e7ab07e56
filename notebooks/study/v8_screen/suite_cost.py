"""The side-by-side cost of a candidate quick suite against version 6 (issue 34's measure,
`practice-bench perf --only suite-cost`'s runs) for a candidate that is not the shipped suite.

    python notebooks/study/v8_screen/suite_cost.py 'CHANGES' OUT.json [PERCENT]

CHANGES maps games to trial.py's changes (``{"pong": {"base": "quick", ...}, ...}``); games it
leaves out are the current quick suite's. The candidate is called version 8. Writes the
benchmark's figures, the machine, the date and the changes to OUT.json.
"""

from __future__ import annotations

import dataclasses
import datetime
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parents[1] / "v7_screen"))

from trial import changed_entry

from practice_bench.leaderboard.machine import machine
from practice_bench.perf.suite_cost import figures, measure
from practice_bench.suites.quick import suite as quick_suite


def main() -> None:
    changes = json.loads(sys.argv[1])
    out = Path(sys.argv[2])
    percent = float(sys.argv[3]) if len(sys.argv) > 3 else 100.0
    quick = quick_suite()
    games = {
        game: changed_entry(game, {"base": "quick", **changes[game]}) if game in changes else entry
        for game, entry in quick.games.items()
    }
    candidate = dataclasses.replace(quick, games=games, version=8)
    measured = measure(percent, candidate)
    host = machine()
    record = {
        "machine": f"{host['cpu_model']} ({host['torch_capability']})",
        "measured": datetime.date.today().isoformat(),
        "seconds": percent,
        "changes": changes,
        **{figure.key: figure.value for figure in figures(measured, percent)},
    }
    out.write_text(json.dumps(record, indent=1) + "\n")
    print(json.dumps(record, indent=1))


if __name__ == "__main__":
    main()
