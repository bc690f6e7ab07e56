"""`practice-bench perf`: speed figures, each against an anchor measured in the same run.

Each area (a game, the learners) contributes a module of benchmarks; a benchmark is a function of
the measuring time per item that returns :class:`Figure` values. Figures are flat, so that
``--json`` prints one object and later runs can be compared key by key.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass

# One module per area; each registers its benchmarks with @benchmark when imported.
BENCHMARK_MODULES: tuple[str, ...] = (
    "practice_bench.perf.pong",
    "practice_bench.perf.pacman",
    "practice_bench.perf.corridor",
    "practice_bench.perf.agents",
    "practice_bench.perf.harness",
    "practice_bench.perf.replay",
    "practice_bench.perf.suite_cost",
    "practice_bench.perf.paper_cost",
)


@dataclass(frozen=True)
class Figure:
    """One measured figure."""

    key: str  # the flat JSON key, e.g. "pong_pixels_steps_per_s"
    value: float | None  # None when it could not be measured (the note says why)
    unit: str  # "steps/s", "ratio", "MB", ...
    target: str = ""  # the target in words, e.g. ">= 3x ale_pong_steps_per_s"
    met: bool | None = None  # whether the target is met; None without a target or a value
    note: str = ""


BenchmarkFn = Callable[[float], list[Figure]]
_BENCHMARKS: dict[str, BenchmarkFn] = {}
# Benchmarks run only when named (--only): whole suites' sweeps, minutes rather than seconds.
_BY_NAME_ONLY: set[str] = set()


def benchmark(name: str, by_name_only: bool = False) -> Callable[[BenchmarkFn], BenchmarkFn]:
    """Register ``fn(seconds) -> list[Figure]`` under ``name`` (used by --only); one
    ``by_name_only`` is left out of a run of all of them."""

    def register(fn: BenchmarkFn) -> BenchmarkFn:
        _BENCHMARKS[name] = fn
        if by_name_only:
            _BY_NAME_ONLY.add(name)
        return fn

    return register


def available() -> dict[str, BenchmarkFn]:
    for module in BENCHMARK_MODULES:
        importlib.import_module(module)
    return dict(_BENCHMARKS)


def run_benchmarks(names: Iterable[str] | None, seconds: float) -> list[Figure]:
    """Run the named benchmarks (when ``names`` is None, all but those run by name only), in
    registration order."""
    benchmarks = available()
    chosen = [b for b in benchmarks if b not in _BY_NAME_ONLY] if names is None else list(names)
    unknown = [name for name in chosen if name not in benchmarks]
    if unknown:
        raise ValueError(f"unknown benchmarks {unknown}; known: {', '.join(benchmarks) or 'none'}")
    figures: list[Figure] = []
    for name in chosen:
        figures.extend(benchmarks[name](seconds))
    return figures


def at_least(key: str, value: float | None, target: float, unit: str, what: str = "") -> Figure:
    """A figure with a ">= target" goal."""
    met = None if value is None else value >= target
    return Figure(key, value, unit, f">= {target:g}{(' ' + what) if what else ''}", met)


def at_most(key: str, value: float | None, target: float, unit: str, what: str = "") -> Figure:
    """A figure with a "<= target" goal."""
    met = None if value is None else value <= target
    return Figure(key, value, unit, f"<= {target:g}{(' ' + what) if what else ''}", met)
