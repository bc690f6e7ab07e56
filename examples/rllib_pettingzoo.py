"""RLlib PPO on Pong's AEC env through RLlib's PettingZooEnv: each paddle its own policy.

    python examples/rllib_pettingzoo.py --iterations 50

``pong_v1.env(opponent="agent")`` is a PettingZoo AEC env with agents "player_0" and "player_1";
RLlib's ``PettingZooEnv`` presents it as a ``MultiAgentEnv`` (it returns the observation of the
agent whose turn it is), and ``policy_mapping_fn`` maps each agent to a policy of its own name.
Needs ``pip install 'practice-bench[rllib]'`` (``ray[rllib]``; ``ray[default]`` lacks dm-tree).
"""

from __future__ import annotations

import argparse
from typing import Any

import ray
from ray.rllib.algorithms.ppo import PPOConfig
from ray.rllib.env.wrappers.pettingzoo_env import PettingZooEnv
from ray.tune.registry import register_env

from practice_bench.games import pong_v1

ENV_NAME = "practice_bench_pong_two_paddles"
AGENTS = ("player_0", "player_1")


def make_env(config: dict[str, Any]) -> PettingZooEnv:
    """RLlib's env creator; ``config`` is the ``env_config`` (pong_v1's keyword arguments)."""
    return PettingZooEnv(pong_v1.env(opponent="agent", obs_type="features", **config))


SEED = 0


def main(iterations: int = 50, batch: int = 4000) -> dict[str, Any]:
    """Train both paddles for ``iterations`` PPO iterations of ``batch`` env steps each."""
    register_env(ENV_NAME, make_env)
    # A Ray instance of its own ("local"), even where a cluster started by `ray start` is running.
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
    config = (
        PPOConfig()
        .environment(ENV_NAME, env_config={"points_to_win": 3})
        .multi_agent(
            policies=set(AGENTS),
            policy_mapping_fn=lambda agent_id, episode, **kwargs: agent_id,
        )
        .env_runners(num_env_runners=0)  # sample in the driver: nothing to gain on 2 cores
        .training(train_batch_size_per_learner=batch, minibatch_size=batch // 4, num_epochs=2)
        .debugging(seed=SEED)
    )
    algo = config.build_algo()
    try:
        for _ in range(iterations):
            result = algo.train()
        runners = result["env_runners"]
        return {
            "env_steps": int(result["num_env_steps_sampled_lifetime"]),
            "policies": sorted(runners["module_episode_returns_mean"]),
            "episode_return_mean": runners.get("agent_episode_returns_mean"),
        }
    finally:
        algo.stop()
        ray.shutdown()


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=50, help="PPO training iterations")
    parser.add_argument("--batch", type=int, default=4000, help="env steps per iteration")
    args = parser.parse_args()
    print(main(args.iterations, args.batch))
