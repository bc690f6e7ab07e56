"""How fast this machine runs the benchmark, against the machine its stored costs were measured on.

A calibration plays a fixed workload: the first block of quick v6's Pong match_only run and the
first 20 blocks of its PacMan one (seed 100, from the frozen release in
``practice_bench/released/quick-v6.json``), each in a fresh process set up as a run's process is,
and adds their CPU seconds (about 3 s on the 2-core AMD EPYC, AVX2). ``released/calibration.json``
holds that figure as measured on the machine the stored costs come from; this machine's figure
over it is the factor the costs are scaled by (0.4 would be an AVX-512 host that runs the code
2.5x faster). A machine's figure is measured once for each version of the code and kept in the
user's cache (``$PRACTICE_BENCH_CACHE``, else ``$XDG_CACHE_HOME/practice-bench``, else
``~/.cache/practice-bench``). ``python -m practice_bench.calibration`` prints this machine's
figure and factor; ``--write`` stores the figure as the reference (on the costs' machine only).
"""

from __future__ import annotations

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


def reference() -> dict[str, Any]:
    """The workload's figure on the machine the stored costs were measured on."""
    text = resources.files("practice_bench.released").joinpath(REFERENCE).read_text()
    return json.loads(text)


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


def here() -> Speed:
    """This machine's speed against the reference, measured now or read from the cache."""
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
    known = reference()
    return Speed(seconds / known["cpu_seconds"], seconds, known)


def scale(expected: Any) -> Any:
    """``expected`` (a costs.Estimate) on this machine; as it was, saying why, where the
    calibration could not run."""
    from practice_bench.costs import Estimate

    try:
        speed = here()
    except (RuntimeError, OSError, ValueError) as error:
        basis = f"{expected.basis}; not scaled to this machine: {error}"
        return Estimate(expected.cpu_seconds, expected.wall_seconds, basis, expected.guessed)
    return expected.scaled(speed)


def main(argv: list[str] | None = None) -> int:
    from practice_bench.leaderboard.machine import machine

    args = sys.argv[1:] if argv is None else argv
    if "--write" in args:
        host = machine()
        # The least of three: other work on the machine only ever adds to a figure.
        made = {
            "cpu_seconds": round(min(measure() for _ in range(3)), 3),
            "machine": f"{host['cpu_model']}, {host['torch_capability']}",
            "measured": date.today().isoformat(),
            "workload": [list(part) for part in WORKLOAD],
        }
        target = Path(__file__).parent / "released" / REFERENCE
        target.write_text(json.dumps(made, indent=2) + "\n")
        print(f"wrote {target}: {made['cpu_seconds']} s")
        return 0
    speed = here()
    print(f"{speed.seconds:.2f} s of CPU; {speed.describe()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
