"""The paper suite: the paper's setting, on pixels (a GPU or a cluster)."""

from __future__ import annotations

from .model import ALL_METHODS, GameEntry, Suite
from .released import _anchored
from .schedules import (
    paper_schedule,
)


def suite() -> Suite:
    """The paper's setting: its schedules (paper_schedule: pixels, 3,000 practice steps
    after every Pong match, 3 practice episodes of 100 steps after every PacMan match), A2C with
    baselines' defaults, the Appendix's replay buffers for the meta-gradient, 10 seeds."""
    return Suite(
        name="paper",
        # 2: the games' ids became *_v1 (PettingZoo agent names); 3: score anchors.
        version=3,
        description="the paper's setting: pixels, its schedules and buffers, 10 seeds (a GPU)",
        games=_anchored(
            "paper",
            {
                "corridor": GameEntry(paper_schedule("corridor"), learner="reinforce"),
                "pong": GameEntry(
                    paper_schedule("pong"),
                    learner="a2c",
                    method_options={"meta_gradient": {"buffer_size": 12000, "batch_size": 1000}},
                ),
                "pacman": GameEntry(
                    paper_schedule("pacman"),
                    learner="a2c",
                    method_options={"meta_gradient": {"buffer_size": 4000, "batch_size": 1000}},
                ),
            },
        ),
        methods=ALL_METHODS,
        seeds=tuple(range(10)),
    )
