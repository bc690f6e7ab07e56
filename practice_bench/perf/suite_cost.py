"""What a whole quick suite costs, this version against version 6 (benchmark "suite-cost").

The sample is one run of every game x method of each suite, on tuning seed 100 (a cost is not a
result, so no evaluation seed is spent on it), each in a fresh process set up as a sweep's run
process is. Each plays the first ``seconds`` percent of its schedule's blocks (at least two;
``--seconds 100`` plays the full schedules): its first block, which pays for building the run,
counts once, and the mean of the others counts for every later block of the run; the run's
figure is then scaled by the suite's seeds to the whole suite. Version 6 comes from its frozen
release (practice_bench/released/quick-v6.json); the runs of the two alternate, game by game and
method by method, so that both see the same machine.

* suite_cost_v6_cpu_s, suite_cost_current_cpu_s: the two suites' estimated CPU seconds;
* suite_cost_ratio: the current suite's over version 6's (target <= 1/8, issue 34);
* suite_cost_longest_share: the longest run's CPU seconds over the current suite's wall time on
  2 workers (runs sent longest first to the first free worker, practice_bench/costs.py), target
  <= 1/4, so that both cores stay busy to the end.

An early prefix holds PacMan's and Pong's shortest matches (a learner that has not learned to
survive or to return the ball), so the scaled figures are below what full runs cost, and not by
the same factor for both suites: a learner that leaves the short early matches sooner is
understated more (the quick v7 candidate's 10 % prefix gave 0.114 of v6, its whole runs about a
quarter; docs/study/log/2026-12-24-quick-v7-candidate.md). ``--seconds 100`` plays the full
schedules, the measure to trust. From a shell: ``practice-bench perf --only suite-cost --seconds
2``.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from importlib import resources
from typing import Any

from practice_bench.costs import makespan

from . import Figure, at_most, benchmark

SEED = 100
WORKERS = 2

# One run's prefix in a fresh process: the suite as JSON on stdin; on stdout the CPU seconds of
# its first block (and of the blocks warming a replay buffer, where asked) and of the rest, and
# the rest's match steps and other (practice) steps.
_RUN = """
import json, sys, time
from practice_bench.backends.allocator import keep_freed_memory
from practice_bench.runner import make_run_config
from practice_bench.suites import Suite
from practice_bench.threads import set_torch_threads
from practice_bench.training import Session
keep_freed_memory()
set_torch_threads()
request = json.loads(sys.stdin.read())
suite = Suite.from_json(request["suite"])
config = make_run_config(suite.entry(request["game"]), request["method"], request["seed"])
started = time.process_time()
session = Session(config)
session.play_block(0)
warm = 1
method = session.method
buffer = getattr(method, "buffer", None)
batch = getattr(getattr(method, "options", None), "batch_size", None)
# A meta-gradient's η step replays a batch from its buffer: time it only once the batch is whole.
left = session.blocks - request["blocks"]  # the timed blocks must still fit the run
while request["warm_until_batch"] and buffer is not None and batch and len(buffer) < batch:
    if warm >= left:
        break
    session.play_block(warm)
    warm += 1
first = time.process_time() - started
match_steps = other_steps = 0
for block in range(warm, warm + request["blocks"] - 1):
    for record in session.play_block(block):
        match_steps += record.match_env_steps
        other_steps += record.practice_env_steps
rest = time.process_time() - started - first
print(json.dumps({
    "first": first, "rest": rest, "blocks": session.blocks, "warm_blocks": warm,
    "rest_match_steps": match_steps, "rest_other_steps": other_steps,
}))
"""


def released_quick(version: int) -> Any:
    """Quick suite ``version`` as it was released (practice_bench/released/quick-v<N>.json)."""
    from practice_bench.suites import Suite

    name = f"quick-v{version}.json"
    folder = resources.files("practice_bench.released")
    if not folder.joinpath(name).is_file():
        frozen = sorted(item.name for item in folder.iterdir() if item.name.startswith("quick-v"))
        raise ValueError(f"quick v{version} is not frozen; frozen: {', '.join(frozen)}")
    return Suite.from_json(folder.joinpath(name).read_text()).validate()


def released_v6() -> Any:
    return released_quick(6)


def prefix_blocks(blocks: int, percent: float) -> int:
    """The blocks of a run's prefix: ``percent`` of its ``blocks``, at least two (the first,
    which pays for building the run, is counted once; the others are scaled)."""
    return min(blocks, max(2, math.ceil(blocks * min(percent, 100.0) / 100.0)))


def run_prefix(suite: Any, game: str, method: str, percent: float) -> dict[str, float]:
    """A prefix of the run in a fresh process: CPU seconds of its first block (with the run's
    construction) and of the rest, and the run's blocks."""
    entry = suite.entry(game)
    copies = int(getattr(make_config(entry).learner_config(), "num_envs", 1))
    blocks = prefix_blocks(math.ceil(entry.schedule.matches / copies), percent)
    return {**play_blocks(suite.to_json(), game, method, blocks), "played": blocks}


def play_blocks(
    suite: str, game: str, method: str, blocks: int, warm_until_batch: bool = False
) -> dict[str, float]:
    """The first ``blocks`` blocks of ``method``'s run on ``game`` of ``suite`` (as JSON), on
    seed SEED, in a fresh process set up as a run's: the CPU seconds of the first block and of
    the rest, the run's blocks, and the match and other env steps of the rest. With
    ``warm_until_batch``, blocks after the first join it (untimed: ``warm_blocks``) until a
    method's replay buffer holds its batch, so that the rest replays whole batches."""
    request = {
        "suite": suite,
        "game": game,
        "method": method,
        "seed": SEED,
        "blocks": blocks,
        "warm_until_batch": warm_until_batch,
    }
    done = subprocess.run(
        [sys.executable, "-c", _RUN],
        input=json.dumps(request),
        capture_output=True,
        text=True,
        check=False,
    )
    if done.returncode != 0:
        raise RuntimeError(f"{game}/{method}: {done.stderr.strip()[-400:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def make_config(entry: Any) -> Any:
    from practice_bench.runner import make_run_config

    return make_run_config(entry, "match_only", SEED)


def estimate(suite: Any, game: str, method: str, percent: float) -> float:
    """The CPU seconds of one full run of ``method`` on ``game``, from its prefix: the first
    block once, the mean of the others for every block after it."""
    measured = run_prefix(suite, game, method, percent)
    if measured["played"] >= measured["blocks"]:
        return measured["first"] + measured["rest"]
    per_block = measured["rest"] / (measured["played"] - 1)
    return measured["first"] + per_block * (measured["blocks"] - 1)


def measure(percent: float, candidate: Any = None) -> dict[str, Any]:
    """The sample of both suites, version 6 and ``candidate`` (a Suite; by default the shipped
    quick suite)."""
    from practice_bench.suites import get_suite

    suites = {"v6": released_v6(), "current": candidate or get_suite("quick")}
    runs: dict[str, dict[tuple[str, str], float]] = {name: {} for name in suites}
    pairs = sorted(
        {
            (game, method)
            for suite in suites.values()
            for game in suite.games
            for method in suite.methods
        }
    )
    for game, method in pairs:
        for name, suite in suites.items():
            if game in suite.games and method in suite.methods:
                runs[name][(game, method)] = estimate(suite, game, method, percent)
    totals = {name: sum(runs[name].values()) * len(suites[name].seeds) for name in suites}
    return {
        "runs": runs,
        "totals": totals,
        "versions": {name: suite.version for name, suite in suites.items()},
        "seeds": {name: len(suite.seeds) for name, suite in suites.items()},
    }


@benchmark("suite-cost", by_name_only=True)
def suite_cost(seconds: float) -> list[Figure]:
    return figures(measure(seconds), seconds)


def figures(measured: dict[str, Any], seconds: float) -> list[Figure]:
    """The benchmark's figures from :func:`measure`'s sample of ``seconds`` percent."""
    totals, runs = measured["totals"], measured["runs"]
    longest_key, longest = max(runs["current"].items(), key=lambda item: item[1])
    seeds = measured["seeds"]["current"]
    wall = makespan([cost for cost in runs["current"].values() for _ in range(seeds)], WORKERS)
    current = f"quick v{measured['versions']['current']}"
    note = f"{seconds:g} % of every run's blocks on seed {SEED}, scaled to the whole suite"
    return [
        Figure("suite_cost_v6_cpu_s", totals["v6"], "CPU s", note=f"quick v6 (the anchor); {note}"),
        Figure("suite_cost_current_cpu_s", totals["current"], "CPU s", note=current),
        at_most(
            "suite_cost_ratio",
            totals["current"] / totals["v6"],
            1 / 8,
            "ratio",
            "of v6's CPU seconds",
        ),
        at_most(
            "suite_cost_longest_share",
            longest / wall,
            1 / 4,
            "ratio",
            f"of the suite's wall time on {WORKERS} workers",
        ),
    ] + [
        Figure(
            f"suite_cost_{name}_{game}_{method}_cpu_s",
            value,
            "CPU s",
            note="the longest run" if (game, method) == longest_key and name == "current" else "",
        )
        for name in runs
        for (game, method), value in sorted(runs[name].items())
    ]
