"""Learning is shown, not assumed: the corridor's learners deliver trash again and again."""

from __future__ import annotations

import numpy as np
import pytest

from practice_bench.games import learner_env
from practice_bench.schedule import paper_schedule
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
