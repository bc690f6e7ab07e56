"""The meta-gradient through one REINFORCE practice update (the paper's corridor agent).

The practice update (the paper's Eq. practice_policy_update, with a baseline b_t)::

    L^in(θ', η) = -(1/N) Σ_t (G^in_t(η) - b_t) log π_θ'(a_t | s_t)            (practice samples)
    θ'' = θ' + U(∇_θ' L^in)                                       (U: the optimiser's step)

The meta-gradient (the paper's Eqs. intrinsic_update, intrinsic_update_1a/1b, intrinsic_update_2)::

    ∇_η L^ex(θ'') = (∂θ''/∂η)^T ∇_θ'' L^ex(θ''),
    L^ex(θ'') = -(1/M) Σ_k ρ_k (G^ex_k - b_k),   ρ_k = π_θ''(a_k|s_k) / μ(a_k|s_k)   (match samples)

with μ the policy that played the match (μ = π_θ'' for the next match, so ρ = 1 at the value and
the gradient is the paper's on-policy Eq. 1a). With the step's second moment held constant (Adam's;
LIRPG's code differentiates RMSProp's, which A2C offers), θ'' is linear in the practice gradient g
with the diagonal Jacobian D = ∂θ''/∂g (plain SGD: D = -α), so::

    ∂L^ex/∂G^in_t = -(1/N) ∇_θ log π_θ'(a_t|s_t) · (D ⊙ ∇_θ'' L^ex)        (one forward-mode JVP)
    ∇_η L^ex = Σ_i W_i ∇_η r^in_η(i),   W = returns_vjp(∂L^ex/∂G^in)    (one backward through r_η)

:func:`reward_gradient` computes W (autodiff.through_rewards the last line);
:func:`reference_meta_gradient` differentiates the same quantity by double backward, and the tests
hold the two together.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import torch
from torch.autograd import forward_ad

from .autodiff import Params, forward_mode, grad_or_zeros, gradient_at, require_reward_graph
from .losses import importance_weighted_policy_gradient_loss, policy_gradient_loss
from .returns import check_time_series, discounted_returns, returns_vjp
from .samples import MatchSamples, PracticeSamples

# log_prob(params, obs, actions, practice) -> [T] log π_params(a_t | s_t, flag), flag from practice.
LogProbFn = Callable[[Params, torch.Tensor, torch.Tensor, bool], torch.Tensor]


def outer_loss(log_prob: LogProbFn, params: Params, match: MatchSamples) -> torch.Tensor:
    """L^ex at ``params`` on match samples, importance weighted by π/μ."""
    if match.baseline is None:
        raise ValueError("REINFORCE's outer loss needs match samples with their baseline")
    return importance_weighted_policy_gradient_loss(
        log_prob(params, match.obs, match.actions, False),
        match.behaviour_log_probs,
        match.returns - match.baseline,
    )


def reward_gradient(
    log_prob: LogProbFn,
    params_before: Params,
    params_after: Params,
    step_jacobian: Params,
    practice: PracticeSamples,
    match: MatchSamples,
) -> torch.Tensor:
    """W_t = ∂L^ex(θ'')/∂r^in_t for every practice step t: the meta-gradient with respect to the
    practice rewards themselves, through the practice update θ' -> θ'' (module docstring),
    without double backward: one backward at θ'', one forward-mode JVP at θ'.

    Args:
        log_prob: ``log_prob(params, obs, actions, practice) -> [T]`` log π_params(a_t|s_t); the
            practice samples are evaluated with the practice flag, the match samples without.
        params_before, params_after: θ' and θ'' (the values the practice update produced).
        step_jacobian: D = ∂θ''/∂g per parameter (optimizers.adam_update's third result).
        practice: the inner loss's samples.
        match: the outer loss's samples.
    """
    n = practice.actions.shape[0]
    check_time_series("practice.r_t", practice.r_t, n)
    outer, _ = gradient_at(params_after, lambda after: outer_loss(log_prob, after, match))
    tangent = {name: step_jacobian[name] * outer[name] for name in params_before}
    # Forward-mode AD: ∇_θ log π_θ'(a_t|s_t) · tangent for every t in one pass.
    with forward_mode():
        dual = {
            name: forward_ad.make_dual(p.detach(), tangent[name])
            for name, p in params_before.items()
        }
        log_pi_t = log_prob(dual, practice.obs, practice.actions, True)
        directional_t = forward_ad.unpack_dual(log_pi_t).tangent
    return_weights_t = -directional_t.detach() / n  # ∂L^ex / ∂G^in_t
    return returns_vjp(return_weights_t, practice.discount_t, practice.continues_t)


def reference_meta_gradient(
    log_prob: LogProbFn,
    params_before: Params,
    inner_update: Callable[[Params, Params], Params],
    practice: PracticeSamples,
    match: MatchSamples,
    wrt: Sequence[torch.Tensor],
) -> tuple[torch.Tensor, ...]:
    """The same gradient by brute force, for tests and checks: the inner gradient is taken with
    ``create_graph=True``, ``inner_update(θ', g) -> θ''`` applied to it (e.g. adam_update with
    its state bound), and the outer loss differentiated back through both (double backward).
    """
    require_reward_graph(practice.r_t)
    if practice.baseline_t is None:
        raise ValueError("REINFORCE's practice samples carry their baseline b_t")
    g_in_t = discounted_returns(
        practice.r_t, practice.discount_t, practice.continues_t, practice.bootstrap_t
    )
    before = {name: p.detach().requires_grad_(True) for name, p in params_before.items()}
    inner = policy_gradient_loss(
        log_prob(before, practice.obs, practice.actions, True), g_in_t - practice.baseline_t
    )
    grads = torch.autograd.grad(inner, list(before.values()), create_graph=True)
    after = inner_update(before, dict(zip(before, grads, strict=True)))
    return grad_or_zeros(outer_loss(log_prob, after, match), wrt)
