"""Writes rliable_pin.json: rliable's own estimates on a fixed data set, which
tests/leaderboard/test_rliable_pin.py compares practice_bench.bootstrap with.

Not run by the tests (rliable 1.2 does not import with pandas 3, which the project pins). Run it
in a throwaway environment:

    python3 -m venv /tmp/rliable-venv
    /tmp/rliable-venv/bin/pip install "rliable==1.2.0" "pandas<3"
    /tmp/rliable-venv/bin/python tests/leaderboard/data/make_rliable_pin.py
"""

from __future__ import annotations

import json
import platform
from importlib.metadata import version
from pathlib import Path

import numpy as np
from rliable import library as rly
from rliable import metrics

AGGREGATE_REPS, IMPROVEMENT_REPS = 50_000, 10_000
# Runs x tasks per method: scores rounded to 0.01 so that runs tie across methods (ties count
# half in the probability of improvement), one method with more runs than the others.
SHAPES = {"a": (5, 3), "b": (5, 3), "c": (5, 3), "d": (8, 3)}
PAIRS = (("a", "b"), ("b", "a"), ("a", "c"), ("c", "b"), ("d", "a"), ("a", "a"))


def scores() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(2020)
    made = {}
    for position, (name, shape) in enumerate(SHAPES.items()):
        centre = np.array([0.1, 0.5, 0.8]) + 0.1 * position
        made[name] = np.round(centre + rng.normal(0.0, 0.3, size=shape), 2)
    return made


def main() -> None:
    data = scores()
    aggregate = {}
    for position, (name, matrix) in enumerate(data.items()):
        seed = position  # rliable's RandomState, one per method
        point, interval = rly.get_interval_estimates(
            {name: matrix},
            lambda x: np.array([metrics.aggregate_iqm(x), metrics.aggregate_mean(x)]),
            reps=AGGREGATE_REPS,
            random_state=np.random.RandomState(seed),
        )
        aggregate[name] = {
            "seed": seed,
            "iqm": float(point[name][0]),
            "mean": float(point[name][1]),
            "iqm_interval": [float(v) for v in interval[name][:, 0]],
            "mean_interval": [float(v) for v in interval[name][:, 1]],
        }
    improvement = {}
    for position, (x, y) in enumerate(PAIRS):
        seed = 100 + position
        point, interval = rly.get_interval_estimates(
            {"pair": [data[x], data[y]]},
            metrics.probability_of_improvement,
            reps=IMPROVEMENT_REPS,
            random_state=np.random.RandomState(seed),
        )
        improvement[f"{x}>{y}"] = {
            "x": x,
            "y": y,
            "seed": seed,
            "value": float(point["pair"]),
            "interval": [float(v) for v in np.ravel(interval["pair"])],
        }
    record = {
        "made_by": "tests/leaderboard/data/make_rliable_pin.py",
        "versions": {
            package: version(package) for package in ("rliable", "arch", "numpy", "scipy", "pandas")
        }
        | {"python": platform.python_version()},
        "reps": {"aggregate": AGGREGATE_REPS, "improvement": IMPROVEMENT_REPS},
        "confidence": 0.95,
        "method": "percentile",
        "scores": {name: matrix.tolist() for name, matrix in data.items()},
        "aggregate": aggregate,
        "improvement": improvement,
    }
    path = Path(__file__).with_name("rliable_pin.json")
    path.write_text(json.dumps(record, indent=1) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
