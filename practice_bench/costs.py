"""What a sweep is expected to cost, said before it starts and set against what it took at its end.

A shipped suite's per-run costs are the CPU seconds its committed runs took (the mean over seeds
of each game x method), kept with the machine they ran on in ``practice_bench/released/costs.json``.
``python -m practice_bench.costs`` makes that file again from the study folders that hold the
runs (tests/harness/test_costs.py checks that it is what they give). A sweep's estimate adds up
its runs' costs (scaled by matches where the sweep overrides them), and its wall time is the
longest of its workers' queues when runs go to the first free worker longest first, as the
harness sends them. Costs are of the machine and the code of their date: the same code ran
2.2-3.1x faster on an AVX-512 host than on the AVX2 one these were measured on, so the estimate
names its machine, is scaled to this one by a calibration of a few seconds (calibration.py), and
the sweep's end says what it actually took.
"""

from __future__ import annotations

import heapq
import json
import statistics
import sys
from collections import Counter
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

REPOSITORY = Path(__file__).resolve().parents[1]
# The committed runs each shipped suite's costs are read from: study folders (sweeps' results)
# and, for the smoke suite, the built-in methods' leaderboard entries that ship with the project.
SOURCES: Mapping[str, Path] = {
    "quick": REPOSITORY / "notebooks" / "study" / "quick_v7",
    "repro": REPOSITORY / "notebooks" / "study" / "repro",
}
ENTRY_SOURCES: Mapping[str, Path] = {
    "smoke": REPOSITORY / "leaderboards" / "baselines" / "smoke-v3",
}


def derive(folder: Path) -> dict[str, Any]:
    """The costs of the complete runs under ``folder`` (a sweep's results directory, or a study
    packed from one)."""
    from practice_bench.results import load_runs

    identity = json.loads((folder / "suite.json").read_text())["identity"]
    seconds: dict[str, dict[str, list[float]]] = {}
    machines: Counter[str] = Counter()
    dates = []
    matches: dict[str, int] = {}
    for run in load_runs(folder):
        if run.status != "complete":
            continue
        game, method, record = run.game, run.method, run.record
        worker = record["worker"]
        seconds.setdefault(game, {}).setdefault(method, []).append(worker["cpu_seconds"])
        machine = worker.get("machine")  # runs before 2026-12-20 did not record it
        machines[
            f"{machine['cpu_model']}, {machine['torch_capability']}"
            if machine
            else "a machine its runs did not record"
        ] += 1
        dates.append(record["finished"][:10])
        matches[game] = record["matches"]
    return _summary(identity, machines, dates, matches, seconds, 1)


def derive_entries(folder: Path) -> dict[str, Any]:
    """The costs of leaderboard entries' complete runs under ``folder`` (one entry a method, as
    the shipped smoke baselines): each run's seconds as scoring timed it, sandbox included."""
    seconds: dict[str, dict[str, list[float]]] = {}
    machines: Counter[str] = Counter()
    dates: list[str] = []
    matches: dict[str, int] = {}
    suites: set[str] = set()
    for path in sorted(folder.glob("*/entry.json")):
        entry = json.loads(path.read_text())
        suites.add(json.dumps(entry["suite"], sort_keys=True))
        host = entry["machine"]
        machines[f"{host['cpu_model']}, {host['torch_capability']}"] += 1
        dates.append(entry["scored"][:10])
        for run in entry["runs"]:
            if run["outcome"] == "complete":
                game, method = run["game"], entry["entry"]
                seconds.setdefault(game, {}).setdefault(method, []).append(run["seconds"])
                matches[game] = max(matches.get(game, 0), run["matches_done"])
    if len(suites) != 1:
        raise ValueError(f"{folder}: entries of {len(suites)} suites; costs are of one suite")
    summary = _summary(json.loads(suites.pop()), machines, dates, matches, seconds, 2)
    return {**summary, "timed": "each sandboxed run's seconds"}


def _summary(
    suite: Mapping[str, Any],
    machines: Counter[str],
    dates: list[str],
    matches: Mapping[str, int],
    seconds: Mapping[str, Mapping[str, list[float]]],
    decimals: int,
) -> dict[str, Any]:
    """A suite's costs as costs.json keeps them: each game x method's mean seconds a run."""
    return {
        "version": suite["version"],
        "digest": suite["digest"],
        "machine": machines.most_common(1)[0][0],
        "measured": f"{min(dates)} to {max(dates)}" if min(dates) != max(dates) else dates[0],
        "matches": dict(sorted(matches.items())),
        "runs": {
            game: {
                method: round(statistics.fmean(values), decimals)
                for method, values in sorted(m.items())
            }
            for game, m in sorted(seconds.items())
        },
    }


def stored() -> dict[str, Any]:
    text = resources.files("practice_bench.released").joinpath("costs.json").read_text()
    return json.loads(text)


@dataclass(frozen=True)
class Estimate:
    """A sweep's expected CPU and wall seconds, and what they rest on."""

    cpu_seconds: float
    wall_seconds: float
    basis: str  # the measured runs the figures come from, in words
    guessed: tuple[str, ...] = ()  # methods without measured costs, counted as the costliest
    machine: str = ""  # the machine the costs were measured on ("CPU model, capability")

    def scaled(self, speed: Any) -> Estimate:
        """The estimate on a machine ``speed`` (a calibration.Speed) times as slow as the one the
        costs were measured on."""
        return Estimate(
            self.cpu_seconds * speed.factor,
            self.wall_seconds * speed.factor,
            f"{self.basis}; {speed.describe()}",
            self.guessed,
            self.machine,
        )

    def describe(self) -> str:
        said = (
            f"expected {duration(self.cpu_seconds)} of CPU, {duration(self.wall_seconds)} of "
            f"wall time ({self.basis})"
        )
        if self.guessed:
            said += (
                f"; {', '.join(self.guessed)} counted as the costliest measured method of each game"
            )
        return said


def duration(seconds: float) -> str:
    """``seconds`` in the unit a reader plans with."""
    if seconds < 1:
        return "under 1 s"
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def makespan(costs: Iterable[float], workers: int) -> float:
    """The wall time of runs sent longest first to whichever of ``workers`` is free first."""
    loads = [0.0] * max(1, workers)
    for cost in sorted(costs, reverse=True):
        heapq.heapreplace(loads, loads[0] + cost)
    return max(loads)


def estimate(suite: Any, jobs: Iterable[Any], workers: int) -> Estimate | None:
    """The cost of ``jobs`` of ``suite`` on ``workers``; None where the suite has no measured
    costs for its version."""
    known = stored().get(suite.name)
    if known is None or known["version"] != suite.version or not _measured_suite(suite, known):
        return None
    per_run, guessed = [], set()
    for job in jobs:
        game = job.run_id.split("/")[0]
        runs = known["runs"].get(game)
        if not runs:
            return None
        base = job.config["method"]
        if base in runs:
            cost = runs[base]
        else:
            cost = max(runs.values())
            guessed.add(base)
        matches = job.config["schedule"]["matches"]
        per_run.append(cost * matches / known["matches"][game])
    timed = what_was_timed(known)
    basis = (
        f"{suite.name} v{suite.version}'s runs as measured on {known['machine']}, "
        f"{known['measured']}, {timed}"
    )
    return Estimate(
        sum(per_run), makespan(per_run, workers), basis, tuple(sorted(guessed)), known["machine"]
    )


def what_was_timed(known: Mapping[str, Any]) -> str:
    """What a suite's stored costs time, in words (runs' CPU unless the entry says otherwise)."""
    return str(known.get("timed", "CPU seconds of each run, one torch thread a run"))


def _measured_suite(suite: Any, known: Mapping[str, Any]) -> bool:
    """Whether ``suite`` is the one the costs were measured on, or it with fewer or more matches
    (which the estimate scales by); a suite file under the same name and version, or other
    learner options, is another benchmark."""
    from practice_bench.suites import Suite, SuiteError, get_suite

    overrides = dict(suite.overrides)
    if set(overrides) - {"matches"}:
        return False
    try:
        shipped: Suite = get_suite(suite.name)
    except SuiteError:
        return False
    if shipped.digest != known["digest"]:
        return False
    return shipped.with_overrides(overrides.get("matches")).digest == suite.digest


def main(argv: list[str] | None = None) -> int:
    """Write released/costs.json from the study folders (``--check``: say whether it is so)."""
    args = sys.argv[1:] if argv is None else argv
    made = {name: derive(folder) for name, folder in SOURCES.items()}
    made |= {name: derive_entries(folder) for name, folder in ENTRY_SOURCES.items()}
    text = json.dumps(made, indent=2, sort_keys=True) + "\n"
    target = Path(__file__).parent / "released" / "costs.json"
    if "--check" in args:
        same = target.exists() and target.read_text() == text
        print("released/costs.json is up to date" if same else "released/costs.json differs")
        return 0 if same else 1
    target.write_text(text)
    print(f"wrote {target}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
