"""Quick v8's tuning sweep (issue 34), on tuning seeds 100-104 only.

    python notebooks/study/v8_tuning/sweep.py learner    # match_only's learner sweep
    python notebooks/study/v8_tuning/sweep.py methods    # every practice method's own
    python notebooks/study/v8_tuning/sweep.py table      # the settings tried, their scores
    python notebooks/study/v8_tuning/sweep.py chosen     # the chosen settings, as JSON

The rules are quick v7's (../v7_tuning/sweep.py, whose code runs this one): match_only sweeps
three learning rates a game, then every practice method three values of its own key option on
the rate match_only chose; extra_matches runs once; a setting's score is the mean normalised
final over the seeds (anchors on seeds 100-102, as v7's sweeps). The candidate is the released
version 7 (practice_bench/released/quick-v7.json) with match and practice updates in numpy
(A2C's numpy_match_updates and numpy_practice_updates), Pong at 320 matches and PacMan's
practice episode at 25 cycles (../v8_screen/README.md). The corridor is version 7's, unchanged,
so its runs are v7's sweep's (copied from ../v7_directions/runs.jsonl, each line as it was
written).
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE.parent / "v7_tuning"))
from sweep import METHOD_SWEEPS, Plan, main  # noqa: E402

NUMPY = {"numpy_match_updates": True, "numpy_practice_updates": True}
CANDIDATE = {
    "corridor": {"base": "v7"},
    "pong": {"base": "v7", "learner": NUMPY, "matches": 320},
    "pacman": {"base": "v7", "learner": NUMPY, "practice_env": {"max_cycles": 25}},
}

# match_only's learning rates in steps of √2 around version 7's choice (Pong's was the largest
# of its sweep, PacMan's the smallest); the corridor's are version 7's sweep's.
LEARNER_SWEEP = {
    "corridor": [{"learning_rate": rate} for rate in (0.007, 0.01, 0.014)],
    "pong": [{"learning_rate": rate} for rate in (0.002, 0.0028, 0.004)],
    "pacman": [{"learning_rate": rate} for rate in (0.004, 0.0057, 0.008)],
}

PLAN = Plan(
    runs=HERE / "runs.jsonl",
    seeds=(100, 101, 102, 103, 104),
    candidate=CANDIDATE,
    learner_sweep=LEARNER_SWEEP,
    method_sweeps=METHOD_SWEEPS,
    anchor_seeds=(100, 101, 102),
)

if __name__ == "__main__":
    main(PLAN)
