"""Leaderboard scores: per run, per game and per entry, normalised, aggregated and ranked.

Each run (one game, one seed) gets three scores from its match returns:

* ``final``: the mean match return over the last 10 % of its matches (report.final_window);
* ``auc_matches``: the area under the learning curve by matches divided by the matches, i.e. the
  mean match return over the run (the paper's claim is *faster* learning);
* ``auc_env_steps``: the area under the match return against total env steps (practice + match)
  over the game's **common horizon** H, divided by H: each match's return counts for the env
  steps spent since the previous match, its practice included (the paper's Question 4: practice
  against spending the same steps on extra matches). The runs compared are every entry's complete
  scoring runs on the board: H is, per game, the env steps of the shortest of them
  (``horizons``, practice_bench.report's common horizon), so every entry is taken over the same
  span, however many steps its practice adds. Adding an entry with a shorter run lowers H, and
  the next build takes every entry's AUC by env steps over the new span. Held-out runs are
  compared among themselves the same way.

A run that failed scores as the random player on every score: its game's ``random_score``, 0
normalised. Every run counts; none is dropped.

**Normalised** per game with the suite's anchors: ``(score - random) / (reference - random)``,
0 for the uniformly random player, 1 for the scripted reference player.

Per game and entry, each score is the interquartile mean (IQM) over seeds with a 95 % percentile
stratified-bootstrap interval; per entry, the **aggregate** is the IQM of the normalised scores
over all games x seeds, the games as strata (practice_bench.bootstrap, Agarwal et al. 2021). The
probability of improvement P(X > Y) pools the games as strata: over match_only on the
normalised final score, over extra_matches on the normalised AUC by env steps (equal env steps).

**Versions**: the definitions above are version ``SCORING_VERSION`` of ``SCORING_DEFINITIONS``;
leaderboard.json records the version it was built with (a board built before the versions were
recorded has none and is version 1: the AUC by env steps over each run's own env steps), and a
closed board keeps the figures of its version.

**Rank bands**: within a division, entries are grouped by their aggregate final score's
intervals: two entries whose intervals overlap share a band, and so does a chain of such
entries, so no rank claims more precision than the intervals give. Band 1 holds the best.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from practice_bench import bootstrap
from practice_bench.report import auc_by_env_steps_until, common_horizons, final_window
from practice_bench.suites import Suite

SCORES = ("final", "auc_matches", "auc_env_steps")
SCORE_NAMES = {
    "final": "final score",
    "auc_matches": "AUC by matches",
    "auc_env_steps": "AUC by env steps",
}
REPLICATES = 2000  # more change no digit the tables print
CONFIDENCE = 0.95
BOOTSTRAP_SEED = 0  # every interval is drawn with the same seed: the same scores, the same bounds
REFERENCE, EQUAL_STEPS = "match_only", "extra_matches"
# What P(X > Y) compares, for each Y: the score (normalised) on which the entries meet.
IMPROVEMENT = {REFERENCE: "final", EQUAL_STEPS: "auc_env_steps"}
DIVISIONS = ("general", "open")
# Each version of the score definitions, said by the score that tells it from the others: a
# version is added, never edited, whenever a published score would change meaning.
SCORING_DEFINITIONS = {
    1: "the AUC by env steps takes every run over its own env steps",
    2: (
        "the AUC by env steps takes every run over its game's common horizon, the env steps of "
        "the shortest complete run of that game among all entries on the board"
    ),
}
SCORING_VERSION = max(SCORING_DEFINITIONS)


def run_score(returns: np.ndarray, env_steps: np.ndarray, horizon: float) -> dict[str, float]:
    """The three scores of one run from its match returns and cumulative env steps, the AUC by
    env steps over its game's common ``horizon`` (module docstring)."""
    returns = np.asarray(returns, dtype=np.float64)
    return {
        "final": float(returns[-final_window(len(returns)) :].mean()),
        "auc_matches": float(returns.mean()),
        "auc_env_steps": auc_by_env_steps_until(returns, env_steps, horizon),
    }


def horizons(
    entries: Mapping[str, tuple[Sequence[Mapping[str, Any]], pd.DataFrame]],
    seed_key: str = "seed",
) -> dict[str, float]:
    """Each game's common horizon over the complete runs of every entry (name -> runs and
    metrics, as run_table takes them): the env steps of the game's shortest one. A game whose
    every run failed has none (its runs all score as the random player)."""
    frames = []
    for name, (runs, metrics) in entries.items():
        complete = {
            (run["game"], int(run[seed_key])) for run in runs if run["outcome"] == "complete"
        }
        # A failed run's metrics, where any were kept, end early and must not shorten the span.
        pairs = zip(metrics["game"], metrics["seed"], strict=True)
        kept = np.array([(game, int(seed)) in complete for game, seed in pairs], dtype=bool)
        frames.append(metrics.loc[kept, ["game", "seed", "env_steps"]].assign(method=name))
    found = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    return common_horizons(found) if len(found) else {}


def anchors(suite: Suite) -> dict[str, tuple[float, float]]:
    """Each game's (random_score, reference_score); a ValueError names a game without them."""
    found = {}
    for game, entry in suite.games.items():
        low, high = entry.random_score, entry.reference_score
        if low is None or high is None:
            raise ValueError(
                f"suite {suite.name!r}, game {game}: no score anchors (random_score, "
                "reference_score) to normalise with; measure them with practice-bench anchors"
            )
        if high == low:
            raise ValueError(
                f"suite {suite.name!r}, game {game}: random_score and reference_score are both "
                f"{low}; normalising divides by their difference"
            )
        found[game] = (low, high)
    return found


def run_table(
    runs: Sequence[Mapping[str, Any]],
    metrics: pd.DataFrame,
    suite: Suite,
    horizon: Mapping[str, float],
    seed_key: str = "seed",
) -> pd.DataFrame:
    """One row per run: game, seed, outcome, the scores raw and normalised, env steps, seconds
    and peak memory; the AUC by env steps over each game's ``horizon`` (``horizons`` of the
    runs compared). ``seed_key`` names what identifies a run within its game ("index" for
    held-out runs, recorded by their position in the list)."""
    bounds = anchors(suite)
    rows = []
    for run in runs:
        game, seed = run["game"], int(run[seed_key])
        low, high = bounds[game]
        row: dict[str, Any] = {"game": game, "seed": seed, "outcome": run["outcome"]}
        if run["outcome"] == "complete":
            mine = metrics[(metrics["game"] == game) & (metrics["seed"] == seed)]
            mine = mine.sort_values("match")
            returns, steps = mine["match_return"].to_numpy(), mine["env_steps"].to_numpy()
            row.update(run_score(returns, steps, horizon[game]))
            row["env_steps"] = int(mine["env_steps"].iloc[-1])
        else:
            row.update(dict.fromkeys(SCORES, low))
            row["env_steps"] = math.nan
        for score in SCORES:
            row[f"{score}_normalised"] = (row[score] - low) / (high - low)
        row["seconds"] = run.get("seconds")
        row["peak_rss_mb"] = run.get("peak_rss_mb")
        rows.append(row)
    return pd.DataFrame(rows)


def _estimate(strata: Sequence[np.ndarray]) -> dict[str, float]:
    estimate = bootstrap.stratified_bootstrap(
        strata,
        bootstrap.batched_iqm,
        replicates=REPLICATES,
        confidence=CONFIDENCE,
        seed=BOOTSTRAP_SEED,
    )
    return {"value": estimate.value, "low": estimate.low, "high": estimate.high}


def strata(table: pd.DataFrame, column: str, games: Sequence[str]) -> list[np.ndarray]:
    """The column's per-run values, one array per game, in ``games``' order."""
    return [table.loc[table["game"] == game, column].to_numpy(dtype=float) for game in games]


def aggregate(table: pd.DataFrame, column: str, games: Sequence[str]) -> dict[str, float]:
    """IQM over all games x seeds of ``column`` with its stratified-bootstrap interval."""
    return _estimate(strata(table, column, games))


def per_game(table: pd.DataFrame, game: str) -> dict[str, Any]:
    """A game's scores over seeds, raw and normalised, each IQM with its interval."""
    mine = table[table["game"] == game]
    found: dict[str, Any] = {}
    for score in SCORES:
        found[score] = _estimate([mine[score].to_numpy(dtype=float)])
        found[f"{score}_normalised"] = _estimate([mine[f"{score}_normalised"].to_numpy(float)])
    complete = mine[mine["outcome"] == "complete"]
    found["runs"] = len(mine)
    found["failed"] = int((mine["outcome"] != "complete").sum())
    found["env_steps_mean"] = float(complete["env_steps"].mean()) if len(complete) else None
    return found


def improvement(
    mine: pd.DataFrame, theirs: pd.DataFrame, column: str, games: Sequence[str]
) -> dict[str, float]:
    """P(a run of ``mine`` beats a run of ``theirs`` on a random game), with its interval."""
    estimate = bootstrap.probability_of_improvement(
        strata(mine, column, games),
        strata(theirs, column, games),
        replicates=REPLICATES,
        confidence=CONFIDENCE,
        seed=BOOTSTRAP_SEED,
    )
    return {"value": estimate.value, "low": estimate.low, "high": estimate.high}


def pairwise(
    tables: Mapping[str, pd.DataFrame], order: Sequence[str], games: Sequence[str]
) -> list[list[dict[str, float] | None]]:
    """P(row > column) on the normalised final score for every two entries, with its interval
    (None on the diagonal), games as strata."""
    return [
        [
            None
            if row == column
            else improvement(tables[row], tables[column], "final_normalised", games)
            for column in order
        ]
        for row in order
    ]


def time_per_env_step(
    mine: pd.DataFrame, reference: pd.DataFrame | None, games: Sequence[str]
) -> float | None:
    """Wall time per env step relative to match_only's: per game the ratio of seconds per env
    step over complete runs, then their geometric mean over the games where both have one."""
    if reference is None:
        return None
    ratios = []
    for game in games:
        rates = []
        for table in (mine, reference):
            done = table[(table["game"] == game) & (table["outcome"] == "complete")]
            steps = done["env_steps"].sum()
            seconds = done["seconds"].astype(float).sum()
            rates.append(seconds / steps if steps > 0 and seconds > 0 else None)
        if rates[0] is not None and rates[1] is not None:
            ratios.append(rates[0] / rates[1])
    return float(np.exp(np.mean(np.log(ratios)))) if ratios else None


def rank_bands(intervals: Mapping[str, Mapping[str, float]]) -> dict[str, int]:
    """Each entry's band (module docstring): 1 for the group holding the highest interval.

    Sweeping the intervals by their upper bound, highest first, an interval joins the band so far
    when it reaches that band's lowest lower bound, since the union of a chain of overlapping
    intervals is itself one interval."""
    order = sorted(intervals, key=lambda name: (-intervals[name]["high"], name))
    bands: dict[str, int] = {}
    band, floor = 0, math.inf
    for name in order:
        if intervals[name]["high"] < floor:
            band += 1
            floor = intervals[name]["low"]
        floor = min(floor, intervals[name]["low"])
        bands[name] = band
    return bands


def ranked(
    divisions: Mapping[str, str], estimates: Mapping[str, Mapping[str, float]]
) -> dict[str, list[str]]:
    """Each division's entries in rank order: by band, then point estimate, then name."""
    order: dict[str, list[str]] = {}
    for division in DIVISIONS:
        names = [name for name, d in divisions.items() if d == division]
        bands = rank_bands({name: estimates[name] for name in names})
        order[division] = sorted(
            names, key=lambda name: (bands[name], -estimates[name]["value"], name)
        )
    return order


def format_number(value: float | None) -> str:
    """Three significant digits; thousands without an exponent (PacMan's scores); — for none."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "—"
    if abs(value) >= 1000:
        return f"{value:,.0f}"
    return f"{value:.3g}"


def format_estimate(estimate: Mapping[str, float] | None) -> str:
    """``value [low, high]``, or — where there is no estimate."""
    if estimate is None:
        return "—"
    low, high = format_number(estimate["low"]), format_number(estimate["high"])
    return f"{format_number(estimate['value'])} [{low}, {high}]"
