"""The repro suite: the reproduction study's frozen settings (docs/study/index.md)."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from .model import ALL_METHODS, GameEntry, Suite
from .released import _anchored
from .schedules import (
    SCALED_PRACTICE_REWARDS,
    _features,
    paper_schedule,
)

# The reproduction study's settings, each chosen on tuning seeds (docs/study/index.md,
# which has the tables): Pong's learning rate is match_only's best of 3.5e-4, 7e-4 and 1.4e-3
# (seeds 100-104) and every method learns at it; the practice rewards of meta_gradient and of its
# untrained twin random_reward are scaled to the size of the match values (seeds 100-109);
# PacMan's A2C is issue 15's best match_only setting (seeds 100-102), and its practice rewards
# take Pong's scale, untuned; the corridor's REINFORCE is the paper's learner taken literally.
REPRO_LEARNER_OPTIONS: Mapping[str, Mapping[str, Any]] = MappingProxyType(
    {
        "pong": {"learning_rate": 0.0014},
        "pacman": {
            "grid_centre": 3,
            "grid_window": [5, 9],
            "learning_rate": 0.002,
            "n_steps": 10,
            "num_envs": 2,
            "reward_scale": 0.01,
        },
        "corridor": {"entropy_coefficient": 0.0, "scale_observations": False},
    }
)


REPRO_METHODS = (*ALL_METHODS, "zero_reward", "oracle_reward")
# Matches a run: the quick suite's up to version 6, when the study was frozen.
REPRO_MATCHES: Mapping[str, int] = MappingProxyType({"corridor": 200, "pong": 640, "pacman": 5000})


def suite() -> Suite:
    """The quick suite's games on features with the paper's practice budgets (3,000 Pong steps
    and 3 PacMan episodes after every match) and the study's tuned settings
    (REPRO_LEARNER_OPTIONS, SCALED_PRACTICE_REWARDS)."""
    matches = REPRO_MATCHES
    return Suite(
        name="repro",
        version=1,
        description=(
            "the reproduction study, frozen: features, the paper's practice budgets, settings "
            "tuned on seeds 100-109, evaluation seeds 0-9 (hours on 2 cores; resumable)"
        ),
        games=_anchored(
            "repro",
            {
                "corridor": GameEntry(
                    paper_schedule("corridor", matches["corridor"]),
                    learner="reinforce",
                    learner_options=REPRO_LEARNER_OPTIONS["corridor"],
                ),
                "pong": GameEntry(
                    _features(paper_schedule("pong"), matches=matches["pong"]),
                    learner="a2c",
                    learner_options=REPRO_LEARNER_OPTIONS["pong"],
                    method_options=SCALED_PRACTICE_REWARDS,
                ),
                "pacman": GameEntry(
                    _features(paper_schedule("pacman"), matches=matches["pacman"]),
                    learner="a2c",
                    learner_options=REPRO_LEARNER_OPTIONS["pacman"],
                    method_options=SCALED_PRACTICE_REWARDS,
                ),
            },
        ),
        methods=REPRO_METHODS,
        seeds=tuple(range(10)),
    )
