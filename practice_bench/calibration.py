"""How fast this machine runs the benchmark, against the machine its stored costs were measured on.

A calibration plays a fixed workload: the first block of quick v6's Pong match_only run and the
first 20 blocks of its PacMan one (seed 100, from the frozen release in
``practice_bench/released/quick-v6.json``), each in a fresh process set up as a run's process is,
and adds their CPU seconds (about 3 s on the 2-core AMD EPYC, AVX2). ``released/calibration.json``
holds that figure for each machine some stored costs were measured on (each suite's costs name
theirs); this machine's figure over the costs' machine's is the factor an estimate is scaled by
(0.4 would be a host that runs the code 2.5x faster). A machine's figure is measured once for
each version of the code and kept in the user's cache (``$PRACTICE_BENCH_CACHE``, else
``$XDG_CACHE_HOME/practice-bench``, else ``~/.cache/practice-bench``).
``python -m practice_bench.calibration`` prints this machine's figure and its factor against
each reference; ``--write`` stores this machine's figure as its reference (where costs are
measured).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import sys
from dataclasses import dataclass
from datetime import date
from importlib import resources
from pathlib import Path
from typing import Any

# (game, blocks) of quick v6's match_only runs: Pong's pymunk and 16-copy A2C, PacMan's grid
# features and conv trunk, in about equal parts.
WORKLOAD = (("pong", 1), ("pacman", 20))
REFERENCE = "calibration.json"


@dataclass(frozen=True)
class Speed:
    """This machine's calibration figure against the reference machine's."""

    factor: float  # this machine's CPU seconds for the workload over the reference's
    seconds: float
    reference: dict[str, Any]

    def describe(self) -> str:
        return (
            f"scaled by {self.factor:.2f} to this machine, whose calibration took "
            f"{self.seconds:.1f} s of CPU against {self.reference['cpu_seconds']:.1f} s on "
            f"{self.reference['machine']}"
        )


def measure() -> float:
    """The workload's CPU seconds on this machine, each part in a fresh process."""
    from practice_bench.perf.suite_cost import play_blocks, released_v6

    suite = released_v6().to_json()
    total = 0.0
    for game, blocks in WORKLOAD:
        try:
            measured = play_blocks(suite, game, "match_only", blocks)
        except RuntimeError as error:
            raise RuntimeError(f"calibration on {game} failed: {error}") from None
        total += measured["first"] + measured["rest"]
    return total


def references() -> dict[str, Any]:
    """The stored figures: the workload, and each reference machine's CPU seconds for it."""
    text = resources.files("practice_bench.released").joinpath(REFERENCE).read_text()
    return json.loads(text)


def reference(machine: str) -> dict[str, Any]:
    """The workload's figure on ``machine`` ("CPU model, capability", as costs name it)."""
    known = references()["machines"]
    if machine not in known:
        raise ValueError(
            f"no calibration figure for {machine!r} (figures for: {', '.join(sorted(known))})"
        )
    return {"machine": machine, **known[machine]}


def cache_folder() -> Path:
    if os.environ.get("PRACTICE_BENCH_CACHE"):
        return Path(os.environ["PRACTICE_BENCH_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "practice-bench"


def _machine_key() -> str:
    """This machine and this code: what a cached figure holds for."""
    from practice_bench.leaderboard.machine import IDENTITY, machine
    from practice_bench.provenance import source_digest

    host = machine()
    facts = {name: host[name] for name in IDENTITY} | {"source": source_digest()}
    return hashlib.sha256(json.dumps(facts, sort_keys=True).encode()).hexdigest()[:16]


def here(machine: str) -> Speed:
    """This machine's speed against ``machine``'s, measured now or read from the cache."""
    known = reference(machine)
    path = cache_folder() / f"calibration-{_machine_key()}.json"
    try:
        seconds = float(json.loads(path.read_text())["cpu_seconds"])
    except (OSError, ValueError, KeyError, TypeError):
        seconds = measure()
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            partial = path.with_suffix(f".{os.getpid()}.tmp")
            partial.write_text(json.dumps({"cpu_seconds": seconds}) + "\n")
            partial.replace(path)  # whole or not at all, when two sweeps calibrate at once
        except OSError:
            pass  # a read-only home: the figure is measured again next time
    return Speed(seconds / known["cpu_seconds"], seconds, known)


def scale(expected: Any) -> Any:
    """``expected`` (a costs.Estimate) on this machine; as it was, saying why, where the
    calibration could not run."""
    try:
        speed = here(expected.machine)
    except (RuntimeError, OSError, ValueError) as error:
        basis = f"{expected.basis}; not scaled to this machine: {error}"
        return dataclasses.replace(expected, basis=basis)
    return expected.scaled(speed)


def main(argv: list[str] | None = None) -> int:
    from practice_bench.leaderboard.machine import machine

    args = sys.argv[1:] if argv is None else argv
    if "--write" in args:
        host = machine()
        name = f"{host['cpu_model']}, {host['torch_capability']}"
        stored = references()
        if stored["workload"] != [list(part) for part in WORKLOAD]:
            stored = {"workload": [list(part) for part in WORKLOAD], "machines": {}}
        # The least of three: other work on the machine only ever adds to a figure.
        stored["machines"][name] = {
            "cpu_seconds": round(min(measure() for _ in range(3)), 3),
            "measured": date.today().isoformat(),
        }
        target = Path(__file__).parent / "released" / REFERENCE
        target.write_text(json.dumps(stored, indent=2, sort_keys=True) + "\n")
        print(f"wrote {target}: {stored['machines'][name]['cpu_seconds']} s on {name}")
        return 0
    for name in sorted(references()["machines"]):
        speed = here(name)
        print(f"{speed.seconds:.2f} s of CPU; {speed.describe()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
