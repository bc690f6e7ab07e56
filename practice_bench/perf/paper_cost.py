"""What a run of the paper suite costs on this CPU (benchmark "paper-cost"), from step costs.

The paper suite (pixels, the paper's schedules and buffers) is meant for a GPU; on a CPU a run
takes many hours, so its cost is estimated from a few blocks rather than played. For each method
on Pong and PacMan, BLOCKS blocks of the paper's schedule play in a fresh process set up as a
run's (suite_cost.play_blocks), Pong's matches cut at MATCH_CYCLES cycles and its practice at
PRACTICE_STEPS steps a copy so that a block takes seconds; the first block, which builds the run
and pays torch's first calls, is not counted, nor are the blocks after it that a meta-gradient
plays until its replay buffer holds a whole batch (the η step's cost grows with the batch until
then). match_only's
blocks give the CPU cost of a match step; each method's give the cost of its other steps
(practice, or extra matches): what remains of its CPU seconds once its match steps are paid at
match_only's rate (none, where noise leaves less). A whole run is then

    matches x (match length x a match step's cost + practice steps a match x an other step's)

with the match length bounded by two players measured in the match env on LENGTH_SEEDS (on
features, which move as pixels do and draw faster): the random player's mean (a learner that has
not learned yet; the low estimate) and the reference player's (one that plays as well as the
scripted reference; the high one). The corridor's runs take seconds and are played whole.

* paper_cost_{game}_{method}_hours_low / _high: CPU hours of one run, both bounds;
* paper_cost_{game}_match_step_ms, paper_cost_{game}_{method}_other_step_ms: the step costs.

From a shell: ``practice-bench perf --only paper-cost``.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from typing import Any

import numpy as np

from . import Figure, benchmark
from .suite_cost import play_blocks

BLOCKS = 3  # timed: all but the first
MATCH_CYCLES = 64  # Pong's measured matches end here (the paper's play to 21 points)
PRACTICE_STEPS = 125  # Pong's measured practice a copy after each match (the paper's: 3,000)
LENGTH_SEEDS = (100, 101, 102)
GAMES = ("pong", "pacman")


def measured_suite() -> Any:
    """The paper suite with Pong's matches and practice cut so that a block takes seconds; the
    step costs are the paper's, as its learners, envs and buffers are."""
    from practice_bench.schedule import Budget, EnvConfig
    from practice_bench.suites import get_suite

    suite = get_suite("paper")
    pong = suite.games["pong"]
    match = pong.schedule.match_env
    schedule = pong.schedule.replace(
        match_env=EnvConfig(match.game, {**dict(match.kwargs), "max_cycles": MATCH_CYCLES}),
        practice_after=Budget(PRACTICE_STEPS, "steps"),
    )
    games = {**suite.games, "pong": dataclasses.replace(pong, schedule=schedule)}
    return dataclasses.replace(suite, games=games)


def practice_steps_a_match(schedule: Any) -> int:
    """The env steps of a copy's practice around one match of the paper's ``schedule`` (its
    budgets in steps, an episode as the practice env's episode length limit)."""
    each = schedule.practice_env.episode_steps
    return schedule.practice_before.steps(each) + schedule.practice_after.steps(each)


def match_lengths(game: str) -> dict[str, float]:
    """The mean match length of the random and the reference player in the paper's match env."""
    from practice_bench.anchors import EPISODES, PLAYERS, episodes_played, player
    from practice_bench.suites import get_suite

    kwargs = {**get_suite("paper").games[game].schedule.match_env.kwargs, "obs_type": "features"}
    lengths = {}
    for kind in PLAYERS:
        played = [
            steps
            for seed in LENGTH_SEEDS
            for _, steps in episodes_played(
                game, kwargs, functools.partial(player, game, kind), seed, EPISODES[game]
            )
        ]
        lengths[kind] = float(np.mean(played))
    return lengths


def corridor_hours(methods: tuple[str, ...]) -> dict[str, float]:
    """Each method's whole paper corridor run, played here: CPU hours."""
    from practice_bench.runner import make_run_config
    from practice_bench.suites import get_suite
    from practice_bench.training import run

    entry = get_suite("paper").games["corridor"]
    hours = {}
    for method in methods:
        started = time.process_time()
        for _ in run(make_run_config(entry, method, LENGTH_SEEDS[0])):
            pass
        hours[method] = (time.process_time() - started) / 3600
    return hours


def estimate(
    measured: dict[str, dict[str, float]],
    lengths: dict[str, float],
    matches: int,
    practice: int,
) -> dict[str, dict[str, float]]:
    """Each method's cost figures from its measured blocks (CPU seconds, match
    steps and other steps of the timed blocks), the two match lengths, the schedule's matches
    and practice steps a match: the step costs in seconds and the run's CPU hours at each
    bound."""
    base = measured["match_only"]
    match_step = base["rest"] / base["rest_match_steps"]
    made = {}
    for method, blocks in measured.items():
        other = max(0.0, blocks["rest"] - match_step * blocks["rest_match_steps"])
        other_step = other / blocks["rest_other_steps"] if blocks["rest_other_steps"] else 0.0
        practice_s = matches * practice * other_step if blocks["rest_other_steps"] else 0.0
        made[method] = {
            "match_step_s": match_step,
            "other_step_s": other_step,
            **{
                bound: (matches * lengths[kind] * match_step + practice_s) / 3600
                for bound, kind in (("low", "random"), ("high", "reference"))
            },
        }
    return made


@benchmark("paper-cost", by_name_only=True)
def paper_cost(seconds: float) -> list[Figure]:
    del seconds  # the blocks are fixed: a step's cost settles within them
    from practice_bench.suites import get_suite

    paper, suite = get_suite("paper"), measured_suite()
    figures = []
    for game in GAMES:
        schedule = paper.games[game].schedule
        measured = {
            method: play_blocks(suite.to_json(), game, method, BLOCKS, warm_until_batch=True)
            for method in paper.methods
        }
        lengths = match_lengths(game)
        made = estimate(measured, lengths, schedule.matches, practice_steps_a_match(schedule))
        note = (
            f"{schedule.matches:,} matches of {lengths['random']:,.0f} (random player) to "
            f"{lengths['reference']:,.0f} (reference) steps, "
            f"{practice_steps_a_match(schedule):,} practice steps a match"
        )
        figures.append(
            Figure(
                f"paper_cost_{game}_match_step_ms",
                made["match_only"]["match_step_s"] * 1e3,
                "ms",
                note="match_only's CPU time a match step (every copy's step counts once)",
            )
        )
        for method, figures_of in made.items():
            if method != "match_only":
                figures.append(
                    Figure(
                        f"paper_cost_{game}_{method}_other_step_ms",
                        figures_of["other_step_s"] * 1e3,
                        "ms",
                        note="a practice (or extra match) step's CPU time",
                    )
                )
            for bound in ("low", "high"):
                figures.append(
                    Figure(
                        f"paper_cost_{game}_{method}_hours_{bound}",
                        figures_of[bound],
                        "CPU h",
                        note=note,
                    )
                )
    for method, hours in corridor_hours(paper.methods).items():
        figures.append(
            Figure(f"paper_cost_corridor_{method}_hours", hours, "CPU h", note="played whole")
        )
    return figures
