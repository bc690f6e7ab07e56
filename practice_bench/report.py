"""The benchmark report: per game x method scores over seeds, with confidence intervals.

Each run (one seed) gets two scores from its match returns:

* **final score**: the mean match return over the last 10 % of the run's matches (at least one);
* **AUC**: the area under the learning curve by matches, divided by the number of matches, i.e.
  the mean match return over the whole run, so that it reads on the return's scale and rewards
  learning early as well as well;
* **AUC by env steps** (``auc_env_steps``): the area under the match return against total env
  steps (practice + match), each match's return counting for the env steps spent since the
  previous match, its practice included (the paper's Question 4), over the first H env steps of
  every run, H the env steps of the game's shortest run in the results: methods whose runs take
  more steps (practice adds steps) are compared over the same span;
* **AUC by own env steps** (``auc_env_steps_own``): the same over each run's own env steps, the
  report's AUC by env steps before 2026-12-24 and the leaderboard's score of that name on boards
  of score definitions version 1 (quick-v3); boards of version 2 take the common horizon too,
  over every entry's runs on the board (practice_bench.leaderboard.ranking).

Over seeds, each score is summarised by its mean and its interquartile mean (IQM), each with a
95 % stratified-bootstrap confidence interval, and each method by its probability of improvement
over match_only on the final score (or, with ``improvement_on``, on another score),
P(X > match_only), with its interval (practice_bench.bootstrap: Agarwal et al., NeurIPS 2021).
Rows with game "all" pool the games as strata: the probability of improvement averaged over
games (the mean and IQM are left out there, the games' returns having different scales).

``report_table(results)`` is the table (every score); ``format_report`` writes it as Markdown
(the scores it is given: by default the final score and the AUC), CSV or JSON.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from practice_bench import bootstrap as intervals
from practice_bench.plots import method_order

BASELINE = "match_only"
FINAL_FRACTION = 0.1
FORMATS = ("md", "csv", "json")
SCORES = ("final", "auc", "auc_env_steps", "auc_env_steps_own")
SHOWN = ("final", "auc")  # the scores the Markdown report shows unless told
SCORE_LABELS = {
    "final": "final",
    "auc": "AUC",
    "auc_env_steps": "AUC by env steps",
    "auc_env_steps_own": "AUC by own env steps",
}
# Below this many seeds in a game the report gives no verdict: a bootstrap's intervals over so few
# seeds are too narrow to read as evidence.
MIN_SEEDS = 5


def final_window(matches: int) -> int:
    """How many of a run's last matches its final score averages: 10 %, at least one."""
    return max(1, math.ceil(FINAL_FRACTION * matches))


def auc_by_env_steps(returns: np.ndarray, env_steps: np.ndarray) -> float:
    """The mean match return per env step: each return weighted by the env steps spent since
    the previous match (``env_steps`` is cumulative, practice and match steps)."""
    steps = np.asarray(env_steps, dtype=np.float64)
    spent = np.diff(steps, prepend=0.0)
    return float((np.asarray(returns, dtype=np.float64) * spent).sum() / steps[-1])


def auc_by_env_steps_until(returns: np.ndarray, env_steps: np.ndarray, horizon: float) -> float:
    """:func:`auc_by_env_steps` over the first ``horizon`` env steps only (a run shorter than
    that counts its last return for the rest): methods whose runs take different numbers of
    steps are compared over the same span."""
    steps = np.minimum(np.asarray(env_steps, dtype=np.float64), horizon)
    spent = np.diff(steps, prepend=0.0)
    weighted = (np.asarray(returns, dtype=np.float64) * spent).sum()
    rest = horizon - steps[-1]
    return float((weighted + float(returns[-1]) * rest) / horizon)


def common_horizons(results: pd.DataFrame) -> dict[str, float]:
    """Each game's common horizon: the env steps of its shortest run in ``results`` (rows with
    game, method, seed and cumulative env_steps), the span over which the AUC by env steps
    compares that game's runs."""
    totals = results.groupby(["game", "method", "seed"], sort=True)["env_steps"].max()
    return {str(game): float(steps) for game, steps in totals.groupby(level="game").min().items()}


def run_scores(results: pd.DataFrame) -> pd.DataFrame:
    """One row per run: game, method, seed, matches, final (score), auc, auc_env_steps (over the
    game's common horizon: the env steps of its shortest run) and auc_env_steps_own (over the
    run's own env steps, which differ between methods)."""
    missing = {"game", "method", "seed", "match", "match_return", "env_steps"} - set(results)
    if missing:
        raise ValueError(f"results lack the columns {sorted(missing)}; pass load_results(DIR)")
    runs = {
        key: run.sort_values("match")
        for key, run in results.groupby(["game", "method", "seed"], sort=True)
    }
    horizon = common_horizons(results)
    rows = []
    for (game, method, seed), run in runs.items():
        returns = run["match_return"].to_numpy(dtype=float)
        steps = run["env_steps"].to_numpy()
        rows.append(
            {
                "game": game,
                "method": method,
                "seed": int(seed),
                "matches": len(returns),
                "final": float(returns[-final_window(len(returns)) :].mean()),
                "auc": float(returns.mean()),
                "auc_env_steps": auc_by_env_steps_until(returns, steps, horizon[game]),
                "auc_env_steps_own": auc_by_env_steps(returns, steps),
            }
        )
    return pd.DataFrame(rows)


def shared_seeds(results: pd.DataFrame) -> pd.DataFrame:
    """The rows of the seeds that every method of a game has results for, game by game: a sweep
    part-way compared on equal terms. A game whose methods share no seed is an error naming
    each method's seeds."""
    kept = []
    for game, rows in results.groupby("game", sort=True):
        held = rows.groupby("method")["seed"].unique()
        common = set.intersection(*({int(s) for s in seeds} for seeds in held))
        if not common:
            each = ", ".join(f"{m} {sorted(int(s) for s in seeds)}" for m, seeds in held.items())
            raise ValueError(f"--seeds shared: the methods of {game} share no seed ({each})")
        kept.append(rows[rows["seed"].isin(common)])
    return pd.concat(kept) if kept else results


def report_table(
    results: pd.DataFrame,
    baseline: str = BASELINE,
    confidence: float = 0.95,
    replicates: int = 2000,
    seed: int = 0,
    improvement_on: str = "final",
) -> pd.DataFrame:
    """Per game x method (and per method over all games): scores with bootstrap intervals.

    Columns: game, method, seeds, then for each score in SCORES and each statistic in mean,
    iqm the point estimate ``<score>_<stat>`` and ``_low`` / ``_high``, then
    ``poi`` (P(method > baseline) on the score ``improvement_on``, one of SCORES), ``poi_low``,
    ``poi_high`` (NaN for the baseline itself and where it did not run).
    """
    if improvement_on not in SCORES:
        raise ValueError(
            f"improvement_on={improvement_on!r} is not allowed; choose one of {', '.join(SCORES)}"
        )
    scores = run_scores(results)
    bootstrap: dict[str, Any] = {"replicates": replicates, "confidence": confidence, "seed": seed}
    statistics = {"mean": intervals.batched_mean, "iqm": intervals.batched_iqm}
    games = sorted(scores["game"].unique())
    rows = []
    for game in games:
        mine = scores[scores["game"] == game]
        for method in method_order(list(mine["method"].unique())):
            values = mine[mine["method"] == method]
            row: dict[str, object] = {"game": game, "method": method, "seeds": len(values)}
            for score in SCORES:
                for name, statistic in statistics.items():
                    estimate = intervals.stratified_bootstrap(
                        [values[score].to_numpy()], statistic, **bootstrap
                    )
                    row[f"{score}_{name}"] = estimate.value
                    row[f"{score}_{name}_low"] = estimate.low
                    row[f"{score}_{name}_high"] = estimate.high
            row.update(
                _improvement(
                    [values],
                    [mine[mine["method"] == baseline]],
                    method,
                    baseline,
                    improvement_on,
                    **bootstrap,
                )
            )
            rows.append(row)
    if len(games) > 1:
        for method in method_order(list(scores["method"].unique())):
            if method == baseline:
                continue
            mine = [scores[(scores.game == g) & (scores.method == method)] for g in games]
            theirs = [scores[(scores.game == g) & (scores.method == baseline)] for g in games]
            if any(frame.empty for frame in mine):
                continue  # the method did not run on every game
            row = {"game": "all", "method": method, "seeds": sum(len(frame) for frame in mine)}
            row.update(_improvement(mine, theirs, method, baseline, improvement_on, **bootstrap))
            rows.append(row)
    columns = ["game", "method", "seeds"]
    for score in SCORES:
        for name in statistics:
            columns += [f"{score}_{name}", f"{score}_{name}_low", f"{score}_{name}_high"]
    columns += ["poi", "poi_low", "poi_high", "verdict"]
    table = pd.DataFrame(rows)
    fewest = table[table["game"] != "all"].groupby("method")["seeds"].min()
    table["verdict"] = [
        verdict(row, baseline, int(fewest.get(row["method"], row["seeds"])))
        for _, row in table.iterrows()
    ]
    return table.reindex(columns=columns)


def verdict(row: pd.Series, baseline: str, seeds: int) -> str:
    """What a row's P(improvement) says in words: better or worse than the baseline where its
    whole interval is on one side of 0.5, and nothing where a game has fewer than MIN_SEEDS
    seeds (a bootstrap over two seeds that agree gives the interval [x, x])."""
    if row["method"] == baseline:
        return "the baseline"
    if pd.isna(row["poi"]):
        return "—"
    if seeds < MIN_SEEDS:
        return f"too few seeds ({seeds}) to tell"
    if row["poi_low"] > 0.5:
        return f"better than {baseline}"
    if row["poi_high"] < 0.5:
        return f"worse than {baseline}"
    return f"not told apart from {baseline}"


def _improvement(
    mine: list[pd.DataFrame],
    theirs: list[pd.DataFrame],
    method: str,
    baseline: str,
    score: str,
    **bootstrap: Any,
) -> dict[str, float]:
    if method == baseline or any(frame.empty for frame in theirs):
        return {"poi": math.nan, "poi_low": math.nan, "poi_high": math.nan}
    estimate = intervals.probability_of_improvement(
        [frame[score].to_numpy() for frame in mine],
        [frame[score].to_numpy() for frame in theirs],
        **bootstrap,
    )
    return {"poi": estimate.value, "poi_low": estimate.low, "poi_high": estimate.high}


def _number(value: float) -> str:
    """Three significant digits, without an exponent for scores in the thousands (PacMan)."""
    return f"{value:,.0f}" if abs(value) >= 1000 else f"{value:.3g}"


# Marks an interval of no width: the resamples all agreed (every seed gave the same score, or
# every run beat, or lost to, every run of the baseline), which is no evidence of precision.
POINT_MARK = "°"


def _interval(row: pd.Series, key: str) -> str:
    value = row[key]
    if pd.isna(value):
        return "—"
    low, high = row[key + "_low"], row[key + "_high"]
    mark = POINT_MARK if low == high else ""
    return f"{_number(value)} [{_number(low)}, {_number(high)}]{mark}"


def check_scores(scores: Sequence[str], what: str = "scores") -> tuple[str, ...]:
    """``scores`` if each is one of SCORES (at least one); else a ValueError naming the rest."""
    wrong = [score for score in scores if score not in SCORES]
    if wrong or not scores:
        raise ValueError(
            f"{what} {','.join(wrong) or '(none)'!r} not allowed; choose from {', '.join(SCORES)}"
        )
    return tuple(scores)


def format_report(
    table: pd.DataFrame,
    form: str,
    baseline: str = BASELINE,
    improvement_on: str = "final",
    scores: Sequence[str] = SHOWN,
) -> str:
    """The table as Markdown (one table per game, the columns of ``scores``), CSV or JSON (a
    list of row objects, every score); ``improvement_on`` names the score the table's
    P(improvement) is on."""
    on = {
        "final": "the final score",
        "auc": "the AUC",
        "auc_env_steps": "the AUC by env steps",
        "auc_env_steps_own": "the AUC by each run's own env steps",
    }[improvement_on]
    shown = check_scores(scores)
    if form not in FORMATS:
        raise ValueError(f"format {form!r} is not allowed; choose one of {', '.join(FORMATS)}")
    if form == "csv":
        return table.to_csv(index=False)
    if form == "json":
        records = table.replace({np.nan: None}).to_dict(orient="records")
        return json.dumps(records, indent=2)
    meaning = {
        "final": f"Final: mean match return over the last {FINAL_FRACTION:.0%} of matches",
        "auc": "AUC: mean match return over all matches",
        "auc_env_steps": (
            "AUC by env steps: mean match return per env step, practice included, over the "
            "env steps of the game's shortest run (so every method over the same span)"
        ),
        "auc_env_steps_own": (
            "AUC by own env steps: the same over each run's own env steps (before 2026-12-24 "
            "the report's AUC by env steps; methods whose runs take more steps are averaged "
            "over a longer span)"
        ),
    }
    lines = [
        "Scores over seeds: point estimate [95 % stratified-bootstrap CI]. "
        + "; ".join(meaning[score] for score in shown)
        + f"; P(> {baseline}): probability of improvement on {on}.",
    ]
    few = table[(table["game"] != "all") & (table["seeds"] < MIN_SEEDS)]
    if not few.empty:
        lines.append(
            f"Warning: {len(few)} rows rest on fewer than {MIN_SEEDS} seeds (as few as "
            f"{int(few['seeds'].min())}); intervals over so few seeds are too narrow to trust "
            "(seeds that agree give [x, x]), so those rows give no verdict."
        )
    lines.append(
        f"Verdict: better or worse than {baseline} where the whole interval of P(> {baseline}) "
        f"is above or below 0.5, with at least {MIN_SEEDS} seeds a game."
    )
    keys = [f"{s}_{n}" for s in shown for n in ("mean", "iqm")] + ["poi"]
    if any((table[k + "_low"] == table[k + "_high"]).any() for k in keys):
        lines.append(
            f"{POINT_MARK} an interval of no width: every resample agreed, because the seeds "
            "gave the same score (or, for P(>), every run beat or lost to every run compared "
            "with), not because the estimate is that precise."
        )
    columns = [f"{SCORE_LABELS[score]} ({name})" for score in shown for name in ("mean", "IQM")] + [
        f"P(> {baseline})",
        "verdict",
    ]
    header = "| method | seeds | " + " | ".join(columns) + " |"
    for game, rows in table.groupby("game", sort=False):
        if game == "all":
            continue
        lines += ["", f"### {game}", "", header, "|" + " --- |" * (len(columns) + 2)]
        for _, row in rows.iterrows():
            cells = [
                row["method"],
                str(int(row["seeds"])),
                *(_interval(row, f"{s}_{n}") for s in shown for n in ("mean", "iqm")),
                _interval(row, "poi"),
                row["verdict"],
            ]
            lines.append("| " + " | ".join(cells) + " |")
    pooled = table[table["game"] == "all"]
    if not pooled.empty:
        lines += [
            "",
            f"### all games: P(> {baseline}) on {on}, games as strata",
            "",
            f"| method | runs | P(> {baseline}) | verdict |",
            "| --- | --- | --- | --- |",
        ]
        for _, row in pooled.iterrows():
            lines.append(
                f"| {row['method']} | {int(row['seeds'])} | {_interval(row, 'poi')} | "
                f"{row['verdict']} |"
            )
    return "\n".join(lines) + "\n"
