"""Quick v7's tuning sweep, on tuning seeds 100-102 only (issue 34).

    python notebooks/study/v7_tuning/sweep.py learner    # stage 1: match_only's learner sweep
    python notebooks/study/v7_tuning/sweep.py methods    # stage 2: every practice method's own
    python notebooks/study/v7_tuning/sweep.py table      # the settings tried and their scores
    python notebooks/study/v7_tuning/sweep.py chosen     # the chosen settings, as JSON

Tuning is equal between methods: match_only sweeps LEARNER_SWEEP (SETTINGS settings a game) and
every practice method then sweeps SETTINGS values of its own key option (METHOD_SWEEPS) on the
learner settings match_only chose; extra_matches has no option of its own and runs once on them.
A setting's tuning score is the mean over the seeds of the normalised final (the mean match
return of the last 10 % of matches, 0 = the random player, 1 = the reference player); each
method keeps its best. Every run is a fresh process; each finished run appends a line to
runs.jsonl, and a rerun skips the runs already there, so the sweep resumes where it stopped.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Mapping
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE.parent / "v7_screen"))
from trial import changed_entry  # noqa: E402  (the screen's way of changing quick v6)

SETTINGS = 3
GAMES = ("corridor", "pong", "pacman")
CURVE_POINTS = 20


@dataclass(frozen=True)
class Plan:
    """A sweep: where its runs go, its seeds, the candidate's changes to quick v6 per game, and
    the settings match_only and each practice method sweep."""

    runs: Path
    seeds: tuple[int, ...]
    candidate: Mapping[str, Mapping[str, Any]]
    learner_sweep: Mapping[str, list[dict[str, Any]]]
    method_sweeps: Mapping[str, Mapping[str, list[dict[str, Any]]]]
    # The seeds of the random and reference players' matches that normalise the finals (None:
    # the plan's seeds).
    anchor_seeds: tuple[int, ...] | None = None


# The candidate's changes to quick v6, chosen for cost on tuning seeds 100-102
# (../v7_screen/README.md): PacMan's A2C without convolutions, on a window of 2 rows and 4
# columns either side of pacman, with 128 units, 8 env copies and 16-step windows, for 6,000
# matches with a practice episode of 50 cycles after each; meta_gradient's η step on 250 replayed
# samples with its diagnostics every 50 steps; Pong with 400 matches and 250 practice steps
# after each.
CANDIDATE: Mapping[str, Mapping[str, Any]] = {
    "corridor": {},
    "pong": {"matches": 400, "practice_after": [250, "steps"]},
    "pacman": {
        "learner": {
            "grid_conv": [],
            "grid_window": [2, 4],
            "hidden_sizes": [128],
            "num_envs": 8,
            "n_steps": 16,
        },
        "matches": 6000,
        "practice_env": {"max_cycles": 50},
        "methods": {"meta_gradient": {"batch_size": 250, "diagnostics_every": 50}},
    },
}

# match_only's learner sweep: the learning rate, the option the screen found results most
# sensitive to, in steps of √2: around quick v6's in PacMan and REINFORCE's default in the
# corridor; in Pong from the reproduction study's 1.4e-3 up, as its runs are shorter than v6's.
LEARNER_SWEEP: Mapping[str, list[dict[str, Any]]] = {
    "corridor": [{"learning_rate": rate} for rate in (0.007, 0.01, 0.014)],
    "pong": [{"learning_rate": rate} for rate in (0.0014, 0.002, 0.0028)],
    "pacman": [{"learning_rate": rate} for rate in (0.0014, 0.002, 0.0028)],
}

# Each practice method's key option, SETTINGS values around the one quick v6 uses: the practice
# reward's scale for random_reward, η's step size for meta_gradient (its default for A2C's
# replayed samples is 7e-4, REINFORCE's 0.01), the predictor's step size for reward_prediction.
METHOD_SWEEPS: Mapping[str, Mapping[str, list[dict[str, Any]]]] = {
    "random_reward": {
        game: [{"reward_scale": scale} for scale in (0.003, 0.01, 0.03)] for game in GAMES
    },
    "meta_gradient": {
        "corridor": [{"learning_rate": rate} for rate in (0.003, 0.01, 0.03)],
        "pong": [{"learning_rate": rate} for rate in (0.00023, 0.0007, 0.0021)],
        "pacman": [{"learning_rate": rate} for rate in (0.00023, 0.0007, 0.0021)],
    },
    "reward_prediction": {
        game: [{"learning_rate": rate} for rate in (0.0003, 0.001, 0.003)] for game in GAMES
    },
    "extra_matches": {game: [{}] for game in GAMES},
}


def candidate_changes(plan: Plan, game: str, learner: Mapping[str, Any] = {}) -> dict[str, Any]:
    """The plan's changes to quick v6's entry for ``game``, with ``learner`` options over them."""
    changes = dict(plan.candidate[game])
    changes["learner"] = {**changes.get("learner", {}), **learner}
    return changes


def setting_of(line: Mapping[str, Any]) -> tuple[str, str, str, str]:
    """A run's setting: its game, method, learner options and method options."""
    return (
        line["game"],
        line["method"],
        json.dumps(line["learner"], sort_keys=True),
        json.dumps(line["options"], sort_keys=True),
    )


def key(line: Mapping[str, Any]) -> str:
    """What identifies a run of the sweep."""
    parts = [line["game"], line["method"], line["learner"], line["options"], line["seed"]]
    return json.dumps(parts, sort_keys=True)


def done(plan: Plan) -> list[dict[str, Any]]:
    """The runs finished so far."""
    if not plan.runs.exists():
        return []
    return [json.loads(text) for text in plan.runs.read_text().splitlines() if text.strip()]


def play(task: dict[str, Any]) -> dict[str, Any]:
    """One run in this (fresh) process: its CPU seconds, env steps, final and curve."""
    import numpy as np

    from practice_bench.backends.allocator import keep_freed_memory
    from practice_bench.leaderboard.machine import machine
    from practice_bench.runner import make_run_config
    from practice_bench.threads import set_torch_threads
    from practice_bench.training import run

    keep_freed_memory()
    set_torch_threads()
    entry = changed_entry(task["game"], task["changes"])
    config = make_run_config(entry, task["method"], task["seed"], task["options"])
    started = time.process_time()
    records = list(run(config))
    spent = time.process_time() - started
    returns = np.array([r.match_return for r in records], dtype=float)
    low, high = task["anchors"]
    final = float(returns[-max(1, len(returns) // 10) :].mean())
    host = machine()
    kept = {name: value for name, value in task.items() if name != "changes"}
    return {
        **kept,
        "cpu_s": round(spent, 1),
        "env_steps": int(sum(r.match_env_steps + r.practice_env_steps for r in records)),
        "final": round(final, 3),
        "auc": round(float(returns.mean()), 3),
        "normalised": round((final - low) / (high - low), 4),
        "curve": [round(float(part.mean()), 2) for part in np.array_split(returns, CURVE_POINTS)],
        "cpu": f"{host['cpu_model']} ({host['torch_capability']})",
        "torch": host["torch"],
    }


def anchors(plan: Plan) -> dict[str, list[float]]:
    """Each game's random and reference scores in the candidate's match env on the seeds."""
    from practice_bench.anchors import measure_entry

    measured = {
        game: measure_entry(
            changed_entry(game, candidate_changes(plan, game)), plan.anchor_seeds or plan.seeds
        )
        for game in GAMES
    }
    return {game: [a.random_score, a.reference_score] for game, a in measured.items()}


def scores(lines: list[dict[str, Any]]) -> dict[tuple[str, str, str, str], list[float]]:
    """Each (game, method, learner, options) setting's normalised finals over its seeds."""
    table: dict[tuple[str, str, str, str], list[float]] = {}
    for line in lines:
        table.setdefault(setting_of(line), []).append(line["normalised"])
    return table


def normalised_auc(line: Mapping[str, Any]) -> float:
    """A run's mean match return over all its matches, normalised as its final is."""
    low, high = line["anchors"]
    return (line["auc"] - low) / (high - low)


def choices(
    plan: Plan, lines: list[dict[str, Any]]
) -> dict[tuple[str, str], tuple[str, str, str, str]]:
    """Each (game, method)'s chosen setting, once every setting of its sweep has run on every
    seed: the best tuning score, ties (the corridor's finals saturate) to the best mean
    normalised AUC, so that a setting that learns sooner wins."""
    runs: dict[tuple[str, str, str, str], list[dict[str, Any]]] = {}
    for line in lines:
        runs.setdefault(setting_of(line), []).append(line)
    ready: dict[tuple[str, str], list[tuple[str, str, str, str]]] = {}
    for setting, done_runs in runs.items():
        if len(done_runs) == len(plan.seeds):
            ready.setdefault(setting[:2], []).append(setting)

    def rank(setting: tuple[str, str, str, str]) -> tuple[float, float]:
        done_runs = runs[setting]
        final = sum(line["normalised"] for line in done_runs) / len(done_runs)
        auc = sum(normalised_auc(line) for line in done_runs) / len(done_runs)
        return round(final, 6), auc

    chosen = {}
    for (game, method), settings in ready.items():
        sweep = (
            plan.learner_sweep[game] if method == "match_only" else plan.method_sweeps[method][game]
        )
        if len(settings) == len(sweep):
            chosen[game, method] = max(settings, key=rank)
    return chosen


def chosen_learner(plan: Plan, lines: list[dict[str, Any]], game: str) -> dict[str, Any]:
    """match_only's best learner setting on ``game`` (all its seeds run), or an error."""
    chosen = choices(plan, [line for line in lines if line["stage"] == "learner"])
    if (game, "match_only") not in chosen:
        raise SystemExit(f"{game}: match_only's learner sweep is not finished; run stage learner")
    return json.loads(chosen[game, "match_only"][2])


def tasks(plan: Plan, stage: str, lines: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The stage's runs not yet in the plan's runs, costliest games first."""
    measured = anchors(plan)
    wanted = []
    for game in ("pacman", "pong", "corridor"):
        if stage == "learner":
            settings = [("match_only", learner, {}) for learner in plan.learner_sweep[game]]
        else:
            learner = chosen_learner(plan, lines, game)
            settings = [
                (method, learner, options)
                for method, sweeps in plan.method_sweeps.items()
                for options in sweeps[game]
            ]
        for method, learner, options in settings:
            for seed in plan.seeds:
                wanted.append(
                    {
                        "changes": candidate_changes(plan, game, learner),
                        "stage": stage,
                        "game": game,
                        "method": method,
                        "learner": learner,
                        "options": options,
                        "seed": seed,
                        "anchors": measured[game],
                    }
                )
    finished = {key(line) for line in lines}
    return [task for task in wanted if key(task) not in finished]


def sweep(plan: Plan, stage: str, workers: int = 2) -> None:
    """Run the stage's missing runs, appending each to the plan's runs as it ends."""
    todo = tasks(plan, stage, done(plan))
    print(f"{stage}: {len(todo)} runs to go", flush=True)
    with ProcessPoolExecutor(workers, max_tasks_per_child=1) as pool:
        for line in pool.map(play, todo):
            with plan.runs.open("a") as out:
                out.write(json.dumps(line, sort_keys=True) + "\n")
            print(
                f"{line['game']:8s} {line['method']:17s} {json.dumps(line['learner'])} "
                f"{json.dumps(line['options'])} seed {line['seed']}: "
                f"{line['normalised']:.3f} in {line['cpu_s']:.0f} s",
                flush=True,
            )


def table(plan: Plan, lines: list[dict[str, Any]]) -> str:
    """Markdown: every setting tried, its tuning score, its normalised AUC (the tie-break) and
    CPU seconds (with the machine they ran on), the chosen marked."""
    rows = [
        "| game | method | setting | seeds | normalised finals | tuning score | normalised AUC "
        "| CPU s a run | machine |"
    ]
    rows.append("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    grouped = scores(lines)
    chosen = set(choices(plan, lines).values())
    runs: dict[tuple[str, str, str, str], list[dict[str, Any]]] = {}
    for line in lines:
        runs.setdefault(setting_of(line), []).append(line)
    for setting, values in sorted(grouped.items(), key=lambda item: (item[0][:2], item[0][2:])):
        game, method, learner, options = setting
        done_runs = runs[setting]
        mark = " (chosen)" if setting in chosen else ""
        shown = options if method != "match_only" else learner
        finals = ", ".join(f"{value:.3f}" for value in values)
        auc = sum(normalised_auc(line) for line in done_runs) / len(done_runs)
        spent = sum(line["cpu_s"] for line in done_runs) / len(done_runs)
        machines = ", ".join(sorted({line["cpu"] for line in done_runs}))
        rows.append(
            f"| {game} | {method} | `{shown}` | {len(values)} | {finals} | "
            f"{sum(values) / len(values):.3f}{mark} | {auc:.3f} | {spent:.0f} | {machines} |"
        )
    return "\n".join(rows)


def chosen_settings(plan: Plan, lines: list[dict[str, Any]]) -> str:
    """The chosen settings as the suite takes them: each game's learner options and each
    practice method's options."""
    picked = choices(plan, lines)
    made: dict[str, dict[str, Any]] = {}
    for (game, method), setting in sorted(picked.items()):
        if method == "match_only":
            made.setdefault(game, {})["learner"] = json.loads(setting[2])
        elif json.loads(setting[3]):
            made.setdefault(game, {}).setdefault("methods", {})[method] = json.loads(setting[3])
    return json.dumps(made, indent=2, sort_keys=True)


def main(plan: Plan) -> None:
    stage = sys.argv[1] if len(sys.argv) > 1 else ""
    if stage in ("learner", "methods"):
        sweep(plan, stage)
    elif stage == "table":
        print(table(plan, done(plan)))
    elif stage == "chosen":
        print(chosen_settings(plan, done(plan)))
    else:
        raise SystemExit("usage: sweep.py learner | methods | table | chosen")


if __name__ == "__main__":
    main(
        Plan(
            runs=HERE / "runs.jsonl",
            seeds=(100, 101, 102),
            candidate=CANDIDATE,
            learner_sweep=LEARNER_SWEEP,
            method_sweeps=METHOD_SWEEPS,
        )
    )
