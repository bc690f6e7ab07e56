"""Learning curves from a ``load_results`` DataFrame: mean and standard error over seeds.

``learning_curves(results)`` is the table behind the plots (one row per game x method x point);
``plot_learning_curves(results, path)`` draws the paper's figure, match return against matches (or
against total env steps), one panel per game, one colour per method, standard-error shading;
``plot_game(results, game, paths)`` is the report's figure of one game, against matches and
against total env steps side by side.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from practice_bench.games.aec_env import check_int

X_AXES = ("match", "env_steps")
# The order methods are listed and drawn in: the baseline first, the paper's method last.
METHOD_ORDER = (
    "match_only",
    "extra_matches",
    "random_reward",
    "reward_prediction",
    "meta_gradient",
)
# Fixed colours per method, so that every figure of the benchmark reads the same way.
METHOD_COLOURS = {
    "match_only": "tab:blue",
    "meta_gradient": "tab:red",
    "random_reward": "tab:green",
    "reward_prediction": "black",
    "extra_matches": "tab:purple",
}
# Colours for every other method or variant: none of the built-ins', each picked by a digest of
# the label alone, so that a label keeps its colour in every figure whatever else is drawn.
OTHER_COLOURS = (
    "tab:orange",
    "tab:brown",
    "tab:pink",
    "tab:olive",
    "tab:cyan",
    "tab:gray",
    "gold",
    "navy",
    "teal",
    "maroon",
    "lime",
    "indigo",
    "salmon",
    "darkkhaki",
    "orchid",
    "sienna",
)
# Line styles for other methods, by another part of the digest: two labels that draw the same
# colour (1 in 16) still differ in 3 of 4 cases, without depending on each other.
OTHER_LINESTYLES = ("solid", "dashed", "dashdot", "dotted")


def method_look(method: str) -> tuple[str, str]:
    """A method's colour and line style: the built-ins' own (solid), others by their label's
    digest, a function of the label alone."""
    if method in METHOD_COLOURS:
        return METHOD_COLOURS[method], "solid"
    digest = int(hashlib.sha256(method.encode()).hexdigest(), 16)
    colour = OTHER_COLOURS[digest % len(OTHER_COLOURS)]
    return colour, OTHER_LINESTYLES[(digest // len(OTHER_COLOURS)) % len(OTHER_LINESTYLES)]


def method_colours(methods: Sequence[str]) -> dict[str, str]:
    """A colour for each method (:func:`method_look`), the same in every figure."""
    return {method: method_look(method)[0] for method in methods}


# Dates and random ids left out, so that a figure made again from the same results is the same
# file, byte for byte (matplotlib stamps SVG and PDF with the time and salts SVG ids randomly).
REPRODUCIBLE_METADATA = {"svg": {"Date": None}, "pdf": {"CreationDate": None}}


def save_figure(figure: Any, path: Path) -> Path:
    """Write a matplotlib figure atomically (results.atomic_write): never half a file, and the
    same bytes for the same figure (:data:`REPRODUCIBLE_METADATA`)."""
    import matplotlib

    from practice_bench.results import atomic_write

    path = Path(path)
    form = path.suffix.lstrip(".") or "png"
    metadata = REPRODUCIBLE_METADATA.get(form)

    def write(temporary: Any) -> None:
        with matplotlib.rc_context({"svg.hashsalt": "practice-bench"}):
            figure.savefig(temporary, dpi=120, format=form, metadata=metadata)

    atomic_write(path, write)
    return path


def learning_curves(
    results: pd.DataFrame, x: str = "match", window: int = 1, points: int = 200
) -> pd.DataFrame:
    """Mean and standard error over seeds of each run's match return, per game and method.

    Args:
        results: a ``load_results`` DataFrame.
        x: "match" (the curve at every match index) or "env_steps" (each seed's curve
            interpolated onto ``points`` evenly spaced total env steps, up to the smallest total
            any seed of that game and method reached, so no seed is extrapolated).
        window: each run's match return is first averaged over its last ``window`` matches (a
            trailing moving average; 1 leaves it as it is).

    Returns columns game, method, x (named as ``x``), mean, sem (standard error; NaN with one
    seed), seeds.
    """
    if x not in X_AXES:
        raise ValueError(f"x={x!r} is not allowed; choose one of {X_AXES}")
    check_int("window", window, 1)
    missing = {"game", "method", "seed", "match", "match_return", "env_steps"} - set(results)
    if missing:
        raise ValueError(f"results lack the columns {sorted(missing)}; pass load_results(DIR)")
    rows = []
    for (game, method), group in results.groupby(["game", "method"], sort=True):
        curves = []
        for _, run in group.sort_values("match").groupby("seed"):
            smoothed = run["match_return"].rolling(window, min_periods=1).mean().to_numpy()
            curves.append((run[x].to_numpy(dtype=float), smoothed))
        if x == "match":
            length = min(len(c[0]) for c in curves)
            grid = curves[0][0][:length]
            values = np.stack([c[1][:length] for c in curves])
        else:
            end = min(c[0][-1] for c in curves)
            grid = np.linspace(max(c[0][0] for c in curves), end, points)
            values = np.stack([np.interp(grid, steps, ys) for steps, ys in curves])
        seeds = values.shape[0]
        sem = (
            values.std(axis=0, ddof=1) / np.sqrt(seeds) if seeds > 1 else np.full(len(grid), np.nan)
        )
        rows.append(
            pd.DataFrame(
                {
                    "game": game,
                    "method": method,
                    x: grid,
                    "mean": values.mean(axis=0),
                    "sem": sem,
                    "seeds": seeds,
                }
            )
        )
    return pd.concat(rows, ignore_index=True)


def _draw_curves(
    axis: Any, curves: pd.DataFrame, x: str, methods: Sequence[str], window: int
) -> None:
    """One panel: each method's mean curve over seeds, shaded ± one standard error."""
    for method in methods:
        curve = curves[curves["method"] == method]
        if curve.empty:
            continue
        colour, style = method_look(method)
        seeds = int(curve["seeds"].iloc[0])
        label = f"{method} ({seeds} seeds)"
        axis.plot(curve[x], curve["mean"], color=colour, linestyle=style, label=label)
        low, high = curve["mean"] - curve["sem"], curve["mean"] + curve["sem"]
        axis.fill_between(curve[x], low, high, color=colour, alpha=0.2, linewidth=0)
    axis.set_xlabel({"match": "matches", "env_steps": "time steps (practice + match)"}[x])
    smoothing = f", mean of the last {window} matches" if window > 1 else ""
    axis.set_ylabel(f"match return{smoothing}")
    axis.grid(alpha=0.3)


def plot_learning_curves(
    results: pd.DataFrame,
    path: str | Path,
    x: str = "match",
    window: int = 1,
    methods: Sequence[str] | None = None,
    title: str | None = None,
) -> Path:
    """Draw match return vs ``x`` (mean ± standard error over seeds) per game; save a PNG/SVG.

    ``methods`` picks and orders the methods drawn (default: all). The file type follows the
    suffix of ``path``.
    """
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    curves = learning_curves(results, x=x, window=window)
    chosen = list(methods) if methods is not None else sorted(curves["method"].unique())
    unknown = sorted(set(chosen) - set(curves["method"]))
    if unknown:
        raise ValueError(
            f"methods {unknown} are not in the results: {sorted(curves['method'].unique())}"
        )
    games = sorted(curves["game"].unique())
    figure, axes = plt.subplots(1, len(games), figsize=(6.4 * len(games), 4.2), squeeze=False)
    for axis, game in zip(axes[0], games, strict=True):
        _draw_curves(axis, curves[curves["game"] == game], x, chosen, window)
        axis.set_title(title or game)
        axis.legend(loc="lower right")
    figure.tight_layout()
    path = save_figure(figure, Path(path))
    plt.close(figure)
    return path


def method_order(methods: Sequence[str]) -> list[str]:
    """``methods`` in METHOD_ORDER, any others after them by name."""
    known = [method for method in METHOD_ORDER if method in methods]
    return known + sorted(set(methods) - set(known))


def default_window(results: pd.DataFrame) -> int:
    """The smoothing window of a game's figure: a tenth of its shortest run's matches."""
    matches = results.groupby(["game", "method", "seed"])["match"].count().min()
    return max(1, int(matches) // 10)


def plot_game(
    results: pd.DataFrame,
    game: str,
    paths: Sequence[str | Path],
    window: int = 1,
    methods: Sequence[str] | None = None,
) -> list[Path]:
    """The paper's figure for one game: match return vs matches (left) and vs total env steps,
    practice + match (right); mean over seeds with standard-error shading, one colour per method.

    Each of ``paths`` gets the same figure (its suffix sets the type: .png, .svg).
    """
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    mine = results[results["game"] == game]
    if mine.empty:
        raise ValueError(f"no results for game {game!r}; games: {sorted(results['game'].unique())}")
    order = list(methods) if methods is not None else method_order(list(mine["method"].unique()))
    figure, axes = plt.subplots(1, 2, figsize=(12.8, 4.4), squeeze=False)
    for axis, x in zip(axes[0], X_AXES, strict=True):
        _draw_curves(axis, learning_curves(mine, x=x, window=window), x, order, window)
    axes[0][0].legend(loc="best", fontsize="small")
    env_id = mine["env_id"].iloc[0] if "env_id" in mine else game
    figure.suptitle(f"{env_id}: mean over seeds ± standard error")
    figure.tight_layout()
    written = [save_figure(figure, path) for path in map(Path, paths)]
    plt.close(figure)
    return written
