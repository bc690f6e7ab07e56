"""Quick v7's tuning sweep, on tuning seeds 100-102 only (issue 34).

    python notebooks/study/v7_tuning/sweep.py learner    # stage 1: match_only's learner sweep
    python notebooks/study/v7_tuning/sweep.py methods    # stage 2: every practice method's own
    python notebooks/study/v7_tuning/sweep.py table      # the settings tried and their scores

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
from pathlib import Path
from typing import Any

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE.parent / "v7_screen"))
from trial import changed_entry  # noqa: E402  (the screen's way of changing quick v6)

RUNS = HERE / "runs.jsonl"
SEEDS = (100, 101, 102)
SETTINGS = 3
GAMES = ("corridor", "pong", "pacman")
CURVE_POINTS = 20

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


def candidate_entry(game: str, learner: Mapping[str, Any] = {}) -> Any:
    """Quick v6's entry for ``game`` with CANDIDATE's changes and ``learner`` options over it."""
    changes = dict(CANDIDATE[game])
    changes["learner"] = {**changes.get("learner", {}), **learner}
    return changed_entry(game, changes)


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


def done() -> list[dict[str, Any]]:
    """The runs finished so far."""
    if not RUNS.exists():
        return []
    return [json.loads(text) for text in RUNS.read_text().splitlines() if text.strip()]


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
    entry = candidate_entry(task["game"], task["learner"])
    config = make_run_config(entry, task["method"], task["seed"], task["options"])
    started = time.process_time()
    records = list(run(config))
    spent = time.process_time() - started
    returns = np.array([r.match_return for r in records], dtype=float)
    low, high = task["anchors"]
    final = float(returns[-max(1, len(returns) // 10) :].mean())
    host = machine()
    return {
        **task,
        "cpu_s": round(spent, 1),
        "env_steps": int(sum(r.match_env_steps + r.practice_env_steps for r in records)),
        "final": round(final, 3),
        "auc": round(float(returns.mean()), 3),
        "normalised": round((final - low) / (high - low), 4),
        "curve": [round(float(part.mean()), 2) for part in np.array_split(returns, CURVE_POINTS)],
        "cpu": f"{host['cpu_model']} ({host['torch_capability']})",
        "torch": host["torch"],
    }


def anchors() -> dict[str, list[float]]:
    """Each game's random and reference scores in the candidate's match env on SEEDS."""
    from practice_bench.anchors import measure_entry

    measured = {game: measure_entry(candidate_entry(game), SEEDS) for game in GAMES}
    return {game: [a.random_score, a.reference_score] for game, a in measured.items()}


def scores(lines: list[dict[str, Any]]) -> dict[tuple[str, str, str, str], list[float]]:
    """Each (game, method, learner, options) setting's normalised finals over its seeds."""
    table: dict[tuple[str, str, str, str], list[float]] = {}
    for line in lines:
        table.setdefault(setting_of(line), []).append(line["normalised"])
    return table


def chosen_learner(lines: list[dict[str, Any]], game: str) -> dict[str, Any]:
    """match_only's best learner setting on ``game`` (all its seeds run), or an error."""
    table = scores([line for line in lines if line["stage"] == "learner"])
    ready = {
        setting: values
        for setting, values in table.items()
        if setting[0] == game and len(values) == len(SEEDS)
    }
    if len(ready) < len(LEARNER_SWEEP[game]):
        raise SystemExit(f"{game}: match_only's learner sweep is not finished; run stage learner")
    best = max(ready, key=lambda setting: sum(ready[setting]) / len(ready[setting]))
    return json.loads(best[2])


def tasks(stage: str, lines: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The stage's runs not yet in runs.jsonl, costliest games first."""
    measured = anchors()
    wanted = []
    for game in ("pacman", "pong", "corridor"):
        if stage == "learner":
            settings = [("match_only", learner, {}) for learner in LEARNER_SWEEP[game]]
        else:
            learner = chosen_learner(lines, game)
            settings = [
                (method, learner, options)
                for method, sweeps in METHOD_SWEEPS.items()
                for options in sweeps[game]
            ]
        for method, learner, options in settings:
            for seed in SEEDS:
                wanted.append(
                    {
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


def sweep(stage: str, workers: int = 2) -> None:
    """Run the stage's missing runs, appending each to runs.jsonl as it ends."""
    todo = tasks(stage, done())
    print(f"{stage}: {len(todo)} runs to go", flush=True)
    with ProcessPoolExecutor(workers, max_tasks_per_child=1) as pool:
        for line in pool.map(play, todo):
            with RUNS.open("a") as out:
                out.write(json.dumps(line, sort_keys=True) + "\n")
            print(
                f"{line['game']:8s} {line['method']:17s} {json.dumps(line['learner'])} "
                f"{json.dumps(line['options'])} seed {line['seed']}: "
                f"{line['normalised']:.3f} in {line['cpu_s']:.0f} s",
                flush=True,
            )


def table(lines: list[dict[str, Any]]) -> str:
    """Markdown: every setting tried, its tuning score and CPU seconds, the chosen marked."""
    rows = ["| game | method | setting | seeds | normalised finals | tuning score | CPU s a run |"]
    rows.append("| --- | --- | --- | --- | --- | --- | --- |")
    grouped = scores(lines)
    cost: dict[tuple[str, str, str, str], list[float]] = {}
    for line in lines:
        cost.setdefault(setting_of(line), []).append(line["cpu_s"])
    best: dict[tuple[str, str], float] = {}
    finished: dict[tuple[str, str], int] = {}
    for (game, method, _, _), values in grouped.items():
        mean = sum(values) / len(values)
        if len(values) == len(SEEDS):
            best[game, method] = max(best.get((game, method), -1e9), mean)
            finished[game, method] = finished.get((game, method), 0) + 1
    for game, method in list(best):  # a choice only once every setting of the sweep has run
        settings = LEARNER_SWEEP[game] if method == "match_only" else METHOD_SWEEPS[method][game]
        if finished[game, method] < len(settings):
            del best[game, method]
    for setting, values in sorted(grouped.items(), key=lambda item: (item[0][:2], item[0][2:])):
        game, method, learner, options = setting
        mean = sum(values) / len(values)
        mark = " (chosen)" if best.get((game, method)) == mean and len(values) == len(SEEDS) else ""
        shown = options if method != "match_only" else learner
        finals = ", ".join(f"{value:.3f}" for value in values)
        spent = sum(cost[setting]) / len(cost[setting])
        rows.append(
            f"| {game} | {method} | `{shown}` | {len(values)} | {finals} | "
            f"{mean:.3f}{mark} | {spent:.0f} |"
        )
    return "\n".join(rows)


def main() -> None:
    stage = sys.argv[1] if len(sys.argv) > 1 else ""
    if stage in ("learner", "methods"):
        sweep(stage)
    elif stage == "table":
        print(table(done()))
    else:
        raise SystemExit("usage: sweep.py learner | methods | table")


if __name__ == "__main__":
    main()
