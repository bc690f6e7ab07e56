"""Measuring helpers: decisions per second of Gymnasium envs, interleaved so ratios are fair."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

WARMUP_STEPS = 200


def random_steps_per_second(env: Any, seconds: float, seed: int = 0) -> float:
    """Decisions per second of a Gymnasium env under uniformly random actions, resets included."""
    rng = np.random.default_rng(seed)
    n_actions = int(env.action_space.n)
    actions = rng.integers(0, n_actions, size=4096).tolist()
    env.reset(seed=seed)
    for i in range(WARMUP_STEPS):
        _, _, terminated, truncated, _ = env.step(actions[i])
        if terminated or truncated:
            env.reset()
    steps = 0
    start = time.perf_counter()
    deadline = start + seconds
    now = start
    while now < deadline:
        for action in actions:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        steps += len(actions)
        now = time.perf_counter()
    return steps / (now - start)


def interleaved_rates(
    make_envs: Mapping[str, Callable[[], Any]], seconds: float, rounds: int = 3
) -> dict[str, float]:
    """Median decisions per second of each env, measured in alternating rounds.

    Alternating the envs within one run spreads the machine's noise over all of them, so the
    ratios between the figures mean more than any one figure does.
    """
    envs = {name: make() for name, make in make_envs.items()}
    samples: dict[str, list[float]] = {name: [] for name in envs}
    per_round = max(seconds / rounds, 0.05)
    for round_index in range(rounds):
        for name, env in envs.items():
            samples[name].append(random_steps_per_second(env, per_round, seed=round_index))
    for env in envs.values():
        env.close()
    return {name: statistics.median(values) for name, values in samples.items()}
