"""Learning is shown, not assumed: the corridor's learners deliver trash again and again, and A2C
learns to win points at Pong and to eat pellets at PacMan (features, match_only), and with the
quick suite's PacMan settings to outlast the random player's matches."""

from __future__ import annotations

import numpy as np
import pytest

from practice_bench.games import learner_env
from practice_bench.runner import make_run_config
from practice_bench.schedule import EnvConfig, Schedule
from practice_bench.suites import get_suite, paper_schedule
from practice_bench.training import RunConfig, run


def random_policy_return(episodes: int = 200) -> float:
    env = learner_env("corridor")
    rng = np.random.default_rng(0)
    total = 0.0
    env.reset(seed=0)
    for _ in range(episodes):
        done = False
        while not done:
            _, reward, terminated, truncated, _ = env.step(int(rng.integers(2)))
            total += reward
            done = terminated or truncated
        env.reset()
    return total / episodes


def final_return(method: str, seed: int, matches: int = 200) -> float:
    returns = [
        r.match_return for r in run(RunConfig(paper_schedule("corridor", matches), method, seed))
    ]
    return float(np.mean(returns[-40:]))


def test_match_only_learns_to_shuttle() -> None:
    random_return = random_policy_return()
    assert random_return < 0.6
    assert final_return("match_only", 0) >= 2.5  # two or more deliveries per match


@pytest.mark.slow
@pytest.mark.parametrize("method", ["meta_gradient", "random_reward"])
def test_practising_methods_learn_to_shuttle(method: str) -> None:
    finals = [final_return(method, seed) for seed in range(3)]
    assert np.mean(finals) >= 2.5, finals


# -- A2C on Pong and PacMan (features) -----------------------------------------------------------
# Budgets from the calibration in the agents issue's report: match_only with A2C's defaults
# (16 copies, the learning rate annealed to 0 over the run) on feature observations.
A2C_MATCHES = {"pong": 640, "pacman": 4800}
ABOVE_RANDOM = {"pong": 10.0, "pacman": 25.0}  # points of match return over a random policy's


def features_schedule(game: str, matches: int) -> Schedule:
    schedule = paper_schedule(game, matches)
    return schedule.replace(
        match_env=EnvConfig(game, {"variant": "match", "obs_type": "features"}),
        practice_env=EnvConfig(game, {"variant": "practice", "obs_type": "features"}),
    )


def random_match_return(game: str, matches: int) -> float:
    env = learner_env(game, variant="match", obs_type="features")
    rng = np.random.default_rng(0)
    returns = []
    for episode in range(matches):
        env.reset(seed=episode)
        done, total = False, 0.0
        while not done:
            action = int(rng.integers(env.action_space.n))
            _, reward, terminated, truncated, _ = env.step(action)
            total += reward
            done = terminated or truncated
        returns.append(total)
    return float(np.mean(returns))


@pytest.mark.slow
@pytest.mark.parametrize("game", ["pong", "pacman"])
def test_a2c_match_only_learns_with_features(game: str) -> None:
    random_return = random_match_return(game, 16 if game == "pong" else 200)
    rows = list(run(RunConfig(features_schedule(game, A2C_MATCHES[game]), "match_only", 0)))
    final = float(np.mean([r.match_return for r in rows[-len(rows) // 10 :]]))  # the last 10%
    first = float(np.mean([r.match_return for r in rows[:16]]))  # the untrained policy's block
    assert abs(first - random_return) < ABOVE_RANDOM[game] / 2, (first, random_return)
    assert final >= random_return + ABOVE_RANDOM[game], (final, random_return)


# -- The quick suite's PacMan (issue 15's settings) -----------------------------------------------
# Evaluation seed 0 of the quick suite v6 (a conv trunk over the grid) ends at +194 over 88-step
# matches on an AMD EPYC (docs/study/log/2026-12-23-pacman-conv-trunk.md), and every one of the
# 15 seeds run with v6's settings (tuning 100-109, evaluation 0-4) ends at +99 or more
# (evaluation: 77-88 steps).
# The bounds leave room for another CPU's rounding yet fail on the plateau version 5's learner
# could stay on (v4's seed 1: -290 in 27-step matches) and on version 3's A2C (-436, 16 steps).
QUICK_PACMAN_FINAL_AT_LEAST = 0.0
QUICK_PACMAN_LENGTH_AT_LEAST = 45.0


@pytest.mark.slow
def test_the_quick_suites_pacman_learner_outlasts_the_random_player() -> None:
    entry = get_suite("quick").games["pacman"]
    rows = list(run(make_run_config(entry, "match_only", 0)))
    assert len(rows) == entry.schedule.matches
    last = rows[-len(rows) // 10 :]
    final = float(np.mean([r.match_return for r in last]))
    length = float(np.mean([r.match_length for r in last]))
    assert final >= QUICK_PACMAN_FINAL_AT_LEAST, (final, length)
    assert length >= QUICK_PACMAN_LENGTH_AT_LEAST, (final, length)
