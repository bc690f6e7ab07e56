"""The corridor's table: each method's mean match return over a range of matches, per seed.

The corridor notes' table (docs/study/log/2026-12-13-corridor.md) reports matches 160-199 of the
200 (the last fifth, where the paper's figure has levelled off)::

    practice-bench experiment corridor-finals DIR --first 160 --last 199 --out curves.png
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from practice_bench.plots import plot_learning_curves


def final_scores(results: pd.DataFrame, first: int = 160, last: int = 199) -> pd.DataFrame:
    """Per game and method: each seed's mean match return over matches ``first``..``last``
    (inclusive), then the mean, standard error and per-seed values over seeds."""
    window = results[(results["match"] >= first) & (results["match"] <= last)]
    if window.empty:
        raise ValueError(f"no matches between {first} and {last} in the results")
    per_seed = window.groupby(["game", "method", "seed"])["match_return"].mean()
    rows = []
    for (game, method), scores in per_seed.groupby(["game", "method"]):
        values = scores.to_numpy()
        sem = values.std(ddof=1) / np.sqrt(len(values)) if len(values) > 1 else float("nan")
        rows.append(
            {
                "game": game,
                "method": method,
                "mean": values.mean(),
                "sem": sem,
                "seeds": len(values),
                "per_seed": np.round(values, 3).tolist(),
            }
        )
    return pd.DataFrame(rows)


def print_finals(
    results_dir: Path,
    out: Path,
    x: str = "match",
    window: int = 1,
    first: int = 160,
    last: int = 199,
) -> list[str]:
    """The lines the command prints: each method's final scores, then the figure written."""
    from practice_bench.results import load_results

    results = load_results(results_dir)
    lines = [
        f"{row.game} {row.method:14s} matches {first}-{last}: {row.mean:.2f} ± {row.sem:.2f} "
        f"(s.e., {row.seeds} seeds) per seed {row.per_seed}"
        for row in final_scores(results, first, last).itertuples()
    ]
    lines.append(f"wrote {plot_learning_curves(results, out, x=x, window=window)}")
    return lines
