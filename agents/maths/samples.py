"""The samples a meta-gradient is computed on: a practice update's, and the match samples that
evaluate the updated policy."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import torch


@dataclass(frozen=True)
class PracticeSamples:
    """What a practice update's inner loss L^in was computed on; constants but ``r_t``."""

    obs: torch.Tensor  # [N, ...] s_t
    actions: torch.Tensor  # [N] a_t
    r_t: torch.Tensor  # [N] practice rewards r^in_η, carrying their graph to η where they have one
    discount_t: torch.Tensor  # [N] as in returns.discounted_returns
    continues_t: torch.Tensor  # [N]
    bootstrap_t: torch.Tensor  # [N] V(s_{t+1}) where a piece was cut
    # [N] b_t, REINFORCE's baseline of the practice returns; None for A2C, whose baseline is its
    # own critic inside the loss.
    baseline_t: torch.Tensor | None = None
    # A2C: the actor-critic's forward pass at θ' on obs (practice flag), detached, as the practice
    # update made it (ActorCritic.functional_saving); the JVP reuses it. None: made again. A copy
    # with other obs must drop it (only the batch size and flag are checked).
    saved: Any = None


@dataclass(frozen=True)
class MatchSamples:
    """Match samples, in no particular order, that the outer (extrinsic) loss L^ex is taken on."""

    obs: torch.Tensor  # [M, ...] s_k
    actions: torch.Tensor  # [M] a_k
    behaviour_log_probs: torch.Tensor  # [M] log μ(a_k|s_k) of the policy that played them
    returns: torch.Tensor  # [M] G^ex_k, the return target computed when the sample was played
    # [M] b_k, REINFORCE's match baseline (the advantage is returns - baseline); None for A2C,
    # whose loss takes its critic at θ''.
    baseline: torch.Tensor | None = None

    @property
    def size(self) -> int:
        return int(self.actions.shape[0])
