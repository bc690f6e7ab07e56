"""Corridor speed: the env's decisions per second, and what practising and meta-gradients cost.

* corridor_steps_per_s: learner_env("corridor") under random actions, with Gymnasium's
  CartPole-v1 (pure Python too) measured in the same rounds as the anchor.
* corridor_meta_gradient_step_cost_ratio: a meta_gradient run's wall time per env step divided by
  random_reward's on the same schedule and seed (both practise the same amount; the difference is
  the η update), and corridor_match_only_steps_per_s for scale.
"""

from __future__ import annotations

import statistics
import time

from . import Figure, at_most, benchmark
from .timing import interleaved_rates

COST_RATIO_TARGET = 2.0  # the meta-gradient may at most double the cost of practising


def _seconds_per_step(method: str, matches: int) -> float:
    from practice_bench.suites import paper_schedule
    from practice_bench.training import RunConfig, run

    start = time.perf_counter()
    steps = 0
    for record in run(RunConfig(paper_schedule("corridor", matches), method, 0)):
        steps = record.env_steps
    return (time.perf_counter() - start) / steps


@benchmark("corridor")
def corridor(seconds: float) -> list[Figure]:
    import gymnasium

    from practice_bench.games import learner_env

    rates = interleaved_rates(
        {
            "corridor": lambda: learner_env("corridor"),
            "cartpole": lambda: gymnasium.make("CartPole-v1").unwrapped,
        },
        seconds,
    )
    matches = max(3, int(seconds * 10))
    costs: dict[str, list[float]] = {"meta_gradient": [], "random_reward": [], "match_only": []}
    for _ in range(3):  # alternating rounds spread the machine's noise over every method
        for method in costs:
            costs[method].append(_seconds_per_step(method, matches))
    cost = {method: statistics.median(values) for method, values in costs.items()}
    return [
        Figure("corridor_steps_per_s", rates["corridor"], "steps/s", note="random actions"),
        Figure(
            "corridor_vs_cartpole_speed_ratio",
            rates["corridor"] / rates["cartpole"],
            "ratio",
            note="anchor: CartPole-v1 unwrapped, same rounds",
        ),
        Figure(
            "corridor_match_only_steps_per_s",
            1 / cost["match_only"],
            "steps/s",
            note=f"REINFORCE, learning included, {matches} matches",
        ),
        at_most(
            "corridor_meta_gradient_step_cost_ratio",
            cost["meta_gradient"] / cost["random_reward"],
            COST_RATIO_TARGET,
            "ratio",
            "x random_reward's time per step",
        ),
    ]
