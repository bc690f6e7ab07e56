"""The smoke suite: tiny budgets, seconds a run, for tests of the harness and every method."""

from __future__ import annotations

from practice_bench.schedule import Budget, EnvConfig, Schedule

from .model import ALL_METHODS, GameEntry, Suite
from .released import _anchored
from .schedules import (
    _corridor,
)


def suite() -> Suite:
    """Tiny budgets so that a run takes seconds: for tests of the harness and of every method."""
    a2c = {"num_envs": 2, "n_steps": 5}
    small_buffer = {"buffer_size": 64, "batch_size": 16}
    return Suite(
        name="smoke",
        # 2: the games' ids became *_v1 (PettingZoo agent names); 3: score anchors.
        version=3,
        description="seconds per run, for tests: every game and method on tiny budgets",
        games=_anchored(
            "smoke",
            {
                "corridor": _corridor(6),
                "pong": GameEntry(
                    Schedule(
                        match_env=EnvConfig(
                            "pong", {"variant": "match", "obs_type": "features", "points_to_win": 1}
                        ),
                        practice_env=EnvConfig(
                            "pong",
                            {"variant": "practice", "obs_type": "features", "max_cycles": 40},
                        ),
                        matches=3,
                        practice_after=Budget(40, "steps"),
                    ),
                    learner="a2c",
                    learner_options=a2c,
                    method_options={"meta_gradient": small_buffer},
                ),
                "pacman": GameEntry(
                    Schedule(
                        match_env=EnvConfig(
                            "pacman",
                            {
                                "variant": "match",
                                "obs_type": "features",
                                "layout": "small",
                                "max_cycles": 30,
                            },
                        ),
                        practice_env=EnvConfig(
                            "pacman",
                            {
                                "variant": "practice",
                                "obs_type": "features",
                                "layout": "small",
                                "max_cycles": 20,
                            },
                        ),
                        matches=3,
                        practice_after=Budget(1, "episodes"),
                    ),
                    learner="a2c",
                    learner_options=a2c,
                    method_options={"meta_gradient": small_buffer},
                ),
            },
        ),
        methods=ALL_METHODS,
        seeds=(0, 1),
    )
