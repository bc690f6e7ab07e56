"""The quick suite: the paper's schedules on features, with shorter runs, for a CPU
(``make bench``)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from practice_bench.schedule import Budget, EnvConfig

from .model import ALL_METHODS, GameEntry, Suite
from .released import _anchored
from .schedules import PRACTICE_REWARD_SCALE, _corridor, _features, paper_schedule

# The quick suite's budgets (version 7), chosen for cost on tuning seeds 100-104
# (notebooks/study/v7_screen/README.md): Pong's match_only rises past halfway from the random to
# the reference player in 400 matches with 250 wall steps after each; PacMan's learner on
# direction features does in 5,000 matches with a practice episode of 50 cycles after each (the
# paper: 3,000 Pong steps, 3 PacMan episodes of 100 cycles).
QUICK_BUDGETS: Mapping[str, Mapping[str, int]] = MappingProxyType(
    {
        "corridor": {"matches": 200},  # the paper's corridor run: seconds per run
        "pong": {"matches": 400, "practice_steps": 250},
        "pacman": {"matches": 5000, "practice_episodes": 1, "practice_cycles": 50},
    }
)

# The quick suite's learner settings where they depart from the learners' defaults. PacMan's A2C
# (version 7) reads pacman_v1's 22 direction features through a 64-64 MLP, 8 env copies with
# 16-step windows, γ 0.95, rewards scaled by 1/100 before the paper's clip, λ-returns with 4
# clipped passes on each window, entropy bonus 0.002 (notebooks/study/v7_screen/README.md). The
# learning rate of every game was then chosen by match_only's sweep on tuning seeds 100-104
# (notebooks/study/v7_directions/README.md has every setting tried and its score).
QUICK_LEARNER_OPTIONS: Mapping[str, Mapping[str, Any]] = MappingProxyType(
    {
        "corridor": {"learning_rate": 0.01},
        "pong": {"learning_rate": 0.0028},
        "pacman": {
            "discount": 0.95,
            "entropy_coefficient": 0.002,
            "gae_lambda": 0.95,
            "hidden_sizes": [64, 64],
            "learning_rate": 0.0057,
            "match_epochs": 4,
            "n_steps": 16,
            "num_envs": 8,
            "reward_scale": 0.01,
        },
    }
)

# Each practice method's own key option (version 7), chosen by a sweep of as many settings as
# match_only's learner sweep, on the same tuning seeds (notebooks/study/v7_directions/README.md):
# random_reward's reward scale, meta_gradient's η step size (over practice rewards scaled by
# PRACTICE_REWARD_SCALE in Pong and PacMan) and reward_prediction's predictor step size.
# PacMan's η step replays 250 samples, not 1,000, and records its diagnostics every 50 steps,
# not 10: they were two thirds of its cost.
QUICK_METHOD_OPTIONS: Mapping[str, Mapping[str, Mapping[str, Any]]] = MappingProxyType(
    {
        "corridor": {
            "meta_gradient": {"learning_rate": 0.03},
            "random_reward": {"reward_scale": 0.003},
            "reward_prediction": {"learning_rate": 0.001},
        },
        "pong": {
            "meta_gradient": {"learning_rate": 0.00023, "reward_scale": PRACTICE_REWARD_SCALE},
            "random_reward": {"reward_scale": 0.003},
            "reward_prediction": {"learning_rate": 0.003},
        },
        "pacman": {
            "meta_gradient": {
                "batch_size": 250,
                "diagnostics_every": 50,
                "learning_rate": 0.0007,
                "reward_scale": PRACTICE_REWARD_SCALE,
            },
            "random_reward": {"reward_scale": 0.003},
            "reward_prediction": {"learning_rate": 0.001},
        },
    }
)


def suite() -> Suite:
    """The paper's schedules on features, with shorter runs, less practice per match and
    learners chosen for cost."""
    pong, pacman = QUICK_BUDGETS["pong"], QUICK_BUDGETS["pacman"]
    pacman_schedule = _features(
        paper_schedule("pacman"),
        obs_type="directions",
        matches=pacman["matches"],
        practice_after=Budget(pacman["practice_episodes"], "episodes"),
    )
    practice = pacman_schedule.practice_env
    pacman_schedule = pacman_schedule.replace(
        practice_env=EnvConfig(
            practice.game, {**practice.kwargs, "max_cycles": pacman["practice_cycles"]}
        )
    )
    return Suite(
        name="quick",
        # 2: the games' ids became *_v1 (PettingZoo agent names); 3: score anchors; 4: PacMan's
        # A2C settings (QUICK_LEARNER_OPTIONS); 5: meta_gradient's and random_reward's practice
        # rewards scaled to the match rewards, in Pong and PacMan; 6: PacMan's A2C has a conv
        # trunk over the feature grid; 7: designed for cost (QUICK_BUDGETS, PacMan on direction
        # features, QUICK_LEARNER_OPTIONS, QUICK_METHOD_OPTIONS).
        version=7,
        description="a CPU: features, budgets for make bench on 2 cores with --workers 2",
        games=_anchored(
            "quick",
            {
                "corridor": dataclasses.replace(
                    _corridor(QUICK_BUDGETS["corridor"]["matches"]),
                    learner_options=QUICK_LEARNER_OPTIONS["corridor"],
                    method_options=QUICK_METHOD_OPTIONS["corridor"],
                ),
                "pong": GameEntry(
                    _features(
                        paper_schedule("pong"),
                        matches=pong["matches"],
                        practice_after=Budget(pong["practice_steps"], "steps"),
                    ),
                    learner="a2c",
                    learner_options=QUICK_LEARNER_OPTIONS["pong"],
                    method_options=QUICK_METHOD_OPTIONS["pong"],
                ),
                "pacman": GameEntry(
                    pacman_schedule,
                    learner="a2c",
                    learner_options=QUICK_LEARNER_OPTIONS["pacman"],
                    method_options=QUICK_METHOD_OPTIONS["pacman"],
                ),
            },
        ),
        methods=ALL_METHODS,
        seeds=(0, 1, 2, 3, 4),
    )
