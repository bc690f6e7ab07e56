"""TorchRL on PacMan's parallel env through ``PettingZooWrapper``: a masked actor-critic per group.

    python examples/torchrl_pettingzoo.py --steps 100000

``PettingZooWrapper`` groups agents by the ``<descriptor>_<number>`` names, so PacMan's match
has two groups, "pacman" (pacman_0) and "ghost" (ghost_0, ghost_1), whose tensors stack the
group's agents. It reads each agent's ``action_mask`` from the infos, and turns every other info
into a tensor too, which is why every info value is a number or a numeric array (pacman_v0's
``outcome: "playing"`` failed here). Each group gets its own network; a one-step actor-critic
(advantage r + gamma V(s') - V(s)) trains them on what a ``Collector`` gathers.
"""

from __future__ import annotations

import argparse
from typing import Any

import torch
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.collectors import Collector
from torchrl.envs import RewardSum, TransformedEnv
from torchrl.envs.libs.pettingzoo import PettingZooWrapper
from torchrl.modules import MaskedCategorical, ProbabilisticActor

from practice_bench.games import pacman_v1


class GroupNet(nn.Module):
    """Logits and a value for each agent of a group, from its (rows, columns, channels) grid."""

    def __init__(self, obs_size: int, actions: int) -> None:
        super().__init__()
        self.trunk = nn.Sequential(nn.Flatten(-3), nn.Linear(obs_size, 128), nn.Tanh())
        self.logits = nn.Linear(128, actions)
        self.value = nn.Linear(128, 1)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.logits(self.trunk(obs))

    def evaluate(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        hidden = self.trunk(obs)
        return self.logits(hidden), self.value(hidden).squeeze(-1)


def make_env() -> TransformedEnv:
    env = PettingZooWrapper(env=pacman_v1.parallel_env(obs_type="features"))
    keys = [(group, "reward") for group in env.group_map]
    return TransformedEnv(env, RewardSum(in_keys=keys, out_keys=[(g, "return") for g, _ in keys]))


FRAMES_PER_BATCH = 1000  # env steps between updates
SEED = 0


def main(steps: int = 100_000) -> dict[str, Any]:
    """Collect ``steps`` env steps, training each group's net after every batch of them."""
    torch.manual_seed(SEED)
    env = make_env()
    env.set_seed(SEED)
    nets, actors = {}, []
    for group in env.group_map:
        obs_shape = env.observation_spec[group, "observation"].shape[-3:]
        actions = env.full_action_spec[group, "action"].space.n
        nets[group] = net = GroupNet(int(torch.Size(obs_shape).numel()), actions)
        module = TensorDictModule(net, [(group, "observation")], [(group, "logits")])
        actors.append(
            ProbabilisticActor(
                module,
                in_keys={"logits": (group, "logits"), "mask": (group, "action_mask")},
                out_keys=[(group, "action")],
                distribution_class=MaskedCategorical,
            )
        )
    policy = TensorDictSequential(*actors)
    optimiser = torch.optim.Adam([p for net in nets.values() for p in net.parameters()], lr=1e-3)
    collector = Collector(env, policy, frames_per_batch=FRAMES_PER_BATCH, total_frames=steps)
    gamma, collected, returns = 0.99, 0, {group: [] for group in nets}
    for data in collector:
        collected += data.numel()
        loss = torch.zeros(())
        for group, net in nets.items():
            logits, value = net.evaluate(data[group, "observation"])
            with torch.no_grad():
                _, next_value = net.evaluate(data["next", group, "observation"])
            reward = data["next", group, "reward"].squeeze(-1) / 100.0  # Berkeley points
            done = data["next", group, "done"].squeeze(-1).float()
            advantage = reward + gamma * next_value * (1.0 - done) - value
            dist = MaskedCategorical(logits=logits, mask=data[group, "action_mask"])
            log_prob = dist.log_prob(data[group, "action"])
            loss = loss - (log_prob * advantage.detach()).mean() + 0.5 * advantage.pow(2).mean()
            ended = done.bool()
            returns[group] += data["next", group, "return"].squeeze(-1)[ended].tolist()
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
    collector.shutdown()
    return {
        "env_steps": collected,
        "groups": {group: list(agents) for group, agents in env.group_map.items()},
        "episodes": len(returns["pacman"]),
        "mean_return": {g: sum(r) / len(r) for g, r in returns.items() if r},
    }


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=100_000, help="env steps to collect")
    args = parser.parse_args()
    print(main(args.steps))
