"""The meta-gradient through one A2C practice update (the paper's Atari agents).

The practice update is the clipped RMSProp step (optimizers) on the A2C loss (losses) of the
practice returns G^in(η), whose baseline V_θ'(s_t) and bootstrap values do not depend on η; the
outer loss is the extrinsic A2C loss L^ex at θ'' on match samples, importance weighted. By
default the new second moment v is held constant; LIRPG's public code differentiates it
(:class:`Outer`'s ``second_moment``; the effect is about 1 %); the clip factor c is never held
(its derivative costs one dot product). With D = -lr / sqrt(v + ε) (θ'' = θ' + D ⊙ (c g)), the
chain rule gives::

    z = D ⊙ ∇_θ'' L^ex(θ'')                                        (one backward on M samples)
    u = ∂L^ex/∂g = c (z - ĝ (ĝ · z))  if ‖g‖ > m,  else z,    ĝ = g / ‖g‖
    w_t = ∂L^ex/∂G^in_t = -(1/N) (u · ∇_θ log π_θ'(a_t|s_t) + 2 c_v u · ∇_θ V_θ'(s_t))
    ∇_η L^ex = Σ_i W_i ∇_η r^in_η(i),   W = returns_vjp(w)

(the entropy term and the baseline drop out of ∂g/∂G^in; with v differentiated, D becomes
D ⊙ (1 - (1 - α)(c g)² / (v + ε)), still diagonal). The products with u for all t are one
forward-mode JVP at θ' on the N practice samples, so the η-gradient costs the floor (one forward
and backward of L^ex on the M match samples) plus work on the N practice samples only.
:func:`a2c_reward_gradient` gives W, :func:`a2c_meta_gradient` goes on through r_η's graph, and
:func:`reference_a2c_meta_gradient` differentiates the same update by double backward; the tests
hold them together.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import torch
from torch.autograd import forward_ad

from .autodiff import (
    Params,
    forward_mode,
    grad_or_zeros,
    gradient_at,
    require_reward_graph,
    through_rewards,
)
from .losses import A2CLoss, LossCoefficients, a2c_loss
from .optimizers import InnerStep, RMSPropSettings, RMSPropState
from .returns import discounted_returns, returns_vjp
from .samples import MatchSamples, PracticeSamples


@dataclass(frozen=True)
class Outer:
    """How the η-gradient is taken (meta_gradient's options; the defaults are the paper's):

    * ``objective``: "full", the A2C loss of the match samples (policy, value and entropy
      terms), or "policy", its policy term alone (LIRPG's outer objective);
    * ``second_moment``: "held", RMSProp's new second moment a constant of the lookahead, or
      "differentiated" through it (LIRPG's code);
    * ``max_ratio``: ρ̄, the importance ratios π_θ''/μ truncated at it; None: untruncated.
    """

    objective: str = "full"
    second_moment: str = "held"
    max_ratio: float | None = None

    def __post_init__(self) -> None:
        if self.objective not in ("full", "policy"):
            raise ValueError(f"objective={self.objective!r}: choose 'full' or 'policy'")
        if self.second_moment not in ("held", "differentiated"):
            raise ValueError(
                f"second_moment={self.second_moment!r}: choose 'held' or 'differentiated'"
            )
        if self.max_ratio is not None and not self.max_ratio > 0:
            raise ValueError(f"max_ratio={self.max_ratio!r}: must be > 0 (or None, untruncated)")

    def coefficients(self, coefficients: LossCoefficients) -> LossCoefficients:
        return coefficients if self.objective == "full" else coefficients.policy_only()


PAPER = Outer()  # the paper's η-gradient: the full A2C loss, the second moment held, no truncation


# forward(params, obs, practice) -> (logits [B, A], values [B]) of the actor-critic at params.
ActorCriticFn = Callable[[Params, torch.Tensor, bool], tuple[torch.Tensor, torch.Tensor]]
# jvp(params, tangents, obs, practice, saved) -> (logits, values, their derivatives along
# tangents); ``saved`` is PracticeSamples.saved, the forward pass at params the JVP may reuse.
ActorCriticJvpFn = Callable[
    [Params, Params, torch.Tensor, bool, Any],
    tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor],
]


def outer_loss(
    forward: ActorCriticFn,
    params: Params,
    match: MatchSamples,
    coefficients: LossCoefficients,
    max_ratio: float | None = None,
) -> A2CLoss:
    """L^ex at ``params`` on match samples, importance weighted by π/μ (truncated at
    ``max_ratio``)."""
    logits, values = forward(params, match.obs, False)
    return a2c_loss(
        logits,
        values,
        match.actions,
        match.returns,
        coefficients,
        match.behaviour_log_probs,
        max_ratio,
    )


def outer_gradient(
    forward: ActorCriticFn,
    params: Params,
    match: MatchSamples,
    coefficients: LossCoefficients,
    max_ratio: float | None = None,
) -> tuple[dict[str, torch.Tensor], A2CLoss]:
    """∇_θ L^ex at ``params`` (and the loss): the floor every η-gradient pays."""
    return gradient_at(
        params, lambda leaves: outer_loss(forward, leaves, match, coefficients, max_ratio)
    )


def forward_mode_jvp(forward: ActorCriticFn) -> ActorCriticJvpFn:
    """A JVP of any ``forward`` by torch's forward-mode AD (dual tensors); it makes its own pass
    and ignores a saved one."""

    def jvp(
        params: Params, tangents: Params, obs: torch.Tensor, practice: bool, saved: Any = None
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        with forward_mode():
            dual = {name: forward_ad.make_dual(p, tangents[name]) for name, p in params.items()}
            logits, values = forward(dual, obs, practice)
            logits_, d_logits = forward_ad.unpack_dual(logits)
            values_, d_values = forward_ad.unpack_dual(values)
        return logits_, values_, d_logits, d_values

    return jvp


def a2c_reward_gradient(
    forward: ActorCriticFn,
    step: InnerStep,
    practice: PracticeSamples,
    match: MatchSamples,
    coefficients: LossCoefficients,
    jvp: ActorCriticJvpFn | None = None,
    how: Outer = PAPER,
) -> tuple[torch.Tensor, A2CLoss]:
    """W = ∂L^ex(θ'')/∂r^in_t for every practice step t (module docstring), and L^ex(θ'');
    ``coefficients`` are the practice update's, ``how`` the η-gradient's :class:`Outer`.

    No double backward: one backward on the match samples at θ'', one forward-mode JVP on the
    practice samples at θ' (``jvp``, default torch's forward-mode AD through ``forward``).
    """
    n = practice.actions.shape[0]
    outer, loss = outer_gradient(
        forward, step.params_after, match, how.coefficients(coefficients), how.max_ratio
    )
    # z and u as one flat vector over every parameter: a few ops instead of a few per parameter.
    buffer = step.tangent_buffer
    jacobian = (
        step.flat_step_jacobian if how.second_moment == "held" else step.flat_step_jacobian_moment
    )
    u = buffer.fill(outer).mul_(jacobian)
    if step.grad_norm > step.max_grad_norm:
        along = float(torch.dot(step.flat_grads, u)) / step.grad_norm**2
        u.add_(step.flat_grads, alpha=-along).mul_(step.clip_scale)
    logits, _, d_logits, d_values = (jvp or forward_mode_jvp(forward))(
        step.params_before, buffer.views, practice.obs, True, practice.saved
    )
    # d log π(a_t) = d logit(a_t) - Σ_b π(b) d logit(b), the derivative of log-softmax.
    taken = torch.zeros_like(logits).scatter_(1, practice.actions[:, None], 1.0)
    d_log_pi_t = torch.linalg.vecdot(taken.sub_(torch.softmax(logits, 1)), d_logits)
    return_weights_t = d_log_pi_t.add_(d_values, alpha=2 * coefficients.value).mul_(-1 / n)
    # (No graph to cut: the JVP ran on detached tensors, and returns_vjp reads plain numbers.)
    reward_weights_t = returns_vjp(return_weights_t, practice.discount_t, practice.continues_t)
    return reward_weights_t, loss


def a2c_meta_gradient(
    forward: ActorCriticFn,
    step: InnerStep,
    practice: PracticeSamples,
    match: MatchSamples,
    coefficients: LossCoefficients,
    wrt: Sequence[torch.Tensor],
    jvp: ActorCriticJvpFn | None = None,
    how: Outer = PAPER,
) -> tuple[tuple[torch.Tensor, ...], A2CLoss]:
    """∇_η L^ex(θ'') through the practice step (module docstring), and L^ex(θ'') itself:
    :func:`a2c_reward_gradient`, then one backward through ``practice.r_t``'s graph to ``wrt``."""
    reward_weights_t, loss = a2c_reward_gradient(
        forward, step, practice, match, coefficients, jvp, how
    )
    return through_rewards(reward_weights_t, practice.r_t, wrt), loss


def reference_a2c_meta_gradient(
    forward: ActorCriticFn,
    params_before: Params,
    state: RMSPropState,
    learning_rate: float,
    settings: RMSPropSettings,
    practice: PracticeSamples,
    match: MatchSamples,
    coefficients: LossCoefficients,
    wrt: Sequence[torch.Tensor],
    how: Outer = PAPER,
) -> tuple[torch.Tensor, ...]:
    """The same gradient by brute force: the practice step is rebuilt from ``state`` (the
    RMSProp state before it) with ``create_graph=True``, the clip factor left in the graph, the
    new second moment detached (or not: ``how.second_moment``), and L^ex(θ''(η)) is
    differentiated back through all of it.
    """
    require_reward_graph(practice.r_t)
    assert settings.max_grad_norm is not None
    g_in_t = discounted_returns(
        practice.r_t, practice.discount_t, practice.continues_t, practice.bootstrap_t
    )
    before = {name: p.detach().requires_grad_(True) for name, p in params_before.items()}
    logits, values = forward(before, practice.obs, True)
    inner = a2c_loss(logits, values, practice.actions, g_in_t, coefficients)
    grads = [
        torch.zeros_like(p) if g is None else g  # a head the practice loss does not use
        for p, g in zip(
            before.values(),
            torch.autograd.grad(
                inner.total, list(before.values()), create_graph=True, allow_unused=True
            ),
            strict=True,
        )
    ]
    norm = torch.sqrt(torch.stack([(g**2).sum() for g in grads]).sum())
    scale = settings.max_grad_norm / torch.clamp(norm, min=settings.max_grad_norm)
    alpha = settings.alpha
    after = {}
    for (name, param), grad in zip(before.items(), grads, strict=True):
        clipped = scale * grad
        squared = clipped**2 if how.second_moment == "differentiated" else clipped.detach() ** 2
        v = alpha * state.square_average[name] + (1 - alpha) * squared
        after[name] = param - learning_rate * clipped / torch.sqrt(v + settings.eps)
    outer = outer_loss(forward, after, match, how.coefficients(coefficients), how.max_ratio)
    return grad_or_zeros(outer.total, wrt)
