"""The leaderboard's figures, drawn from leaderboard.json's numbers and the entries' metrics.

* ``aggregate.svg``: interval plots of the aggregate scores as rliable draws them (Agarwal et
  al. 2021, its plot_interval_estimates): a panel per score, a row per entry, a bar spanning the
  95 % interval and a tick at the point estimate;
* ``improvement.svg``: the heat map of pairwise probabilities of improvement, P(row > column),
  on a board of two entries or more;
* ``curves-<game>.svg``: each game's learning curves by matches and by env steps, every entry
  (mean over seeds ± standard error, practice_bench.plots' tables and colours), its legend
  saying each entry's seeds and failed runs ("3 of 5 seeds; 2 failed"), an entry whose every run
  of the game failed listed without a curve.

SVG, so that the page stays sharp and the files carry no date (a rebuild of the same entries
writes the same bytes): matplotlib's metadata date is left out and its ids are salted with a
fixed string.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from practice_bench.plots import METHOD_COLOURS, OTHER_COLOURS, default_window, learning_curves
from practice_bench.results import atomic_write

from .ranking import SCORE_NAMES, SCORES
from .standing import curve_failures, seeds_note

X_LABELS = {"match": "matches", "env_steps": "env steps (practice + match)"}


def entry_colours(order: Sequence[str]) -> dict[str, str]:
    """The built-ins' own colours (as in the reports); other entries the free ones in rank
    order, so that the few entries of a board never draw two similar shades by chance."""
    colours = {name: METHOD_COLOURS[name] for name in order if name in METHOD_COLOURS}
    free = iter(colour for colour in OTHER_COLOURS if colour not in colours.values())
    for name in order:
        if name not in colours:
            colours[name] = next(free, "tab:gray")
    return colours


def _save(figure: Any, path: Path) -> None:
    atomic_write(
        path,
        lambda temporary: figure.savefig(temporary, format="svg", metadata={"Date": None}),
    )


def _label(row: Mapping[str, Any]) -> str:
    return row["entry"] if row["division"] == "general" else f"{row['entry']} (open)"


def draw_aggregate(path: Path, data: Mapping[str, Any], colours: Mapping[str, str]) -> None:
    """rliable's interval plot: per panel, one horizontal bar per entry from the interval's low
    to its high, and a tick at the point estimate."""
    from matplotlib import pyplot as plt

    rows = data["entries"]
    panels: list[tuple[str, Any]] = [
        (f"normalised IQM, {SCORE_NAMES[score]}", lambda r, s=score: r["aggregate"][s])
        for score in SCORES
    ]
    if data["held_out"] is not None:
        panels.append(
            ("held-out normalised IQM", lambda r: r["held_out"]["final"] if r["held_out"] else None)
        )
    height = 0.6
    figure, axes = plt.subplots(
        1, len(panels), figsize=(3.6 * len(panels), 0.45 * len(rows) + 1.2), squeeze=False
    )
    for axis, (title, value) in zip(axes[0], panels, strict=True):
        for position, row in enumerate(reversed(rows)):
            estimate = value(row)
            if estimate is None:
                continue
            axis.barh(
                position,
                estimate["high"] - estimate["low"],
                height=height,
                left=estimate["low"],
                color=colours[row["entry"]],
                alpha=0.75,
            )
            axis.vlines(
                estimate["value"],
                position - height / 2,
                position + height / 2,
                color="black",
                linewidth=1.2,
            )
        axis.set_yticks(range(len(rows)))
        first = axis is axes[0][0]
        axis.set_yticklabels([_label(row) for row in reversed(rows)] if first else [])
        axis.tick_params(axis="y", left=first)
        axis.set_title(title, fontsize="medium")
        axis.set_xlabel("normalised score (0 random, 1 reference)")
        axis.grid(axis="x", alpha=0.3)
        axis.spines[["top", "right", "left"]].set_visible(False)
    figure.tight_layout()
    _save(figure, path)
    plt.close(figure)


def draw_improvement(path: Path, data: Mapping[str, Any]) -> None:
    """The heat map of P(row > column) on the normalised final score, each cell annotated."""
    from matplotlib import pyplot as plt

    pairwise = data["pairwise"]
    names = pairwise["entries"]
    matrix = np.array(
        [
            [np.nan if cell is None else cell["value"] for cell in row]
            for row in pairwise["probability"]
        ]
    )
    size = 1.0 + 0.75 * len(names)
    figure, axis = plt.subplots(figsize=(size + 1.8, size))
    image = axis.imshow(np.ma.masked_invalid(matrix), cmap="RdBu", vmin=0.0, vmax=1.0)
    for i in range(len(names)):
        for j in range(len(names)):
            if i != j:
                shade = "white" if abs(matrix[i, j] - 0.5) > 0.3 else "black"
                axis.text(j, i, f"{matrix[i, j]:.2f}", ha="center", va="center", color=shade)
    axis.set_xticks(range(len(names)), names, rotation=45, ha="right")
    axis.set_yticks(range(len(names)), names)
    axis.set_xlabel("Y")
    axis.set_ylabel("X")
    axis.set_title("P(X > Y), normalised final score")
    figure.colorbar(image, ax=axis, fraction=0.046, pad=0.04)
    figure.tight_layout()
    _save(figure, path)
    plt.close(figure)


def draw_curves(
    path: Path,
    game: str,
    results: pd.DataFrame,
    counts: Mapping[str, Mapping[str, Any]],
    colours: Mapping[str, str],
) -> None:
    """One game's learning curves, by matches (left) and by env steps (right), every entry of
    ``counts`` (name -> its runs and failed runs on the game, in rank order)."""
    from matplotlib import pyplot as plt

    mine = results[results["game"] == game]
    window = default_window(mine)
    figure, axes = plt.subplots(1, 2, figsize=(12.8, 4.4), squeeze=False)
    for axis, x in zip(axes[0], X_LABELS, strict=True):
        curves = learning_curves(mine, x=x, window=window)
        for name, count in counts.items():
            curve = curves[curves["method"] == name]
            label = f"{name} ({seeds_note(count)})"
            if curve.empty:
                # Listed all the same, so that no entry leaves the figure unsaid.
                axis.plot([], [], color=colours[name], linestyle=":", label=f"{label}: no curve")
                continue
            axis.plot(curve[x], curve["mean"], color=colours[name], label=label)
            low, high = curve["mean"] - curve["sem"], curve["mean"] + curve["sem"]
            axis.fill_between(curve[x], low, high, color=colours[name], alpha=0.2, linewidth=0)
        axis.set_xlabel(X_LABELS[x])
        smoothing = f", mean of the last {window} matches" if window > 1 else ""
        axis.set_ylabel(f"match return{smoothing}")
        axis.grid(alpha=0.3)
    axes[0][0].legend(loc="best", fontsize="small", title="entry (seeds)")
    figure.suptitle(f"{game}: mean over seeds ± standard error")
    figure.tight_layout()
    _save(figure, path)
    plt.close(figure)


def draw_figures(
    folder: Path, data: Mapping[str, Any], results: pd.DataFrame
) -> list[dict[str, str]]:
    """Every figure into ``folder`` (others there removed); each one's file (relative to the
    leaderboard's folder), title and alternative text."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    order = [row["entry"] for row in data["entries"]]
    colours = entry_colours(order)
    figures = [
        {
            "file": f"{folder.name}/aggregate.svg",
            "title": "Aggregate scores",
            "alt": "interval plots of each entry's normalised IQM with its 95 % interval",
        }
    ]
    pairs = len(order) >= 2  # one entry has no other to be compared with
    if pairs:
        figures.append(
            {
                "file": f"{folder.name}/improvement.svg",
                "title": "Pairwise probability of improvement",
                "alt": "heat map of P(row entry > column entry) on the normalised final score",
            }
        )
    with plt.rc_context({"svg.hashsalt": "practice-bench leaderboard", "svg.fonttype": "path"}):
        draw_aggregate(folder / "aggregate.svg", data, colours)
        if pairs:
            draw_improvement(folder / "improvement.svg", data)
        for game in data["games"]:
            if results.empty or game not in set(results["game"]):
                continue  # no complete run of any entry
            counts = {row["entry"]: row["games"][game] for row in data["entries"]}
            draw_curves(folder / f"curves-{game}.svg", game, results, counts, colours)
            failures = curve_failures(data, game)
            figures.append(
                {
                    "file": f"{folder.name}/curves-{game}.svg",
                    "title": f"Learning curves: {game}",
                    "alt": f"{game}: match return by matches and by env steps, every entry"
                    + (f". {failures}" if failures else ""),
                    "game": game,
                }
            )
    keep = {Path(figure["file"]).name for figure in figures}
    for path in folder.iterdir():
        if path.name not in keep and path.suffix == ".svg":
            path.unlink()  # a figure of an earlier build that this one does not draw
    return figures
