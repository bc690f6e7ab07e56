"""Rollouts: the steps an agent took in one env, and how they are collected under a budget."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from .budget import Budget

# act(obs, practice) -> (action, log μ(action | obs)): the learner's behaviour policy.
ActFn = Callable[[np.ndarray, bool], tuple[int, float]]


@dataclass(frozen=True)
class Rollout:
    """Consecutive steps of one or more episode pieces, each in time order (T steps in all).

    A piece ends on a step with ``episode_ends`` set: by termination (``terminals``: nothing
    follows, no bootstrapping), by the env's truncation, or because the budget or the learner's
    n-step window ran out (the last three are cut: a learner may bootstrap from ``next_obs``).
    REINFORCE's rollouts are whole episodes; A2C's hold the n-step window of every env copy, one
    piece per copy after another.
    """

    obs: torch.Tensor  # [T, *obs_shape], s_t as the learner saw it (float32; uint8 frames)
    actions: torch.Tensor  # [T] int64, a_t
    rewards: torch.Tensor  # [T] float32, the env's reward for a_t (0 in practice envs)
    next_obs: torch.Tensor  # [T, *obs_shape], s_{t+1} (the final observation at an end)
    episode_ends: torch.Tensor  # [T] bool, the last step of a piece
    terminals: torch.Tensor  # [T] bool, the episode terminated at this step
    behaviour_log_probs: torch.Tensor  # [T] float32, log μ(a_t|s_t) of the policy that acted
    practice: bool  # collected in practice (the flag the learner gives its networks)
    episode_returns: tuple[float, ...]  # each piece's summed env reward
    episode_lengths: tuple[int, ...]  # each piece's steps
    # [T] float32, the return targets the learner trains on (A2C: n-step returns of the clipped
    # reward, bootstrapped by its value at collection), where the learner computes them first.
    returns: torch.Tensor | None = None

    @property
    def steps(self) -> int:
        return int(self.actions.shape[0])

    @staticmethod
    def concatenate(rollouts: Sequence[Rollout]) -> Rollout:
        """One rollout of several, in order; all from the same setting (practice or match)."""
        if not rollouts:
            raise ValueError("nothing to concatenate")
        practice = {r.practice for r in rollouts}
        if len(practice) != 1:
            raise ValueError("cannot concatenate practice and match rollouts")
        return Rollout(
            obs=torch.cat([r.obs for r in rollouts]),
            actions=torch.cat([r.actions for r in rollouts]),
            rewards=torch.cat([r.rewards for r in rollouts]),
            next_obs=torch.cat([r.next_obs for r in rollouts]),
            episode_ends=torch.cat([r.episode_ends for r in rollouts]),
            terminals=torch.cat([r.terminals for r in rollouts]),
            behaviour_log_probs=torch.cat([r.behaviour_log_probs for r in rollouts]),
            practice=practice.pop(),
            episode_returns=sum((r.episode_returns for r in rollouts), ()),
            episode_lengths=sum((r.episode_lengths for r in rollouts), ()),
            returns=None
            if any(r.returns is None for r in rollouts)
            else torch.cat([r.returns for r in rollouts if r.returns is not None]),
        )


@dataclass(frozen=True)
class Played:
    """What a learner's ``play`` did in each env copy (REINFORCE has one, A2C ``num_envs``).

    Episodes are counted as begun: one cut by the budget is included with its steps so far.
    """

    episode_returns: tuple[tuple[float, ...], ...]  # [copy][episode] summed env reward
    episode_lengths: tuple[tuple[int, ...], ...]  # [copy][episode] steps
    practice_rewards: tuple[torch.Tensor, ...]  # [T] per practice update, detached

    @staticmethod
    def nothing(copies: int) -> Played:
        return Played(((),) * copies, ((),) * copies, ())

    @property
    def steps(self) -> int:
        return sum(sum(lengths) for lengths in self.episode_lengths)

    def steps_of(self, copy: int) -> int:
        return sum(self.episode_lengths[copy])

    def episodes_of(self, copy: int) -> int:
        return len(self.episode_lengths[copy])


def play_episodes(
    env: Any, act: ActFn, budget: Budget, practice: bool, seed: int | None = None
) -> Iterator[Rollout]:
    """Play ``budget`` in a Gymnasium env from a fresh episode, yielding each episode as it ends.

    The caller may update the policy between episodes: ``act`` is called afresh at every step.
    With a budget in steps the last episode is cut after exactly ``budget.amount`` steps in all.
    ``seed`` seeds the first reset; the env's own generator carries on from there.
    """
    episodes = 0
    steps_left = budget.amount if budget.unit == "steps" else -1
    first_reset = seed
    while (episodes < budget.amount) if budget.unit == "episodes" else steps_left > 0:
        obs, _ = env.reset(seed=first_reset)
        first_reset = None
        observations, actions, rewards, next_observations, log_probs = [], [], [], [], []
        terminated = truncated = False
        while not (terminated or truncated) and steps_left != 0:
            action, log_prob = act(obs, practice)
            next_obs, reward, terminated, truncated, _ = env.step(action)
            observations.append(obs)
            actions.append(action)
            rewards.append(reward)
            next_observations.append(next_obs)
            log_probs.append(log_prob)
            obs = next_obs
            steps_left -= 1
        length = len(actions)
        ends = torch.zeros(length, dtype=torch.bool)
        ends[-1] = True
        terminals = torch.zeros(length, dtype=torch.bool)
        terminals[-1] = bool(terminated)
        episodes += 1
        yield Rollout(
            obs=torch.as_tensor(np.stack(observations), dtype=torch.float32),
            actions=torch.tensor(actions, dtype=torch.int64),
            rewards=torch.tensor(rewards, dtype=torch.float32),
            next_obs=torch.as_tensor(np.stack(next_observations), dtype=torch.float32),
            episode_ends=ends,
            terminals=terminals,
            behaviour_log_probs=torch.tensor(log_probs, dtype=torch.float32),
            practice=practice,
            episode_returns=(float(sum(rewards)),),
            episode_lengths=(length,),
        )
