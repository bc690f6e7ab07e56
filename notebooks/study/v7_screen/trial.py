"""A whole tuning-seed run of quick v6 (or of the quick suite as it is now) with some settings
changed, on any game.

    python notebooks/study/v7_screen/trial.py NAME METHOD SEED GAME '{"learner": {...}}' [OUT]

The JSON may hold ``learner`` (learner options), ``method`` (the method's options), ``matches``,
``practice_after`` ([amount, unit]), ``practice_env`` (practice env kwargs), ``both_envs``
(kwargs of the match and practice envs both, e.g. ``{"obs_type": "directions"}``) and ``base``
("v6", the default; "v7", the released version 7; or "quick": the quick suite of this
checkout). Appends one JSON line to OUT
(default: trials.jsonl beside this file): CPU seconds, env steps, the final (the mean of the last
10 % of matches), its normalised value against anchors measured on seeds 100-102 in the same
match env, and the curve at 10 / 30 / 50 / 75 / 100 % of the run. Tuning seeds only.
"""

from __future__ import annotations

import dataclasses
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from practice_bench.anchors import measure_entry
from practice_bench.backends.allocator import keep_freed_memory
from practice_bench.leaderboard.machine import machine
from practice_bench.perf.suite_cost import released_quick
from practice_bench.runner import make_run_config
from practice_bench.schedule import Budget, EnvConfig
from practice_bench.suites.quick import suite as quick_suite
from practice_bench.threads import set_torch_threads
from practice_bench.training import run

HERE = Path(__file__).parent
ANCHOR_SEEDS = [100, 101, 102]


def changed_entry(game: str, changes: dict[str, Any]) -> Any:
    """Quick v6's entry for ``game`` (or the current quick suite's) with ``changes`` applied."""
    base = changes.get("base", "v6")
    if base not in ("v6", "v7", "quick"):
        raise ValueError(
            f"base={base!r}: 'v6' or 'v7' (released quick v6, v7) or 'quick' (this checkout's)"
        )
    entry = (quick_suite() if base == "quick" else released_quick(int(base[1:]))).entry(game)
    schedule = entry.schedule
    if "matches" in changes:
        schedule = schedule.replace(matches=changes["matches"])
    if "practice_after" in changes:
        amount, unit = changes["practice_after"]
        schedule = schedule.replace(practice_after=Budget(amount, unit))
    if "practice_env" in changes:
        env = schedule.practice_env
        schedule = schedule.replace(
            practice_env=EnvConfig(env.game, {**env.kwargs, **changes["practice_env"]})
        )
    if "both_envs" in changes:  # kwargs of the match env and the practice env alike
        schedule = schedule.replace(
            **{
                name: EnvConfig(env.game, {**env.kwargs, **changes["both_envs"]})
                for name, env in (
                    ("match_env", schedule.match_env),
                    ("practice_env", schedule.practice_env),
                )
            }
        )
    methods = {name: dict(values) for name, values in entry.method_options.items()}
    for name, values in changes.get("methods", {}).items():
        methods[name] = {**methods.get(name, {}), **values}
    return dataclasses.replace(
        entry,
        schedule=schedule,
        learner_options={**entry.learner_options, **changes.get("learner", {})},
        method_options=methods,
    )


def main() -> None:
    keep_freed_memory()
    set_torch_threads()
    threadpool_limits(1)  # numpy's BLAS on one thread, as in a sweep's run processes
    name, method, seed, game = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
    changes = json.loads(sys.argv[5]) if len(sys.argv) > 5 else {}
    entry = changed_entry(game, changes)
    anchors = measure_entry(entry, ANCHOR_SEEDS)
    started = time.process_time()
    records = list(run(make_run_config(entry, method, seed)))
    spent = time.process_time() - started
    returns = np.array([r.match_return for r in records])
    n = len(returns)
    curve = {
        f"{p}%": round(float(returns[max(0, n * p // 100 - n // 10) : n * p // 100].mean()), 2)
        for p in (10, 30, 50, 75, 100)
    }
    final = float(returns[-max(1, n // 10) :].mean())
    low, high = anchors.random_score, anchors.reference_score
    host = machine()
    line = {
        "name": name,
        "game": game,
        "method": method,
        "seed": seed,
        "changes": changes,
        "cpu_s": round(spent, 1),
        "env_steps": int(sum(r.match_env_steps + r.practice_env_steps for r in records)),
        "final": round(final, 2),
        "normalised": round((final - low) / (high - low), 3),
        "anchors": [low, high],
        "curve": curve,
        "cpu": f"{host['cpu_model']} ({host['torch_capability']})",
    }
    with open(sys.argv[6] if len(sys.argv) > 6 else HERE / "trials.jsonl", "a") as out:
        out.write(json.dumps(line) + "\n")
    print(json.dumps(line), flush=True)


if __name__ == "__main__":
    main()
