"""The losses the learners descend: REINFORCE's policy gradient and A2C's actor-critic loss.

**Policy gradient** (REINFORCE with a baseline, the paper's Eq. 1)::

    L = -(1/T) Σ_t A_t log π(a_t|s_t)                    on-policy
    L = -(1/T) Σ_t ρ_t A_t,   ρ_t = π(a_t|s_t) / μ(a_t|s_t)   off-policy (the outer loss)

**A2C** (OpenAI baselines' A2C; Mnih et al. 2016), on samples with return targets R_t::

    L(θ) = -(1/B) Σ_t ρ_t (R_t - sg[V_θ(s_t)])  +  c_v (1/B) Σ_t (V_θ(s_t) - R_t)²
           - c_e (1/B) Σ_t H(π_θ(·|s_t))

with sg a stop-gradient; on-policy the first term is written as the usual
-(1/B) Σ_t A_t log π_θ(a_t|s_t).

**Clipped surrogate** (PPO, Schulman et al. 2017), for further passes over samples that π_old
played, with advantages A_t fixed at π_old's values and ε the clip range::

    -(1/B) Σ_t min(ρ_t A_t, clip(ρ_t, 1 - ε, 1 + ε) A_t),   ρ_t = π_θ(a_t|s_t) / π_old(a_t|s_t)

At θ = θ_old (ρ = 1) its gradient is the A2C policy term's.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from .returns import check_time_series


def policy_gradient_loss(log_pi_t: torch.Tensor, advantage_t: torch.Tensor) -> torch.Tensor:
    """-(1/T) Σ_t A_t log π(a_t|s_t): its gradient is minus the REINFORCE estimate (Eq. 1)."""
    check_time_series("log_pi_t", log_pi_t)
    check_time_series("advantage_t", advantage_t, log_pi_t.shape[0])
    return -(advantage_t * log_pi_t).mean()


def importance_weighted_policy_gradient_loss(
    log_pi_t: torch.Tensor, behaviour_log_probs: torch.Tensor, advantage_t: torch.Tensor
) -> torch.Tensor:
    """-(1/T) Σ_t ρ_t A_t with ρ_t = π(a_t|s_t) / μ(a_t|s_t): the outer (extrinsic) loss.

    Its gradient is -(1/T) Σ_t ρ_t A_t ∇ log π(a_t|s_t), the paper's Eq. 1b with the ratio (the
    paper prints a division by log π_θ; that is a typo for the ratio); at π = μ it equals
    :func:`policy_gradient_loss`'s gradient (Eq. 1a).
    """
    check_time_series("log_pi_t", log_pi_t)
    check_time_series("behaviour_log_probs", behaviour_log_probs, log_pi_t.shape[0])
    check_time_series("advantage_t", advantage_t, log_pi_t.shape[0])
    ratio_t = torch.exp(log_pi_t - behaviour_log_probs.detach())
    return -(ratio_t * advantage_t).mean()


@dataclass(frozen=True)
class LossCoefficients:
    value: float  # c_v
    entropy: float  # c_e

    def policy_only(self) -> LossCoefficients:
        """The loss's policy term alone (LIRPG's outer objective)."""
        return LossCoefficients(0.0, 0.0)


@dataclass(frozen=True)
class A2CLoss:
    """The loss and its parts (each a scalar tensor), so a non-finite one can be named."""

    total: torch.Tensor
    policy: torch.Tensor
    value: torch.Tensor
    entropy: torch.Tensor

    def parts(self) -> dict[str, torch.Tensor]:
        return {"policy loss": self.policy, "value loss": self.value, "entropy": self.entropy}


def a2c_loss(
    logits: torch.Tensor,
    values: torch.Tensor,
    actions: torch.Tensor,
    returns: torch.Tensor,
    coefficients: LossCoefficients,
    behaviour_log_probs: torch.Tensor | None = None,
    max_ratio: float | None = None,
    clip_range: float | None = None,
    advantages: torch.Tensor | None = None,
) -> A2CLoss:
    """The A2C loss of the module docstring on a batch of B samples.

    Args:
        logits: [B, A] policy logits; values: [B] value estimates V(s_t).
        actions: [B] a_t; returns: [B] return targets R_t (constants).
        coefficients: c_v and c_e.
        behaviour_log_probs: [B] log μ(a_t|s_t) for the importance-weighted (off-policy) policy
            term; None for the on-policy term.
        max_ratio: ρ̄, the importance ratios truncated to min(ρ_t, ρ̄) (their gradient is 0 where
            truncated, as IMPALA's); None: untruncated.
        clip_range: ε of the clipped surrogate (the module docstring), with
            ``behaviour_log_probs`` the old policy's; None: the A2C policy term.
        advantages: [B] A_t (constants) for the policy term; None: R_t - sg[V_θ(s_t)].
    """
    if logits.ndim != 2 or values.shape != (logits.shape[0],):
        raise ValueError(
            f"logits [B, A] and values [B], got {list(logits.shape)}, {list(values.shape)}"
        )
    log_probs = torch.log_softmax(logits, dim=1)
    log_pi_t = log_probs.gather(1, actions[:, None]).squeeze(1)
    advantage_t = returns - values.detach() if advantages is None else advantages
    if behaviour_log_probs is None:
        policy = -(advantage_t * log_pi_t).mean()
    else:
        ratio_t = torch.exp(log_pi_t - behaviour_log_probs)
        if max_ratio is not None:
            ratio_t = torch.clamp(ratio_t, max=max_ratio)
        if clip_range is None:
            policy = -(ratio_t * advantage_t).mean()
        else:
            clipped_t = torch.clamp(ratio_t, 1.0 - clip_range, 1.0 + clip_range)
            policy = -torch.minimum(ratio_t * advantage_t, clipped_t * advantage_t).mean()
    value = ((values - returns) ** 2).mean()
    entropy = -(log_probs.exp() * log_probs).sum(1).mean()
    total = policy + coefficients.value * value - coefficients.entropy * entropy
    return A2CLoss(total, policy, value, entropy)


def standardised(advantages: torch.Tensor) -> torch.Tensor:
    """[B] advantages shifted and scaled to mean 0 and standard deviation 1 over the batch (a
    batch whose advantages are all equal becomes zeros: no direction to prefer)."""
    centred = advantages - advantages.mean()
    return centred / (centred.std(unbiased=False) + 1e-8)
