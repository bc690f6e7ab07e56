"""How a `repro` PacMan run's policy acts part-way: its entropy, moves and pellets, per flag.

The reading of oracle_reward's and reward_prediction's collapse in PacMan (docs/study/evaluation.md)
comes from this probe: it plays a run of the suite (the run's matches overridden, so its
learning rate anneals over them) and then, with the policy as it is, five episodes of the match
and five of the practice env, each action drawn from the policy::

    python notebooks/study/probe_pacman_policy.py oracle_reward 100 1600

It prints the mean return of every 200 matches, then per env the steps and pellets per episode,
the share of moves into a wall or STOP, and the policy's mean entropy (a uniform one's is ln 5).
"""

from __future__ import annotations

import sys

import numpy as np

from practice_bench.games import learner_env
from practice_bench.runner import make_run_config
from practice_bench.suites import get_suite
from practice_bench.training import Session

STOP = 4  # pacman's fifth action
EPISODES = 5  # of each env, played with the policy as the run left it


def probe(method: str, seed: int, matches: int) -> list[str]:
    """The probe's lines for ``method`` on tuning seed ``seed`` after ``matches`` matches."""
    entry = get_suite("repro").with_overrides(matches).entry("pacman")
    session = Session(make_run_config(entry, method, seed))
    lines, returns = [], []
    try:
        for block in range(session.blocks):
            returns += [record.match_return for record in session.play_block(block)]
            if len(returns) % 200 < session.copies or len(returns) == matches:
                lines.append(f"matches {len(returns)}: mean return {np.mean(returns[-200:]):.1f}")
        rng = np.random.default_rng(0)
        for variant in ("match", "practice"):
            env = learner_env("pacman", variant=variant, obs_type="features")
            steps = walls = stops = pellets = 0
            entropy = 0.0
            for episode in range(EPISODES):
                obs, info = env.reset(seed=episode)
                done = False
                while not done:
                    grid = np.moveaxis(obs, -1, 0)[None].astype(np.float32)
                    log_probs = session.learner.evaluate(grid, variant == "practice")[0][0]
                    probs = np.exp(log_probs)
                    action = int(rng.choice(len(probs), p=probs / probs.sum()))
                    entropy -= float((probs * log_probs).sum())
                    walls += int(info["action_mask"][action] == 0)
                    stops += int(action == STOP)
                    steps += 1
                    obs, _, terminated, truncated, info = env.step(action)
                    done = terminated or truncated
                pellets += int(info["pellets_eaten"])
            env.close()
            lines.append(
                f"{variant}: {steps / EPISODES:.1f} steps and {pellets / EPISODES:.1f} pellets an "
                f"episode, {walls / steps:.0%} of moves into a wall, {stops / steps:.0%} STOP, "
                f"entropy {entropy / steps:.2f} (uniform {np.log(5):.2f})"
            )
    finally:
        session.close()
    return lines


if __name__ == "__main__":
    name, seed_text, matches_text = sys.argv[1:4]
    for line in probe(name, int(seed_text), int(matches_text)):
        print(line)
