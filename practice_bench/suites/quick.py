"""The quick suite: the paper's schedules on features, with shorter runs, for a CPU
(``make bench``)."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from practice_bench.schedule import Budget

from .model import ALL_METHODS, GameEntry, Suite
from .released import _anchored
from .schedules import (
    SCALED_PRACTICE_REWARDS,
    _corridor,
    _features,
    paper_schedule,
)

# The quick suite's budgets, in one place because they are calibrated on the 2-core machine: the
# whole suite of version 3 finished within 60 minutes with --workers 2 (version 4's PacMan
# learner makes more updates a match and takes longer), and match_only must clearly learn in
# every game. First estimates, from A2C match_only on features with baselines' defaults (16
# envs): Pong (21 points) rises from -19 to about +5 in 640 matches, PacMan (medium maze) from
# -476 to about -440 by 5,000 matches and little more in the next 5,000.
QUICK_BUDGETS: Mapping[str, Mapping[str, int]] = MappingProxyType(
    {
        "corridor": {"matches": 200},  # the paper's corridor run: seconds per run
        "pong": {"matches": 640, "practice_steps": 1000},  # the paper: 3,000 steps per match
        "pacman": {"matches": 5000, "practice_episodes": 1},  # the paper: 3 episodes of 100
    }
)


# The quick suite's learner settings where they depart from baselines' A2C, each chosen on tuning
# seeds 100-109 (docs/study/log/2026-12-16-pacman-tuning.md has every setting tried and its
# figure): PacMan's grid centred on pacman and cropped, 2 env copies, rewards scaled by 1/100
# before the paper's clip, 2e-3, λ-returns over 32-step windows with 4 clipped passes on each,
# entropy bonus 0.002; since version 6 a trunk of two 3x3 conv layers (16 channels) over the grid
# before one 64-unit layer, the only setting tried whose every tuning seed left the early-death
# plateau.
# Every method learns with them.
QUICK_LEARNER_OPTIONS: Mapping[str, Mapping[str, Any]] = MappingProxyType(
    {
        "pacman": {
            "entropy_coefficient": 0.002,
            "gae_lambda": 0.95,
            "grid_centre": 3,
            "grid_conv": [16, 16],
            "grid_window": [5, 9],
            "hidden_sizes": [64],
            "learning_rate": 0.002,
            "match_epochs": 4,
            "n_steps": 32,
            "num_envs": 2,
            "reward_scale": 0.01,
        },
    }
)


def suite() -> Suite:
    """The paper's schedules on features, with shorter runs and less practice per match."""
    pong, pacman = QUICK_BUDGETS["pong"], QUICK_BUDGETS["pacman"]
    return Suite(
        name="quick",
        # 2: the games' ids became *_v1 (PettingZoo agent names); 3: score anchors; 4: PacMan's
        # A2C settings (QUICK_LEARNER_OPTIONS); 5: meta_gradient's and random_reward's practice
        # rewards scaled to the match rewards (SCALED_PRACTICE_REWARDS), in Pong and PacMan;
        # 6: PacMan's A2C has a conv trunk over the feature grid (QUICK_LEARNER_OPTIONS).
        version=6,
        description="a CPU: features, budgets for make bench on 2 cores with --workers 2",
        games=_anchored(
            "quick",
            {
                "corridor": _corridor(QUICK_BUDGETS["corridor"]["matches"]),
                "pong": GameEntry(
                    _features(
                        paper_schedule("pong"),
                        matches=pong["matches"],
                        practice_after=Budget(pong["practice_steps"], "steps"),
                    ),
                    learner="a2c",
                    method_options=SCALED_PRACTICE_REWARDS,
                ),
                "pacman": GameEntry(
                    _features(
                        paper_schedule("pacman"),
                        matches=pacman["matches"],
                        practice_after=Budget(pacman["practice_episodes"], "episodes"),
                    ),
                    learner="a2c",
                    learner_options=QUICK_LEARNER_OPTIONS["pacman"],
                    method_options=SCALED_PRACTICE_REWARDS,
                ),
            },
        ),
        methods=ALL_METHODS,
        seeds=(0, 1, 2, 3, 4),
    )
