"""The documentation's generated parts: made from the committed results and the code, never typed.

When a build starts, this Sphinx extension writes into ``docs/_generated/``:

* ``reports/<name>.md``: ``practice-bench report`` of a committed study folder, for each entry
  of :data:`REPORTS` (the command line is the file's first line);
* ``tables/<name>.md``: per-method means of chosen metrics over a study folder's runs, for each
  entry of :data:`TABLES` (diagnostics and windows of matches that the report does not show);
* ``costs.md``: each shipped suite's measured CPU seconds a run (``practice_bench/released/
  costs.json``) and what a whole sweep of it takes; ``bench-cost.md`` what ``make bench`` takes,
  ``tuning-cost.md`` what trying a method on the quick suite takes;
* ``scoring-cost.md``, ``scoring-time.md``: what scoring each entry of the current quick board
  took (its entry.json files), as a table and as a sentence;
* ``anchors.md``: every shipped suite's random and reference scores;
* ``headline.md``: the current quick suite's final scores, the README's table;
* ``board.md``: the quick suite's newest leaderboard, as its README.md shows it;
* ``cli.md``: every ``practice-bench`` command with its options, read from the typer app.

Pages take them in with MyST's ``include`` directive, so no page can disagree with the data.
``python docs/_ext/bench_docs.py --readme`` writes the headline table into README.md (between
its ``headline`` markers), which tests/docs/test_readme.py holds to what this module makes.
"""

from __future__ import annotations

import json
import math
import os
import re
import shlex
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
GENERATED = DOCS / "_generated"
STUDY = "notebooks/study"

# name -> the arguments of `practice-bench report`: a committed results directory, then options.
REPORTS: Mapping[str, str] = {
    "repro-auc": f"{STUDY}/repro --improvement-on auc --scores final,auc,auc_env_steps",
    "repro-final": f"{STUDY}/repro --improvement-on final --scores final",
    "repro-zero": f"{STUDY}/repro --improvement-on auc --baseline zero_reward --scores auc",
    "repro-random": f"{STUDY}/repro --improvement-on auc --baseline random_reward --scores auc",
    "repro-prediction": (
        f"{STUDY}/repro --improvement-on auc --baseline reward_prediction --scores auc"
    ),
    "repro-env-steps": (
        f"{STUDY}/repro --improvement-on auc_env_steps --scores auc_env_steps,auc_env_steps_own"
    ),
    "repro-extra": (
        f"{STUDY}/repro "
        f"--improvement-on auc_env_steps --baseline extra_matches "
        f"--scores auc_env_steps,auc_env_steps_own"
    ),
    "repro-screen": f"{STUDY}/repro_screen --improvement-on auc",
    "quick-v6-random": f"{STUDY}/quick_v6 --baseline random_reward --scores final",
    "quick-v7-auc": f"{STUDY}/quick_v7 --improvement-on auc --scores auc",
    "corridor-tuned": f"{STUDY}/corridor_tuned",
    "corridor-literal": f"{STUDY}/corridor_literal",
    "pong-tune": f"{STUDY}/pong_tune --improvement-on auc",
    "pong-tune-zero": f"{STUDY}/pong_tune --improvement-on auc --baseline zero_reward --scores auc",
    "pong-tune-final": f"{STUDY}/pong_tune --scores final",
    "pong-tune-100-104": f"{STUDY}/pong_tune --seeds 100-104",
    "pong-tune-lr2x": f"{STUDY}/pong_tune_lr2x --improvement-on auc",
    "pong-tune-lr2x-final": f"{STUDY}/pong_tune_lr2x --scores final",
    "pong-tune-lr2x-100-104": f"{STUDY}/pong_tune_lr2x --seeds 100-104",
    "pong-tune-lr2x-zero": (
        f"{STUDY}/pong_tune_lr2x --improvement-on auc --baseline zero_reward --scores auc"
    ),
    "pong-tune-lrhalf": f"{STUDY}/pong_tune_lrhalf",
    "pong-tune-ent2x": f"{STUDY}/pong_tune_ent2x",
    "pacman-oracle-scale": f"{STUDY}/pacman_oracle_scale --baseline oracle_reward",
}


@dataclass(frozen=True)
class Column:
    """One column of a study table, over a window of each run's matches.

    ``kind`` "mean": each run's mean of ``metric`` in the window, then the mean over seeds (with
    its standard error when ``error`` is set); "per_seed": each seed's mean, in seed order;
    "first": the first match at which the mean over seeds, averaged over the last ``rolling``
    matches, reaches ``threshold``; "below": the share of the measured values (every seed's
    matches in the window) under ``threshold``.
    """

    title: str
    metric: str  # a column of load_results: match_return, diag_reward_saturated, ...
    first: int | None = None  # the window's first match (0-based); None: the run's first
    last: int | None = None  # its last match, inclusive; None: the run's last
    error: bool = False
    percent: bool = False
    kind: str = "mean"
    threshold: float = 0.0
    rolling: int = 10


_DIAGNOSTICS = (
    Column("η-gradient norm", "diag_eta_grad_norm"),
    Column("policy term's share of the η-gradient", "diag_eta_policy_share"),
    Column("cosine of η-gradients on independent match batches", "diag_eta_grad_cosine"),
    Column("importance weights' effective sample fraction", "diag_importance_ess"),
    Column("value term's share of the practice update's gradient", "diag_practice_value_share"),
    Column("practice updates clipped at the 0.5 norm", "diag_practice_clip_rate", percent=True),
    Column("practice rewards beyond abs 0.99", "diag_reward_saturated", percent=True),
)
_CORRIDOR = (
    Column("early: matches 40–79, mean ± s.e.", "match_return", 40, 79, error=True),
    Column("practice rewards beyond abs 0.99", "diag_reward_saturated"),
)
_CORRIDOR_BENCH = (
    Column("matches 160–199, mean ± s.e.", "match_return", 160, 199, error=True),
    Column("per seed", "match_return", 160, 199, kind="per_seed"),
    Column("AUC (matches 0–199), mean ± s.e.", "match_return", error=True),
    Column("10-match mean first ≥ +1", "match_return", kind="first", threshold=1.0),
    Column("first ≥ +2", "match_return", kind="first", threshold=2.0),
)
_ALIGNMENT = "diag_eta_oracle_alignment"


def _alignment(matches: int) -> tuple[Column, ...]:
    """Issue 38's alignment of the η-gradient with the oracle reward, over a run of ``matches``:
    per seed, in the first and the last fifth, how often below 0, beside what drives it."""
    fifth = matches // 5
    return (
        Column("alignment, per seed", _ALIGNMENT, kind="per_seed"),
        Column(f"matches 0–{fifth - 1:,}", _ALIGNMENT, 0, fifth - 1),
        Column(f"matches {matches - fifth:,}–{matches - 1:,}", _ALIGNMENT, matches - fifth),
        Column("matches with it below 0", _ALIGNMENT, kind="below", percent=True),
        Column("policy term's share of the η-gradient", "diag_eta_policy_share"),
        Column("practice rewards beyond abs 0.99", "diag_reward_saturated", percent=True),
    )


def _prediction(matches: int) -> tuple[Column, ...]:
    """Issue 38's reward_prediction targets, over a run of ``matches``: how its predictions
    follow the match rewards, and its practice rewards the pellets eaten in practice, by fifths."""
    fifth = matches // 5
    windows = [(f"matches {k * fifth:,}–{(k + 1) * fifth - 1:,}", k * fifth) for k in (0, 3, 4)]
    columns = [
        Column(
            f"predictions ~ match rewards, {label}",
            "diag_prediction_correlation",
            first,
            first + fifth - 1,
        )
        for label, first in windows
    ]
    columns += [
        Column(
            f"practice rewards ~ pellets, {label}",
            "diag_practice_oracle_correlation",
            first,
            first + fifth - 1,
        )
        for label, first in windows
    ]
    return (
        *columns,
        Column("practice rewards' spread, last fifth", "practice_reward_std", 4 * fifth),
    )


# name -> (study folder, the game whose runs it shows, the table's columns).
TABLES: Mapping[str, tuple[str, str, tuple[Column, ...]]] = {
    "pong-160-diagnostics": (f"{STUDY}/pong_160", "pong", _DIAGNOSTICS),
    "corridor-tuned-early": (f"{STUDY}/corridor_tuned", "corridor", _CORRIDOR),
    "corridor-literal-early": (f"{STUDY}/corridor_literal", "corridor", _CORRIDOR),
    "quick-v6-corridor": (f"{STUDY}/quick_v6", "corridor", _CORRIDOR_BENCH),
    "alignment-pong": (f"{STUDY}/alignment/pong", "pong", _alignment(640)),
    "alignment-pacman": (f"{STUDY}/alignment/pacman_1000", "pacman", _alignment(1000)),
    "prediction-pacman": (
        f"{STUDY}/reward_prediction_targets/pacman_1000",
        "pacman",
        _prediction(1000),
    ),
    "quick-v6-pong-seeds": (
        f"{STUDY}/quick_v6",
        "pong",
        (Column("final, per seed (matches 576–639)", "match_return", 576, kind="per_seed"),),
    ),
    "quick-v6-pacman-seeds": (
        f"{STUDY}/quick_v6",
        "pacman",
        (
            Column("final, per seed (matches 4,500–4,999)", "match_return", 4500, kind="per_seed"),
            Column("those matches' mean length, per seed", "match_length", 4500, kind="per_seed"),
        ),
    ),
}


def write(path: Path, text: str) -> None:
    """Write ``text`` unless the file already holds it, so that unchanged pages stay built."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text() != text:
        path.write_text(text)


def report(*arguments: str) -> str:
    """What ``practice-bench report ARGUMENTS`` prints, headed by that command line."""
    from typer.testing import CliRunner

    from practice_bench.cli import app

    here = Path.cwd()
    os.chdir(ROOT)  # the folders are named relative to the repository, as a reader types them
    try:
        result = CliRunner().invoke(app, ["report", *arguments])
    finally:
        os.chdir(here)
    if result.exit_code != 0:
        raise RuntimeError(f"practice-bench report {shlex.join(arguments)}: {result.output}")
    return f"`practice-bench report {shlex.join(arguments)}`:\n\n{result.stdout}"


def _number(value: float, percent: bool = False) -> str:
    if math.isnan(value):
        return ""
    if percent:
        return f"{value:.0%}".replace("%", " %")
    return f"{value:.3g}"


def _cell(runs: Any, column: Column) -> str:
    window = runs
    if column.first is not None:
        window = window[window["match"] >= column.first]
    if column.last is not None:
        window = window[window["match"] <= column.last]
    if column.kind == "first":
        curve = window.groupby("match")[column.metric].mean().rolling(column.rolling).mean()
        reached = curve[curve >= column.threshold]
        return "never" if reached.empty else f"match {int(reached.index[0])}"
    if column.kind == "below":
        measured = window[column.metric].dropna()
        return "" if measured.empty else _number(float((measured < column.threshold).mean()), True)
    per_seed = window.groupby("seed")[column.metric].mean().dropna()
    if per_seed.empty:
        return ""
    if column.kind == "per_seed":
        return " ".join(f"{value:.3g}" for value in per_seed)
    text = _number(float(per_seed.mean()), column.percent)
    if column.error and len(per_seed) > 1:
        error = float(per_seed.std(ddof=1)) / math.sqrt(len(per_seed))
        text += f" ± {_number(error)}"
    return text


def study_table(folder: str, game: str, columns: Sequence[Column]) -> str:
    """A Markdown table, one row per method of the folder's runs of ``game``, of ``columns``."""
    import practice_bench

    results = practice_bench.load_results(ROOT / folder)
    results = results[results["game"] == game]
    lines = [
        f"Made from `{folder}`'s {game} runs when these pages were built (one row per method or "
        "variant; an empty cell: not measured for that method):",
        "",
        "| method | seeds | " + " | ".join(column.title for column in columns) + " |",
        "|" + " --- |" * (len(columns) + 2),
    ]
    for method, runs in results.groupby("method", sort=True):
        cells = [str(method), str(runs["seed"].nunique())]
        cells += [_cell(runs, column) for column in columns]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def costs() -> str:
    """Each shipped suite's measured costs: CPU seconds a run per game x method, and a sweep's."""
    from practice_bench.costs import duration, makespan, stored
    from practice_bench.suites import get_suite

    lines = []
    for name, known in sorted(stored().items()):
        suite = get_suite(name)
        seeds = len(suite.seeds)
        methods = sorted({method for runs in known["runs"].values() for method in runs})
        lines += [
            f"**{name} v{known['version']}** (digest `{known['digest']}`; {seeds} seeds; "
            f"measured on {known['machine']}, {known['measured']}; CPU seconds a run, the mean "
            "over its seeds):",
            "",
            "| game | matches | " + " | ".join(methods) + " | all runs, CPU |",
            "|" + " --- |" * (len(methods) + 3),
        ]
        every = []
        for game, runs in sorted(known["runs"].items()):
            cells = [f"{runs[m]:,.1f}" if m in runs else "" for m in methods]
            total = sum(runs.values()) * seeds
            every += [cost for cost in runs.values() for _ in range(seeds)]
            lines.append(
                f"| {game} | {known['matches'][game]:,} | "
                + " | ".join(cells)
                + f" | {total:,.0f} s ({duration(total)}) |"
            )
        lines += [
            "",
            f"The whole sweep ({len(every)} runs): {sum(every):,.0f} s of CPU, "
            f"{duration(makespan(every, 2))} of wall time on 2 workers, "
            f"{duration(makespan(every, 4))} on 4 (its runs sent longest first to the first free "
            "worker, as the harness sends them).",
            "",
        ]
    return "\n".join(lines)


def _sweep_span(folder: Path) -> float | None:
    """Seconds from the first complete run's start to the last one's end in ``folder``, from
    each run's record (when it finished, how long it took); None without complete runs."""
    from datetime import datetime, timedelta

    from practice_bench.results import load_runs

    spans = [
        (finished - timedelta(seconds=run.record["seconds"]), finished)
        for run in load_runs(folder)
        if run.status == "complete"
        for finished in [datetime.fromisoformat(run.record["finished"])]
    ]
    if not spans:
        return None
    return (max(end for _, end in spans) - min(start for start, _ in spans)).total_seconds()


def bench_cost() -> str:
    """What ``make bench`` (the quick suite, two workers) costs, from its measured runs."""
    from practice_bench.costs import duration, makespan, stored
    from practice_bench.suites import get_suite

    suite = get_suite("quick")
    known = stored()["quick"]
    if known["version"] != suite.version:
        return f"The quick suite v{suite.version} has no measured costs yet.\n"
    runs = [cost for costs in known["runs"].values() for cost in costs.values()]
    every = [cost for cost in runs for _ in suite.seeds]
    folder = f"{STUDY}/quick_v{suite.version}"
    span = _sweep_span(ROOT / folder) if (ROOT / folder).is_dir() else None
    text = (
        f"The quick suite v{suite.version}'s {len(every)} runs took {sum(every):,.0f} s of CPU "
        f"(measured on {known['machine']}, {known['measured']}): two at a time, about "
        f"{duration(makespan(every, 2))} of wall time"
        + (
            ""
            if span is None
            else f"; the sweep that made them ran {duration(span)} from its first run's start "
            "to its last one's end"
        )
        + ".\n"
    )
    side_by_side = ROOT / folder / "suite_cost.json"
    if side_by_side.is_file():
        measured = json.loads(side_by_side.read_text())
        text += _side_by_side(measured, suite.version, folder, every)
    return text


# How a side-by-side measure was made where its research log says so and its suite_cost.json
# does not, keyed by (suite version, the day measured): said only for that measure.
SIDE_BY_SIDE_NOTES: Mapping[tuple[int, str], str] = {
    (7, "2026-12-25"): (
        "it timed one tuning seed (100), not the evaluation's, and shared the two cores with the "
        "board's scoring (one scored run at a time)"
    ),
}


def _side_by_side(
    measured: Mapping[str, Any], version: int, folder: str, runs: Sequence[float] = ()
) -> str:
    """The sentence on a quick suite's side-by-side cost against version 6 (its suite_cost.json),
    and why it differs from the CPU seconds of the suite's measured ``runs``."""
    sample = (
        "whole runs"
        if measured["seconds"] >= 100
        else f"the first {measured['seconds']:g} % of every run's blocks"
    )
    why = ""
    note = SIDE_BY_SIDE_NOTES.get((version, measured["measured"]))
    if runs and note is not None and measured["suite_cost_current_cpu_s"] > sum(runs):
        why = (
            f"; version {version}'s figure is above its {len(runs)} runs' {sum(runs):,.0f} s: "
            f"{note}"
        )
    return (
        f"Side by side with version 6 on one machine ({measured['machine']}, "
        f"{measured['measured']}; {sample} of one seed of every game × method of both suites, "
        f"scaled to the whole suites: `python notebooks/study/v7_candidate/suite_cost.py "
        f"{measured['seconds']:g} {folder}`): version 6 {measured['suite_cost_v6_cpu_s']:,.0f} s "
        f"of CPU, version {version} {measured['suite_cost_current_cpu_s']:,.0f} s, "
        f"{measured['suite_cost_ratio']:.3f} of version 6's{why}.\n"
    )


def tuning_cost() -> str:
    """What trying a method on the quick suite costs (submitting's step 2), from costs.json: each
    method's runs, and `--methods <method>,match_only` on two workers."""
    from practice_bench.costs import duration, makespan, stored, what_was_timed
    from practice_bench.suites import get_suite

    suite = get_suite("quick")
    known = stored()["quick"]
    if known["version"] != suite.version:
        return f"The quick suite v{suite.version} has no measured costs yet.\n"
    seeds = len(suite.seeds)
    methods = sorted({method for runs in known["runs"].values() for method in runs})
    runs = {
        method: [known["runs"][game][method] for game in known["runs"] for _ in suite.seeds]
        for method in methods
    }
    order = sorted(methods, key=lambda method: sum(runs[method]))
    cpu = ", ".join(f"{method} {duration(sum(runs[method]))}" for method in order)
    walls = {
        method: makespan(runs[method] + runs["match_only"], 2)
        for method in methods
        if method != "match_only"
    }
    cheapest, costliest = min(walls, key=walls.__getitem__), max(walls, key=walls.__getitem__)
    return (
        f"From quick v{suite.version}'s measured runs (`practice_bench/released/costs.json`: "
        f"{known['machine']}, {known['measured']}, seeds {min(suite.seeds)}–{max(suite.seeds)}, "
        f"{what_was_timed(known)}), a method's {len(suite.games) * seeds} runs take {cpu} of "
        f"CPU; with match_only beside it, two runs at a time, about "
        f"{duration(walls[cheapest])} of wall time ({cheapest}) to {duration(walls[costliest])} "
        f"({costliest}).\n"
    )


def _board() -> tuple[Any, str, list[dict[str, Any]]]:
    """The current quick suite, its board's folder and the entries scored there."""
    from practice_bench.suites import get_suite

    suite = get_suite("quick")
    folder = f"leaderboards/quick-v{suite.version}/entries"
    paths = sorted((ROOT / folder).glob("*/entry.json"))
    return suite, folder, [json.loads(path.read_text()) for path in paths]


def _scored_where(entries: Sequence[Mapping[str, Any]]) -> str:
    """The machines and dates entries were scored on, in words."""
    machines = sorted(
        {
            f"a {e['machine']['cores']}-core {e['machine']['cpu_model']} with "
            f"{e['machine']['torch_capability']} kernels"
            for e in entries
        }
    )
    dates = sorted({e["scored"][:10] for e in entries})
    return f"{' and '.join(machines)}, {' to '.join(dict.fromkeys([dates[0], dates[-1]]))}"


def _replayed(entry: Mapping[str, Any]) -> float:
    return sum(run.get("replay_seconds") or 0.0 for run in entry["runs"])


def scoring_cost() -> str:
    """What scoring each entry of the current quick board took, from its entry.json."""
    suite, folder, entries = _board()
    if not entries:
        return f"No entry of the quick suite v{suite.version} has been scored yet.\n"
    lines = [
        f"The quick suite v{suite.version}'s board (`{folder}/`, scored on "
        f"{_scored_where(entries)}), from each entry.json: `seconds`, the wall time of the whole "
        "scoring; its runs' `seconds`, each sandboxed run's wall time; their `replay_seconds`, "
        "the replay of every match:",
        "",
        "| entry | scoring, wall | its runs | the replay | the replay's share |",
        "| --- | --- | --- | --- | --- |",
    ]
    for entry in sorted(entries, key=lambda e: e["seconds"]):
        runs = sum(run["seconds"] or 0.0 for run in entry["runs"])
        replayed = _replayed(entry)
        lines.append(
            f"| {entry['entry']} | {entry['seconds']:,.0f} s | {runs:,.0f} s | "
            f"{replayed:,.1f} s | {replayed / entry['seconds']:.0%} |".replace("%", " %")
        )
    return "\n".join(lines) + "\n"


def scoring_time() -> str:
    """The sentence on what scoring an entry of the current quick board took (submitting's step
    3), from its entries."""
    from practice_bench.costs import duration

    suite, _, entries = _board()
    if not entries:
        return f"No entry of the quick suite v{suite.version} has been scored yet.\n"
    fastest = min(entries, key=lambda e: e["seconds"])
    slowest = max(entries, key=lambda e: e["seconds"])
    replays = sorted(_replayed(entry) for entry in entries)
    return (
        f"On {_scored_where(entries)}, scoring the entries of quick-v{suite.version} took "
        f"{duration(fastest['seconds'])} of wall time ({fastest['entry']}) to "
        f"{duration(slowest['seconds'])} ({slowest['entry']}), every run's replay included "
        f"({replays[0]:.0f}–{replays[-1]:.0f} s of it).\n"
    )


PAPER_COST = ROOT / STUDY / "paper_cost" / "paper_cost.json"


def _paper_hours(measured: Mapping[str, Any], game: str, method: str) -> str:
    """A paper run's estimated CPU time, as a range (or the corridor's measured time)."""
    from practice_bench.costs import duration

    key = f"paper_cost_{game}_{method}_hours"
    if key in measured:
        return duration(measured[key] * 3600)
    return f"{duration(measured[key + '_low'] * 3600)} – {duration(measured[key + '_high'] * 3600)}"


def paper_cost() -> str:
    """The paper suite's estimated cost a run on the machine of paper_cost.json, as a table."""
    from practice_bench.suites import get_suite

    if not PAPER_COST.is_file():
        return "The paper suite's cost on a CPU is not measured yet.\n"
    measured = json.loads(PAPER_COST.read_text())
    suite = get_suite("paper")
    games = list(suite.games)
    lines = [
        "| method | " + " | ".join(games) + " |",
        "|" + " --- |" * (len(games) + 1),
    ]
    for method in suite.methods:
        cells = [_paper_hours(measured, game, method) for game in games]
        lines.append(f"| {method} | " + " | ".join(cells) + " |")
    return (
        f"CPU time of one run of the paper suite v{suite.version} on {measured['machine']} "
        f"({measured['measured']}; `python notebooks/study/paper_cost/measure.py`, which runs "
        "`practice-bench perf --only paper-cost`): Pong's and PacMan's estimated from a few "
        "blocks of each method on pixels, with matches as long as the random player's (the low "
        "figure) or the reference player's (the high one); the corridor's played whole.\n\n"
        + "\n".join(lines)
        + "\n"
    )


def paper_cost_sentence() -> str:
    """The README's sentence on what a paper-suite run costs on a CPU."""
    from practice_bench.costs import duration

    if not PAPER_COST.is_file():
        return ""
    measured = json.loads(PAPER_COST.read_text())
    ranges = []
    for game in ("pong", "pacman"):
        low = min(
            v
            for k, v in measured.items()
            if k.startswith(f"paper_cost_{game}_") and k.endswith("_hours_low")
        )
        high = max(
            v
            for k, v in measured.items()
            if k.startswith(f"paper_cost_{game}_") and k.endswith("_hours_high")
        )
        ranges.append(f"{duration(low * 3600)} to {duration(high * 3600)}")
    return (
        f"The paper suite (pixels, the paper's budgets) is for a GPU; on {measured['machine']} a "
        f"Pong run of it would take an estimated {ranges[0]} of CPU and a PacMan run {ranges[1]}, "
        "by method and by how long the learner's matches last ([per game and method]"
        "(docs/harness/suites.md#what-a-suite-costs)).\n"
    )


_TITLES = {"pong": "Pong", "pacman": "PacMan"}


def anchors() -> str:
    """Every shipped suite's anchors: the random and the reference player's mean match return."""
    from practice_bench.suites import get_suite, known_suites

    suites = [get_suite(name) for name in known_suites()]
    games = list(dict.fromkeys(game for suite in suites for game in suite.games))
    lines = [
        "| suite | seeds | " + " | ".join(f"{g} random / reference" for g in games) + " |",
        "|" + " --- |" * (len(games) + 2),
    ]
    for suite in suites:
        cells = []
        for game in games:
            entry = suite.games.get(game)
            if entry is None or entry.random_score is None:
                cells.append("")
            else:
                cells.append(f"{_signed(entry.random_score)} / {_signed(entry.reference_score)}")
        seeds = f"{min(suite.seeds)}–{max(suite.seeds)}"
        lines.append(f"| {suite.name} | {seeds} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _signed(value: float) -> str:
    """Two decimals with a true minus sign, as the prose writes scores."""
    return f"{value:.2f}".replace("-", "−")


def headline() -> str:
    """The current quick suite's final scores per game and method, and P(> match_only)."""
    import practice_bench
    from practice_bench.report import report_table
    from practice_bench.suites import get_suite

    suite = get_suite("quick")
    folder = f"{STUDY}/quick_v{suite.version}"
    table = report_table(practice_bench.load_results(ROOT / folder))
    games = [game for game in table["game"].unique() if game != "all"]

    def interval(row: Any, key: str) -> str:
        if math.isnan(row[key]):
            return "—"
        low, high = row[f"{key}_low"], row[f"{key}_high"]
        return f"{row[key]:.3g} [{low:.3g}, {high:.3g}]".replace("-", "−")

    lines = [
        "| method | "
        + " | ".join(f"{game}, final" for game in games)
        + " | all games, P(> match_only) |",
        "|" + " --- |" * (len(games) + 2),
    ]
    for method in table[table["game"] == games[0]]["method"]:
        rows = table[table["method"] == method].set_index("game")
        cells = [interval(rows.loc[game], "final_mean") for game in games]
        cells.append(interval(rows.loc["all"], "poi") if "all" in rows.index else "—")
        lines.append(f"| {method} | " + " | ".join(cells) + " |")
    seeds = sorted(table[table["game"] == games[0]]["seeds"].unique())
    return (
        f"The quick suite v{suite.version} (`{folder}`, seeds "
        f"{min(suite.seeds)}–{max(suite.seeds)}): the final score, the mean match return over a "
        "run's last 10 % of matches, mean over seeds [95 % stratified-bootstrap interval]; "
        "P(> match_only): the probability that a run of the method beats one of match_only on "
        "the final score, the three games as strata"
        + ("" if seeds == [len(suite.seeds)] else f" ({seeds} seeds a method)")
        + ".\n\n"
        + "\n".join(lines)
        + "\n"
    )


def board() -> str:
    """The quick suite's newest published board, its README.md as ``practice-bench leaderboard
    build`` made it, with its links to other boards' files made plain text and its figures'
    paths made relative to the page that includes it; headings one level down."""
    boards = sorted(
        (int(path.parent.name.rpartition("-v")[2]), path)
        for path in (ROOT / "leaderboards").glob("quick-v*/README.md")
    )
    if not boards:
        return "No board of the quick suite has been published yet.\n"
    _, path = boards[-1]
    folder = Path("..", "..", path.parent.relative_to(ROOT)).as_posix()

    def relink(found: re.Match[str]) -> str:
        bang, text, target = found.groups()
        if re.match(r"[a-z]+:|#|/", target):
            return found.group(0)
        if bang:  # a figure: the same file, seen from docs/leaderboard/
            return f"![{text}]({folder}/{target})"
        return text  # a link to another board's files, which are not pages of this site

    text = path.read_text().split("\n", 1)[1]  # its own title: the page has one
    text = re.sub(r"(!?)\[([^\]]*)\]\(([^)\s]+)\)", relink, text)
    return re.sub(r"^(#+) ", r"#\1 ", text, flags=re.MULTILINE)


def cli_reference() -> str:
    """Every command of the typer app: its help, its usage line, its arguments and options."""
    import typer
    import typer.main

    from practice_bench.cli import app

    root = typer.main.get_command(app)
    lines: list[str] = []

    def escape(text: str) -> str:
        return text.replace("|", "\\|").replace("\n", " ")

    def describe(command: Any, path: list[str], parent: Any) -> None:
        context = typer.Context(command, info_name=path[-1], parent=parent)
        name = " ".join(path)
        depth = min(len(path), 4)
        label = "cli-" + "-".join(path[1:]) if len(path) > 1 else "cli"
        lines.extend([f"({label})=", "", "#" * depth + f" `{name}`", ""])
        if command.help:
            lines.extend([command.help.strip(), ""])
        pieces = command.collect_usage_pieces(context)
        lines.extend(["```text", f"{name} {' '.join(pieces)}", "```", ""])
        records = [
            (param.param_type_name, param.get_help_record(context))
            for param in command.get_params(context)
        ]
        shown = [(kind, record) for kind, record in records if record is not None]
        if shown:
            lines.extend(["| argument or option | what it is |", "| --- | --- |"])
            for _, (names, help_text) in shown:
                lines.append(f"| `{escape(names)}` | {escape(help_text)} |")
            lines.append("")
        if hasattr(command, "list_commands"):
            for sub in command.list_commands(context):
                describe(command.get_command(context, sub), [*path, sub], context)

    describe(root, ["practice-bench"], None)
    return "\n".join(lines)


GENERATORS: Mapping[str, Callable[[], str]] = {
    "costs.md": costs,
    "paper-cost.md": paper_cost,
    "bench-cost.md": bench_cost,
    "tuning-cost.md": tuning_cost,
    "scoring-cost.md": scoring_cost,
    "scoring-time.md": scoring_time,
    "anchors.md": anchors,
    "headline.md": headline,
    "board.md": board,
    "cli.md": cli_reference,
}


def generate(target: Path = GENERATED) -> list[Path]:
    """Write every generated file under ``target``; returns their paths."""
    written = []
    for name, arguments in REPORTS.items():
        path = target / "reports" / f"{name}.md"
        write(path, report(*shlex.split(arguments)))
        written.append(path)
    for name, (folder, game, columns) in TABLES.items():
        path = target / "tables" / f"{name}.md"
        write(path, study_table(folder, game, columns))
        written.append(path)
    for name, make in GENERATORS.items():
        write(target / name, make())
        written.append(target / name)
    return written


HEADLINE_START = "<!-- headline: made by `python docs/_ext/bench_docs.py --readme`; do not edit -->"
HEADLINE_END = "<!-- /headline -->"


def readme_with_headline(text: str) -> str:
    """README.md's text with what ``make bench`` costs and the headline table, between the
    markers, made afresh."""
    before, start, rest = text.partition(HEADLINE_START)
    _, end, after = rest.partition(HEADLINE_END)
    if not start or not end:
        raise ValueError(f"README.md lacks the markers {HEADLINE_START!r} ... {HEADLINE_END!r}")
    cost = bench_cost() + paper_cost_sentence()
    return f"{before}{HEADLINE_START}\n{cost}\n{headline()}{HEADLINE_END}{after}"


def _on_builder_inited(app: Any) -> None:
    generate()


def _docstring_sections_are_local(document: Any) -> None:
    """Make the section titles of docstrings implicit targets again.

    MyST's ``eval-rst`` registers every name of the nodes it parses as an explicit target, so
    the games' manuals, which share section titles ("Version history"), would clash as global
    labels; a docstring's sections are only ever linked from within their page.
    """
    from docutils import nodes

    for section in document.findall(nodes.section):
        if "docstring of" in str(section.source or ""):
            for name in section["names"]:
                if document.nametypes.get(name):
                    document.nametypes[name] = False


def setup(app: Any) -> dict[str, Any]:
    """The Sphinx extension: generate everything before the sources are read."""
    from docutils import transforms

    class DocstringSections(transforms.Transform):
        default_priority = 100  # before Sphinx's StandardDomain collects explicit labels

        def apply(self, **kwargs: Any) -> None:
            _docstring_sections_are_local(self.document)

    app.connect("builder-inited", _on_builder_inited)
    app.add_transform(DocstringSections)
    return {"parallel_read_safe": True, "parallel_write_safe": True}


def main(argv: Sequence[str]) -> int:
    if list(argv) == ["--readme"]:
        readme = ROOT / "README.md"
        readme.write_text(readme_with_headline(readme.read_text()))
        print(f"wrote the headline table into {readme}")
        return 0
    if not argv:
        for path in generate():
            print(path.relative_to(ROOT))
        return 0
    print("usage: python docs/_ext/bench_docs.py [--readme]", file=sys.stderr)
    return 2


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
