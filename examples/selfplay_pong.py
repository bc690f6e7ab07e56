"""Self-play on Pong: the left paddle is an agent (``opponent="agent"``) played by a snapshot of the
learner, refreshed as it learns (Stable-Baselines3 PPO).

    python examples/selfplay_pong.py --steps 200000

``pong_v1.env(opponent="agent")`` has two agents, "player_0" (right) and "player_1" (left), and
both see the court egocentrically (each on the right), so one policy plays either side.
:class:`SelfPlayPong` is the right paddle's Gymnasium view of that AEC env: after each of its
actions the left paddle acts with the opponent policy, a frozen copy of the learner that a
callback replaces every ``refresh`` steps. A uniformly random opponent plays until the first one.
"""

from __future__ import annotations

import argparse
import copy
from collections.abc import Callable
from typing import Any

import gymnasium
import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env

from practice_bench.games import pong_v1

LEARNER, OPPONENT = "player_0", "player_1"


class SelfPlayPong(gymnasium.Env):
    """The right paddle of a two-agent Pong match; the left one plays ``self.opponent``."""

    def __init__(self, points_to_win: int = 3) -> None:
        self.aec = pong_v1.env(opponent="agent", obs_type="features", points_to_win=points_to_win)
        self.observation_space = self.aec.observation_space(LEARNER)
        self.action_space = self.aec.action_space(LEARNER)
        self.opponent: Callable[[np.ndarray], int] | None = None

    def set_opponent(self, opponent: Callable[[np.ndarray], int]) -> None:
        self.opponent = opponent

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        super().reset(seed=seed)
        self.aec.reset(seed=seed)
        return self.aec.observe(LEARNER), {}

    def step(self, action: int) -> Any:
        self.aec.step(int(action))  # the learner's move; the cycle completes after the opponent's
        seen = self.aec.observe(OPPONENT)
        move = self.opponent(seen) if self.opponent else int(self.np_random.integers(3))
        self.aec.step(move)
        obs, reward, terminated, truncated, info = self.aec.last()  # the learner's turn again
        return obs, float(reward), terminated, truncated, info


class RefreshOpponent(BaseCallback):
    """Every ``refresh`` steps, hand every env a frozen copy of the policy being trained."""

    def __init__(self, refresh: int) -> None:
        super().__init__()
        self.refresh = refresh
        self.snapshots = 0

    def _on_step(self) -> bool:
        if self.num_timesteps % self.refresh < self.training_env.num_envs:
            frozen = copy.deepcopy(self.model.policy)

            def opponent(obs: np.ndarray) -> int:
                return int(frozen.predict(obs, deterministic=False)[0])

            self.training_env.env_method("set_opponent", opponent)
            self.snapshots += 1
        return True


SEED = 0


def main(steps: int = 200_000, refresh: int = 2048) -> dict[str, Any]:
    """Train the right paddle for ``steps`` steps against snapshots of itself."""
    env = make_vec_env(SelfPlayPong, n_envs=4, seed=SEED)
    model = PPO("MlpPolicy", env, n_steps=256, batch_size=256, seed=SEED)
    callback = RefreshOpponent(refresh)
    model.learn(total_timesteps=steps, callback=callback)
    returns = [episode["r"] for episode in model.ep_info_buffer]
    env.close()
    return {
        "timesteps": model.num_timesteps,
        "snapshots": callback.snapshots,
        "episodes": len(returns),
        "mean_return": float(np.mean(returns)) if returns else None,
    }


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=200_000, help="env steps to train for")
    parser.add_argument("--refresh", type=int, default=2048, help="steps between snapshots")
    args = parser.parse_args()
    print(main(args.steps, args.refresh))
