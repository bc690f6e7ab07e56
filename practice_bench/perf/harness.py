"""Harness speed: what workers buy, and what Ray costs, on the same sweep.

* harness_workers_speedup: the wall time of a sweep with ``--workers 1`` divided by its wall time
  with ``--workers 2`` (target >= 1.8 on 2 cores).
* harness_ray_overhead: the Ray backend's wall time on the same sweep, 2 workers, over the local
  backend's, minus 1 (target <= 5 %).
* harness_sandbox_overhead (benchmark "sandbox"): the same sweep with every worker slot in the
  bubblewrap sandbox the leaderboard scores in, over the plain local backend's, minus 1
  (target <= 5 %); not measured where bubblewrap is absent.

* harness_fresh_process_overhead_* (benchmark "fresh_process", run only when named: ``practice-bench
  perf --only fresh_process``): what one fresh process per run costs, on the
  quick suite's corridor (5 seeds x its methods, at the suite's own matches) and on the whole
  smoke suite: each sweep's wall time with a process per run over its wall time with each worker
  slot running its runs in its own process one after another (as before; LocalBackend's
  reuse_process), minus 1, in % (target <= 5 % on the quick suite). The two ways alternate
  which goes first, round by round, after a warm-up of each.
* harness_lock_refusal_s (benchmark "lock"): the wall time from starting ``practice-bench run
  --out DIR`` to its exit while DIR's lock is held, as a second sweep meets a first (the median
  of 5; target <= 1 s).

One-off start-up costs are measured apart, before the sweeps compared: the local Ray instance's
start (harness_ray_start_s; a cluster starts once, not per sweep), and a first tiny sweep on each
backend, which starts the local worker slots or Ray's worker processes (harness_*_warm_up_s).

Every wall time is the whole sweep as `practice-bench run` makes it (planning, worker start-up,
the runs, writing results). By default the sweep is the quick suite's corridor runs of every
registered method, 4 seeds, with as many matches as keep it to a few seconds per item; from a
shell, the same measurement on any suite::

    python -m practice_bench.perf.harness --suite quick --games corridor --rounds 3
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from . import Figure, at_least, at_most, benchmark

SPEEDUP_TARGET = 1.8
RAY_OVERHEAD_TARGET = 0.05
SANDBOX_OVERHEAD_TARGET = 0.05
MATCHES_PER_SECOND = 30  # matches per run per measuring second: ~10 s sweeps at the default 2 s


def _sweep_seconds(plan_args: dict, backend: object) -> float:
    from practice_bench.runner import plan_sweep, run_sweep

    with tempfile.TemporaryDirectory(prefix="practice-bench-perf-") as out:
        start = time.perf_counter()
        plan = plan_sweep(out=Path(out), **plan_args)
        summary = run_sweep(plan, backend)  # type: ignore[arg-type]
        seconds = time.perf_counter() - start
    if summary.failed:
        raise RuntimeError(f"the perf sweep had failed runs: {summary.failed}")
    return seconds


def measure(
    suite_name: str = "quick",
    games: Sequence[str] = ("corridor",),
    seeds: Sequence[int] = (0, 1, 2, 3),
    matches: int | None = None,
    rounds: int = 1,
) -> dict[str, float]:
    """Median sweep wall times (s) on local x1, local x2 and Ray x2, the medians of the rounds'
    ratios (speedup: x1 / x2; ray_ratio: Ray x2 / local x2), and the start-up times."""
    import ray

    from practice_bench.agents.methods.registry import METHODS
    from practice_bench.backends import LocalBackend, RayBackend
    from practice_bench.suites import get_suite

    suite = get_suite(suite_name).with_overrides(matches=matches)
    methods = [method for method in suite.methods if method in METHODS]
    plan_args = {"suite": suite, "games": list(games), "methods": methods, "seeds": list(seeds)}
    samples: dict[str, list[float]] = {"local_1": [], "local_2": [], "ray_2": []}
    start = time.perf_counter()
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    ray_start = time.perf_counter() - start
    # One tiny sweep on each backend first: the worker slots' and Ray's worker start-up happen
    # once per command, not per run, and are reported apart from the sweeps compared.
    warm_up = {**plan_args, "suite": suite.with_overrides(matches=1), "seeds": list(seeds)[:1]}
    try:
        local_warm_up = _sweep_seconds(warm_up, LocalBackend(2))
        ray_warm_up = _sweep_seconds(warm_up, RayBackend(workers=2))
        # Each round measures the sweeps compared back to back, so that a ratio within a round
        # sees the same load from the rest of the machine; the figures are the rounds' medians.
        for _ in range(rounds):
            samples["local_2"].append(_sweep_seconds(plan_args, LocalBackend(2)))
            samples["ray_2"].append(_sweep_seconds(plan_args, RayBackend(workers=2)))
            samples["local_1"].append(_sweep_seconds(plan_args, LocalBackend(1)))
    finally:
        ray.shutdown()
    pairs = {"speedup": ("local_1", "local_2"), "ray_ratio": ("ray_2", "local_2")}
    ratios = {
        name: [a / b for a, b in zip(samples[top], samples[bottom], strict=True)]
        for name, (top, bottom) in pairs.items()
    }
    return {
        **{name: statistics.median(values) for name, values in samples.items()},
        **{name: statistics.median(values) for name, values in ratios.items()},
        "ray_start": ray_start,
        "local_warm_up": local_warm_up,
        "ray_warm_up": ray_warm_up,
        "runs": len(games) * len(methods) * len(seeds),
    }


def figures(seconds: dict[str, float], note: str) -> list[Figure]:
    """The figures of a ``measure`` result."""
    return [
        at_least(
            "harness_workers_speedup",
            seconds["speedup"],
            SPEEDUP_TARGET,
            "ratio",
            "x: workers 1 / workers 2 wall time",
        ),
        at_most(
            "harness_ray_overhead",
            seconds["ray_ratio"] - 1,
            RAY_OVERHEAD_TARGET,
            "fraction",
            "ray / local - 1, 2 workers",
        ),
        Figure("harness_sweep_local_1_s", seconds["local_1"], "s", note=note),
        Figure("harness_sweep_local_2_s", seconds["local_2"], "s", note=note),
        Figure("harness_sweep_ray_2_s", seconds["ray_2"], "s", note=note),
        Figure("harness_ray_start_s", seconds["ray_start"], "s", note="ray.init, local instance"),
        Figure(
            "harness_local_warm_up_s",
            seconds["local_warm_up"],
            "s",
            note="first sweep: worker slots start + 1-match runs",
        ),
        Figure(
            "harness_ray_warm_up_s",
            seconds["ray_warm_up"],
            "s",
            note="first sweep: Ray worker start + 1-match runs",
        ),
    ]


def measure_sandbox(
    suite_name: str = "quick",
    games: Sequence[str] = ("corridor",),
    seeds: Sequence[int] = (0, 1, 2, 3),
    matches: int | None = None,
    rounds: int = 1,
) -> dict[str, float] | None:
    """Median wall times (s) of a sweep on the local backend, 2 workers, plain and sandboxed,
    and the median of the rounds' ratios; None where there is no sandbox."""
    from practice_bench.agents.methods.registry import METHODS
    from practice_bench.backends import LocalBackend
    from practice_bench.backends.sandbox import find_sandbox
    from practice_bench.suites import get_suite

    sandbox, _ = find_sandbox()
    if sandbox is None:
        return None
    suite = get_suite(suite_name).with_overrides(matches=matches)
    methods = [method for method in suite.methods if method in METHODS]
    plan_args = {"suite": suite, "games": list(games), "methods": methods, "seeds": list(seeds)}
    plain: list[float] = []
    sandboxed: list[float] = []
    for turn in range(rounds):  # alternating which goes first, so that neither is always warmer
        order = (False, True) if turn % 2 == 0 else (True, False)
        for inside in order:
            seconds = _sweep_seconds(
                plan_args, LocalBackend(2, sandbox=sandbox if inside else None)
            )
            (sandboxed if inside else plain).append(seconds)
    ratios = [a / b for a, b in zip(sandboxed, plain, strict=True)]
    return {
        "plain": statistics.median(plain),
        "sandboxed": statistics.median(sandboxed),
        "ratio": statistics.median(ratios),
        "runs": len(games) * len(methods) * len(seeds),
    }


@benchmark("sandbox")
def sandbox(seconds: float) -> list[Figure]:
    matches = max(10, round(MATCHES_PER_SECOND * seconds))
    measured = measure_sandbox(matches=matches, rounds=2)
    if measured is None:
        from practice_bench.backends.sandbox import find_sandbox

        return [Figure("harness_sandbox_overhead", None, "fraction", note=find_sandbox()[1])]
    note = f"quick suite's corridor, {int(measured['runs'])} runs x {matches} matches, 2 workers"
    return [
        at_most(
            "harness_sandbox_overhead",
            measured["ratio"] - 1,
            SANDBOX_OVERHEAD_TARGET,
            "fraction",
            "sandboxed / plain - 1",
        ),
        Figure("harness_sweep_plain_s", measured["plain"], "s", note=note),
        Figure("harness_sweep_sandboxed_s", measured["sandboxed"], "s", note=note),
    ]


FRESH_PROCESS_TARGET = 5.0  # % of the quick suite's corridor sweep (issue 14)
FRESH_PROCESS_ROUNDS = 3
# The sweeps the fresh-process cost is measured on (plan_sweep's arguments but the suite's name).
FRESH_PROCESS_PLANS: dict[str, dict[str, Any]] = {
    "quick_corridor": {"suite": "quick", "games": ["corridor"], "seeds": [0, 1, 2, 3, 4]},
    "smoke": {"suite": "smoke"},
}


def measure_fresh_process(
    plans: dict[str, dict[str, Any]] | None = None,
    rounds: int = FRESH_PROCESS_ROUNDS,
    workers: int = 2,
) -> dict[str, dict[str, float]]:
    """For each plan: the median wall times (s) of its sweep with a fresh process per run and
    with runs reusing their slot's process, and the median of the rounds' overheads in %
    (fresh / reused - 1); ``plans`` default to FRESH_PROCESS_PLANS. Each plan entry gives a
    suite's name and optionally games, methods (default: the suite's registered ones), seeds and
    matches (an override)."""
    from practice_bench.agents.methods.registry import METHODS
    from practice_bench.backends import LocalBackend
    from practice_bench.suites import get_suite

    measured = {}
    for name, given in (plans or FRESH_PROCESS_PLANS).items():
        arguments = dict(given)
        suite = get_suite(str(arguments.pop("suite")))
        suite = suite.with_overrides(matches=arguments.pop("matches", None))
        arguments.setdefault("methods", [m for m in suite.methods if m in METHODS])
        plan_args = {"suite": suite, **arguments}
        # A first sweep of each way: the files and libraries read, each way's slots started once.
        warm_up = {**plan_args, "suite": suite.with_overrides(matches=1), "seeds": [suite.seeds[0]]}
        for reuse in (False, True):
            _sweep_seconds(warm_up, LocalBackend(workers, reuse_process=reuse))
        times: dict[bool, list[float]] = {False: [], True: []}
        for turn in range(rounds):  # alternating which goes first, so that neither is warmer
            for reuse in (False, True) if turn % 2 == 0 else (True, False):
                backend = LocalBackend(workers, reuse_process=reuse)
                times[reuse].append(_sweep_seconds(plan_args, backend))
        overheads = [100 * (f / r - 1) for f, r in zip(times[False], times[True], strict=True)]
        runs = len(arguments.get("games", suite.games)) * len(arguments["methods"])
        measured[name] = {
            "fresh": statistics.median(times[False]),
            "reused": statistics.median(times[True]),
            "overhead_percent": statistics.median(overheads),
            "runs": runs * len(arguments.get("seeds", suite.seeds)),
        }
    return measured


def fresh_process_figures(measured: dict[str, dict[str, float]], rounds: int) -> list[Figure]:
    """The figures of a ``measure_fresh_process`` result."""
    found = []
    for name, values in measured.items():
        note = f"{name}: {int(values['runs'])} runs, median of {rounds} rounds"
        what = "% fresh process per run / reused process - 1"
        key = f"harness_fresh_process_overhead_{name}"
        if name == "quick_corridor":
            found.append(at_most(key, values["overhead_percent"], FRESH_PROCESS_TARGET, "%", what))
        else:
            found.append(Figure(key, values["overhead_percent"], "%", note=what))
        found.append(Figure(f"harness_sweep_fresh_{name}_s", values["fresh"], "s", note=note))
        found.append(Figure(f"harness_sweep_reused_{name}_s", values["reused"], "s", note=note))
    return found


@benchmark("fresh_process", by_name_only=True)
def fresh_process(seconds: float) -> list[Figure]:
    """Whole sweeps at the suites' own sizes (minutes); ``seconds`` does not shorten them."""
    return fresh_process_figures(measure_fresh_process(), FRESH_PROCESS_ROUNDS)


LOCK_REFUSAL_TARGET_S = 1.0  # a second sweep into a directory in use is refused within it
LOCK_REFUSAL_ROUNDS = 5


def _command_line() -> list[str]:
    """How a user starts the command line: the installed script beside this Python, or the
    same entry point through ``-c`` where it is not installed."""
    script = Path(sys.executable).with_name("practice-bench")
    if script.is_file():
        return [str(script)]
    return [sys.executable, "-c", "from practice_bench.cli import main; main()"]


def measure_lock_refusal(rounds: int = LOCK_REFUSAL_ROUNDS) -> dict[str, float]:
    """Wall seconds from starting ``practice-bench run --out DIR`` to its exit while this
    process holds DIR's lock, as a second sweep meets a first one: the median and the slowest
    of ``rounds``, and whether every one was refused (exit code 2, naming the holder)."""
    from practice_bench.results_lock import results_lock

    seconds, refused = [], True
    with tempfile.TemporaryDirectory(prefix="practice-bench-perf-") as out:
        command = [*_command_line(), "run", "--suite", "smoke", "--out", out]
        with results_lock(Path(out)):
            for _ in range(rounds):
                start = time.perf_counter()
                second = subprocess.run(command, capture_output=True, text=True)
                seconds.append(time.perf_counter() - start)
                refused &= second.returncode == 2 and "is in use by another sweep" in second.stdout
    return {"median": statistics.median(seconds), "slowest": max(seconds), "refused": refused}


@benchmark("lock")
def lock(seconds: float) -> list[Figure]:
    """The refusal of a second sweep is a process start and the command line's imports."""
    measured = measure_lock_refusal()
    if not measured["refused"]:
        raise RuntimeError("a sweep into a locked results directory was not refused")
    note = f"median of {LOCK_REFUSAL_ROUNDS}; slowest {measured['slowest']:.2f} s"
    return [
        at_most(
            "harness_lock_refusal_s",
            measured["median"],
            LOCK_REFUSAL_TARGET_S,
            "s",
            "from the second sweep's start to its refusal",
        ),
        Figure("harness_lock_refusal_slowest_s", measured["slowest"], "s", note=note),
    ]


@benchmark("harness")
def harness(seconds: float) -> list[Figure]:
    matches = max(10, round(MATCHES_PER_SECOND * seconds))
    measured = measure(matches=matches)
    note = f"quick suite's corridor, {int(measured['runs'])} runs x {matches} matches"
    return figures(measured, note)


def main(
    suite: str = "quick",
    games: str = "corridor",
    seeds: str = "0-3",
    matches: int | None = None,
    rounds: int = 1,
    sandboxed: bool = False,
) -> None:
    """Print the harness figures for a sweep of SUITE (default: the quick suite's corridor);
    with --sandboxed, the sandbox's cost on it instead."""
    from practice_bench.cli.parsing import parse_names, parse_seeds

    if sandboxed:
        cost = measure_sandbox(
            suite, parse_names(games, "games"), parse_seeds(seeds), matches, rounds
        )
        if cost is None:
            print("no sandbox here: bubblewrap is absent or cannot make namespaces")
            return
        print(
            f"plain {cost['plain']:.1f} s, sandboxed {cost['sandboxed']:.1f} s, sandboxed / plain "
            f"- 1 = {cost['ratio'] - 1:+.1%} ({int(cost['runs'])} runs, {rounds} round(s))"
        )
        return
    measured = measure(suite, parse_names(games, "games"), parse_seeds(seeds), matches, rounds)
    note = f"{suite} suite, {games}, {int(measured['runs'])} runs, {rounds} round(s)"
    for figure in figures(measured, note):
        value = f"{figure.value:.4g}" if figure.value is not None else "n/a"
        met = {True: "met", False: "NOT met", None: ""}[figure.met]
        print(f"{figure.key:28s} {value:>10s} {figure.unit:9s} {figure.target} {met} {figure.note}")


if __name__ == "__main__":
    import typer

    typer.run(main)
