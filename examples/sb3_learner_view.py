"""Stable-Baselines3 on a learner view: PPO with an MLP on features, PPO with the CNN on pixels.

    python examples/sb3_learner_view.py --policy mlp --steps 100000
    python examples/sb3_learner_view.py --policy cnn --steps 100000

The learner view is a Gymnasium env by id (``practice_bench/PongMatch-v1``: the right paddle
against the scripted CPU), so SB3's ``make_vec_env`` builds it. Pixels are ``(84, 84, 1)`` uint8,
an image by SB3's own test, so ``CnnPolicy`` takes them as they are; ``VecFrameStack`` stacks the
last axis to ``(84, 84, 4)`` and SB3 moves the channels first for its NatureCNN by itself.
"""

from __future__ import annotations

import argparse
from typing import Any

from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecFrameStack

import practice_bench.games  # noqa: F401  (registers practice_bench/PongMatch-v1 with Gymnasium)

ENV_ID = "practice_bench/PongMatch-v1"
# Short matches, so that a short run finishes some and the episode returns mean something.
MATCH = {"points_to_win": 3}


def main(policy: str = "mlp", steps: int = 100_000, seed: int = 0) -> dict[str, Any]:
    """Train for ``steps`` env steps; returns what was trained on and the finished episodes."""
    if policy == "mlp":
        env = make_vec_env(
            ENV_ID, n_envs=4, seed=seed, env_kwargs={**MATCH, "obs_type": "features"}
        )
        model = PPO("MlpPolicy", env, n_steps=256, batch_size=256, seed=seed)
    elif policy == "cnn":
        pixels = make_vec_env(
            ENV_ID, n_envs=4, seed=seed, env_kwargs={**MATCH, "obs_type": "pixels"}
        )
        env = VecFrameStack(pixels, n_stack=4)
        # n_epochs 1 and small batches keep the conv net cheap on a CPU.
        model = PPO("CnnPolicy", env, n_steps=128, batch_size=128, n_epochs=1, seed=seed)
    else:
        raise ValueError(f"policy={policy!r} is not allowed; choose mlp or cnn")
    model.learn(total_timesteps=steps)
    returns = [episode["r"] for episode in model.ep_info_buffer]
    env.close()
    return {
        "timesteps": model.num_timesteps,
        "observation_shape": tuple(model.observation_space.shape),
        "episodes": len(returns),
        "mean_return": sum(returns) / len(returns) if returns else None,
    }


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", choices=["mlp", "cnn"], default="mlp")
    parser.add_argument("--steps", type=int, default=100_000, help="env steps to train for")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print(main(args.policy, args.steps, args.seed))
