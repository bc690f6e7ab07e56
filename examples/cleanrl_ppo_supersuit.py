"""CleanRL-style PPO on PacMan's parallel env, vectorised by SuperSuit: one network for every agent.

    python examples/cleanrl_ppo_supersuit.py --steps 200000

As CleanRL's ``ppo_pettingzoo_ma_atari.py`` does, SuperSuit turns the PettingZoo parallel env into
a Gymnasium vector env with one slot per agent (``pettingzoo_env_to_vec_env_v1``) and concatenates
copies of it (``concat_vec_envs_v1``); PPO then trains one shared network on every slot.

PacMan's match needs two wrappers first, because ``pettingzoo_env_to_vec_env_v1`` refuses agents
whose spaces differ ("action spaces not consistent": pacman has 5 actions, a ghost 4):
``pad_action_space_v0`` gives every agent pacman's 5 (SuperSuit turns a ghost's 4 into 0, up) and
``agent_indicator_v0(type_only=True)`` appends one channel per kind of agent to the feature grid's
last axis (pacman_0 is "pacman", ghost_0 and ghost_1 are "ghost": the ``<descriptor>_<number>``
names), so that the shared network knows whom it plays. The grid is channels last, (11, 20, 7),
which is the axis both wrappers and ``frame_stack_v1`` work on.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np
import supersuit
import torch
from torch import nn

from practice_bench.games import pacman_v1


def make_vector_env(copies: int) -> Any:
    """``copies`` PacMan matches, three agent slots each, as one Gymnasium-style vector env."""
    env = pacman_v1.parallel_env(variant="match", obs_type="features")
    env = supersuit.pad_action_space_v0(env)
    env = supersuit.agent_indicator_v0(env, type_only=True)
    env = supersuit.pettingzoo_env_to_vec_env_v1(env)
    return supersuit.concat_vec_envs_v1(env, copies, num_cpus=0, base_class="gymnasium")


class Agent(nn.Module):
    """Policy and value heads on a shared MLP over the flattened grid."""

    def __init__(self, obs_size: int, actions: int) -> None:
        super().__init__()
        self.trunk = nn.Sequential(nn.Flatten(), nn.Linear(obs_size, 128), nn.Tanh())
        self.policy = nn.Linear(128, actions)
        self.value = nn.Linear(128, 1)

    def act(
        self, obs: torch.Tensor, action: torch.Tensor | None = None
    ) -> tuple[torch.Tensor, ...]:
        hidden = self.trunk(obs)
        dist = torch.distributions.Categorical(logits=self.policy(hidden))
        if action is None:
            action = dist.sample()
        return action, dist.log_prob(action), dist.entropy(), self.value(hidden).squeeze(-1)


# CleanRL's defaults for PPO, but for the rollout length and the number of env copies.
COPIES, ROLLOUT, EPOCHS, MINIBATCHES = 4, 128, 4, 4
GAMMA, LAMBDA, CLIP, ENTROPY_COEF, VALUE_COEF, LEARNING_RATE = 0.99, 0.95, 0.2, 0.01, 0.5, 2.5e-4


def main(steps: int = 200_000, seed: int = 0) -> dict[str, Any]:
    """Train for about ``steps`` agent steps (slots x env steps); returns what it measured."""
    rollout = ROLLOUT
    torch.manual_seed(seed)
    envs = make_vector_env(COPIES)
    slots = envs.num_envs  # 3 agents x copies
    # SuperSuit's concatenated env names one slot's spaces as Gymnasium names the whole batch's.
    obs_space, act_space = envs.observation_space, envs.action_space
    agent = Agent(int(np.prod(obs_space.shape)), int(act_space.n))
    optimiser = torch.optim.Adam(agent.parameters(), lr=LEARNING_RATE, eps=1e-5)

    obs_buf = torch.zeros((rollout, slots, *obs_space.shape))
    actions = torch.zeros((rollout, slots), dtype=torch.long)
    log_probs, rewards, dones, values = (torch.zeros((rollout, slots)) for _ in range(4))
    next_obs = torch.as_tensor(envs.reset(seed=seed)[0], dtype=torch.float32)
    next_done = torch.zeros(slots)
    episode_rewards, finished = np.zeros(slots), []
    updates = max(1, steps // (rollout * slots))

    for _ in range(updates):
        for t in range(rollout):
            obs_buf[t], dones[t] = next_obs, next_done
            with torch.no_grad():
                action, log_prob, _, value = agent.act(next_obs)
            actions[t], log_probs[t], values[t] = action, log_prob, value
            obs, reward, terminated, truncated, _ = envs.step(action.numpy())
            done = np.logical_or(terminated, truncated)
            rewards[t] = torch.as_tensor(reward, dtype=torch.float32)
            next_obs = torch.as_tensor(obs, dtype=torch.float32)
            next_done = torch.as_tensor(done, dtype=torch.float32)
            episode_rewards += reward
            finished.extend(episode_rewards[done].tolist())
            episode_rewards[done] = 0.0

        # Generalised advantage estimation, bootstrapping from the value of the next observation.
        with torch.no_grad():
            advantages = torch.zeros_like(rewards)
            last = torch.zeros(slots)
            next_value = agent.act(next_obs)[3]
            for t in reversed(range(rollout)):
                not_done = 1.0 - (next_done if t == rollout - 1 else dones[t + 1])
                following = next_value if t == rollout - 1 else values[t + 1]
                delta = rewards[t] + GAMMA * following * not_done - values[t]
                advantages[t] = last = delta + GAMMA * LAMBDA * not_done * last
            returns = advantages + values

        batch = rollout * slots
        flat = (
            obs_buf.reshape(batch, *obs_space.shape),
            actions.reshape(batch),
            log_probs.reshape(batch),
            advantages.reshape(batch),
            returns.reshape(batch),
        )
        for _ in range(EPOCHS):
            for chunk in torch.randperm(batch).chunk(MINIBATCHES):
                b_obs, b_actions, b_log_probs, b_adv, b_returns = (x[chunk] for x in flat)
                _, new_log_prob, entropy, new_value = agent.act(b_obs, b_actions)
                ratio = (new_log_prob - b_log_probs).exp()
                b_adv = (b_adv - b_adv.mean()) / (b_adv.std() + 1e-8)
                policy_loss = torch.max(
                    -b_adv * ratio, -b_adv * ratio.clamp(1 - CLIP, 1 + CLIP)
                ).mean()
                value_loss = 0.5 * (new_value - b_returns).pow(2).mean()
                loss = policy_loss + VALUE_COEF * value_loss - ENTROPY_COEF * entropy.mean()
                optimiser.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), 0.5)
                optimiser.step()
    envs.close()
    return {
        "agent_steps": updates * rollout * slots,
        "observation_shape": tuple(obs_space.shape),
        "actions": int(act_space.n),
        "episodes": len(finished),
        "mean_episode_reward": float(np.mean(finished)) if finished else None,
    }


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=200_000, help="agent steps to train for")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print(main(args.steps, args.seed))
