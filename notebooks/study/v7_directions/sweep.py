"""Quick v7's second tuning sweep (issue 34): PacMan on direction features, on tuning seeds
100-104 only.

    python notebooks/study/v7_directions/sweep.py learner    # match_only's learner sweep
    python notebooks/study/v7_directions/sweep.py methods    # every practice method's own
    python notebooks/study/v7_directions/sweep.py table      # the settings tried, their scores
    python notebooks/study/v7_directions/sweep.py chosen     # the chosen settings, as JSON

The rules are the first sweep's (../v7_tuning/sweep.py, whose code runs this one): match_only
sweeps three learning rates a game, then every practice method three values of its own key
option on the rate match_only chose; a setting's score is the mean normalised final over the
seeds. The corridor and Pong keep the first candidate's settings, so their runs on seeds 100-102
are the first sweep's (copied into runs.jsonl, each line as it was written) and only seeds 103
and 104 are new; PacMan's candidate is new, and every one of its runs is.
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE.parent / "v7_tuning"))
from sweep import CANDIDATE, LEARNER_SWEEP, METHOD_SWEEPS, Plan, main  # noqa: E402

# PacMan on the 22 direction features (pacman_v1's obs_type="directions") in its matches and its
# practice, through A2C's plain MLP (no grid trunk), γ 0.95, for 5,000 matches: chosen on tuning
# seeds 100-104 by the screen in ../v7_screen/ (trials.jsonl, names dir_*), since the grid
# learners cheap enough for the suite ended halfway on no more than three seeds of five.
PACMAN = {
    **CANDIDATE["pacman"],
    "learner": {
        "grid_conv": [],
        "grid_centre": None,
        "grid_window": None,
        "hidden_sizes": [64, 64],
        "num_envs": 8,
        "n_steps": 16,
        "discount": 0.95,
    },
    "both_envs": {"obs_type": "directions"},
    "matches": 5000,
}

PLAN = Plan(
    runs=HERE / "runs.jsonl",
    seeds=(100, 101, 102, 103, 104),
    candidate={**CANDIDATE, "pacman": PACMAN},
    learner_sweep={
        **LEARNER_SWEEP,
        "pacman": [{"learning_rate": rate} for rate in (0.0057, 0.008, 0.0113)],
    },
    method_sweeps=METHOD_SWEEPS,
    anchor_seeds=(100, 101, 102),  # the first sweep's, so that its copied runs read alike
)

if __name__ == "__main__":
    main(PLAN)
