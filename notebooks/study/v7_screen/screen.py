"""Cost screen of candidate PacMan settings for quick v7 against v6, on prefixes of seed 100.

    python notebooks/study/v7_screen/screen.py 2 match_only,meta_gradient [candidates]

prints, per method and candidate, the CPU seconds of the run's first block and the mean of the
others over the first 2 % of its blocks (practice_bench/perf/suite_cost.py's prefix runs).
"""

from __future__ import annotations

import dataclasses
import sys
from typing import Any

from practice_bench.perf import suite_cost
from practice_bench.schedule import EnvConfig

V6 = suite_cost.released_v6()
PACMAN = V6.games["pacman"]
SMALLER_REPLAY = {"batch_size": 250, "diagnostics_every": 50}


def candidate(
    learner: dict[str, Any] | None = None,
    meta: dict[str, Any] | None = None,
    layout: str | None = None,
    window: list[int] | None = None,
) -> Any:
    """Quick v6 with PacMan's learner options, meta_gradient's options or the maze changed."""
    options = {**PACMAN.learner_options, **(learner or {})}
    if window is not None:
        options["grid_window"] = window
    methods = {name: dict(values) for name, values in PACMAN.method_options.items()}
    if meta:
        methods["meta_gradient"] = {**methods.get("meta_gradient", {}), **meta}
    schedule = PACMAN.schedule
    if layout:
        schedule = schedule.replace(
            match_env=EnvConfig("pacman", {**schedule.match_env.kwargs, "layout": layout}),
            practice_env=EnvConfig("pacman", {**schedule.practice_env.kwargs, "layout": layout}),
        )
    entry = dataclasses.replace(
        PACMAN, schedule=schedule, learner_options=options, method_options=methods
    )
    return dataclasses.replace(V6, games={**V6.games, "pacman": entry})


CANDIDATES = {
    "v6": V6,
    "mlp": candidate({"grid_conv": []}),
    "conv8": candidate({"grid_conv": [8]}),
    "mlp_b250_e2": candidate({"grid_conv": [], "match_epochs": 2}, SMALLER_REPLAY),
    "small_mlp": candidate({"grid_conv": []}, SMALLER_REPLAY, layout="small", window=[3, 6]),
    "small_conv": candidate({}, SMALLER_REPLAY, layout="small", window=[3, 6]),
    "mlp128": candidate({"grid_conv": [], "hidden_sizes": [128]}),
    "mlp_lr4e3": candidate({"grid_conv": [], "learning_rate": 0.004}),
}


def main() -> None:
    percent = float(sys.argv[1])
    methods = sys.argv[2].split(",")
    names = sys.argv[3].split(",") if len(sys.argv) > 3 else list(CANDIDATES)
    for method in methods:
        for name in names:
            measured = suite_cost.run_prefix(CANDIDATES[name], "pacman", method, percent)
            per_block = measured["rest"] / (measured["played"] - 1)
            print(
                f"{method:14s} {name:12s} first {measured['first']:.2f} s, "
                f"{per_block * 1000:.0f} ms/block over {measured['played'] - 1} blocks",
                flush=True,
            )


if __name__ == "__main__":
    main()
