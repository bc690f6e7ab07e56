"""What the leaderboard's replay of every match costs (benchmark "replay").

For each game of the quick suite, a prefix of a match_only run (as many matches as fill the
measuring time) is played in this process with its actions recorded, then replayed
(practice_bench/match_replay.py), and both are timed in CPU seconds:

* replay_<game>_steps_per_s: env steps replayed a second; the anchor, measured alongside, is
  the run's own env steps a second (replay_<game>_run_steps_per_s);
* replay_<game>_cost: the replay's CPU seconds over the run's (target <= 0.05). match_only is
  the cheapest run per env step, so this is the replay's largest share of any method's scoring.

From a shell: ``practice-bench perf --only replay``.
"""

from __future__ import annotations

import time

from . import Figure, at_most, benchmark

MATCHES_PER_SECOND = {"corridor": 400, "pong": 8, "pacman": 40}  # on a 2-core AVX2 EPYC


def measure(game: str, matches: int) -> dict[str, float]:
    """A match_only run of ``matches`` on the quick suite's ``game`` and its replay, timed."""
    from practice_bench.agents.methods.registry import get_method
    from practice_bench.match_replay import ActionLog, check_run
    from practice_bench.runner import make_run_config
    from practice_bench.suites import get_suite
    from practice_bench.training import run

    entry = get_suite("quick").with_overrides(matches=matches).entry(game)
    config = make_run_config(entry, "match_only", 100)

    actions = ActionLog()
    started = time.process_time()
    records = [record.row() for record in run(config, "checksum", actions)]
    run_seconds = time.process_time() - started
    method = get_method("match_only")
    facts = check_run(
        config.to_dict(), method.practises, method.plays_extra_matches, actions.as_bytes(), records
    )
    steps = sum(record["match_env_steps"] for record in records)
    return {
        "steps": steps,
        "run_seconds": run_seconds,
        "replay_seconds": facts["seconds"],
    }


@benchmark("replay")
def replay(seconds: float) -> list[Figure]:
    figures = []
    for game, rate in MATCHES_PER_SECOND.items():
        measured = measure(game, max(4, round(rate * seconds)))
        note = f"match_only, {measured['steps']:,} match steps, seed 100 (a tuning seed)"
        figures += [
            Figure(
                f"replay_{game}_steps_per_s",
                measured["steps"] / max(measured["replay_seconds"], 1e-9),
                "steps/s",
                note=note,
            ),
            Figure(
                f"replay_{game}_run_steps_per_s",
                measured["steps"] / max(measured["run_seconds"], 1e-9),
                "steps/s",
                note="the anchor: the run's own env steps a second",
            ),
            at_most(
                f"replay_{game}_cost",
                measured["replay_seconds"] / max(measured["run_seconds"], 1e-9),
                0.05,
                "ratio",
                "of the run's CPU seconds",
            ),
        ]
    return figures
