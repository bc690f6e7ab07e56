"""The A2C loss, its clipped RMSProp step, and the meta-gradient through that step: pure functions.

Notation as agents/meta_gradient.py (the paper's): θ' before a practice update, θ'' after it, η
the practice reward's parameters, G^in_t(η) the practice returns, N practice samples, M match
samples. ``forward(params, obs, practice) -> (logits [B, A], values [B])`` is the actor-critic.

**The A2C loss** (OpenAI baselines' A2C; Mnih et al. 2016), on samples with return targets R_t::

    L(θ) = -(1/B) Σ_t ρ_t (R_t - sg[V_θ(s_t)])  +  c_v (1/B) Σ_t (V_θ(s_t) - R_t)²
           - c_e (1/B) Σ_t H(π_θ(·|s_t))

with sg a stop-gradient. On-policy (the learner's own updates) the first term is the usual
-(1/B) Σ_t A_t log π_θ(a_t|s_t): :func:`a2c_loss` writes it so; off-policy (the outer loss on
replayed match samples) ρ_t = π_θ(a_t|s_t) / μ(a_t|s_t), μ the policy that played them.

**The step** (baselines: ``tf.clip_by_global_norm`` then TensorFlow's RMSProp)::

    g = ∇_θ L,   c = m / max(‖g‖, m)                       (global-norm clip to m)
    v ← α v + (1 - α) (c g)²,   θ_new = θ - lr (c g) / sqrt(v + ε)

TensorFlow puts ε inside the square root and starts v at ones; :func:`rmsprop_update` does too.

**The meta-gradient.** The practice update is that step on the practice loss L^in(θ'; η), whose
returns are G^in(η) and whose baseline b_t = V_θ'(s_t) and bootstrap values do not depend on η.
The outer loss is the extrinsic A2C loss L^ex at θ'' on match samples (importance weighted).
Held constant, as LIRPG's public code does: the second-moment state v (after this step's update).
Not held constant: the clip factor c, whose derivative costs one dot product. With the diagonal
D = -lr / sqrt(v + ε) (so θ'' = θ' + D ⊙ (c g)), the chain rule gives::

    z = D ⊙ ∇_θ'' L^ex(θ'')                                        (one backward on M samples)
    u = ∂L^ex/∂g = c (z - ĝ (ĝ · z))  if ‖g‖ > m,  else z,    ĝ = g / ‖g‖
    ∂g/∂G^in_t = -(1/N) (∇_θ log π_θ'(a_t|s_t) + 2 c_v ∇_θ V_θ'(s_t))     (the entropy term
                                                                      and the baseline drop out)
    w_t = ∂L^ex/∂G^in_t = -(1/N) (u · ∇_θ log π_θ'(a_t|s_t) + 2 c_v u · ∇_θ V_θ'(s_t))
    ∇_η L^ex = Σ_i W_i ∇_η r^in_η(i),   W = returns_vjp(w)

u · ∇_θ log π and u · ∇_θ V for all t are one forward-mode Jacobian-vector product at θ' on the
N practice samples (the actor-critic's own, written out layer by layer in agents/networks.py from
the forward pass the practice update made anyway, or torch's forward-mode AD), and the last line
one backward through the reward network on them. So the whole η-gradient costs the floor (one
forward and backward of L^ex on the M match samples) plus work on the N practice samples only.
:func:`a2c_reward_gradient` computes W = ∂L^ex/∂r^in (all a method needs that differentiates its
rewards itself), :func:`a2c_meta_gradient` goes on through r_η's autograd graph;
:func:`reference_a2c_meta_gradient` differentiates the same update by double backward
(``create_graph=True`` through ``torch.func.functional_call``); the tests hold them together.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import torch
from torch.autograd import forward_ad

from .meta_gradient import (
    Params,
    discounted_returns,
    forward_mode,
    grad_or_zeros,
    require_reward_graph,
    returns_vjp,
    through_rewards,
)

# forward(params, obs, practice) -> (logits [B, A], values [B]) of the actor-critic at params.
ActorCriticFn = Callable[[Params, torch.Tensor, bool], tuple[torch.Tensor, torch.Tensor]]
# jvp(params, tangents, obs, practice, saved) -> (logits, values, their derivatives along
# tangents); ``saved`` is PracticeBatch.saved, the forward pass at params that the JVP may reuse.
ActorCriticJvpFn = Callable[
    [Params, Params, torch.Tensor, bool, Any],
    tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor],
]


# -- the loss ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class LossCoefficients:
    value: float  # c_v
    entropy: float  # c_e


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
    returns_t: torch.Tensor,
    coefficients: LossCoefficients,
    behaviour_log_pi_t: torch.Tensor | None = None,
) -> A2CLoss:
    """The A2C loss of the module docstring on a batch of B samples.

    Args:
        logits: [B, A] policy logits; values: [B] value estimates V(s_t).
        actions: [B] a_t; returns_t: [B] return targets R_t (constants).
        coefficients: c_v and c_e.
        behaviour_log_pi_t: [B] log μ(a_t|s_t) for the importance-weighted (off-policy) policy
            term; None for the on-policy term.
    """
    if logits.ndim != 2 or values.shape != (logits.shape[0],):
        raise ValueError(
            f"logits [B, A] and values [B], got {list(logits.shape)}, {list(values.shape)}"
        )
    log_probs = torch.log_softmax(logits, dim=1)
    log_pi_t = log_probs.gather(1, actions[:, None]).squeeze(1)
    advantage_t = returns_t - values.detach()
    if behaviour_log_pi_t is None:
        policy = -(advantage_t * log_pi_t).mean()
    else:
        ratio_t = torch.exp(log_pi_t - behaviour_log_pi_t)
        policy = -(ratio_t * advantage_t).mean()
    value = ((values - returns_t) ** 2).mean()
    entropy = -(log_probs.exp() * log_probs).sum(1).mean()
    total = policy + coefficients.value * value - coefficients.entropy * entropy
    return A2CLoss(total, policy, value, entropy)


# -- the step ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class RMSPropState:
    """TensorFlow RMSProp's running average of squared gradients, per parameter."""

    square_average: dict[str, torch.Tensor]

    @staticmethod
    def initial(params: Params) -> RMSPropState:
        """Ones, as TensorFlow starts it (so the first steps are small)."""
        return RMSPropState({name: torch.ones_like(p) for name, p in params.items()})


def global_norm(tensors: Sequence[torch.Tensor]) -> torch.Tensor:
    norms = torch._foreach_norm([t.detach() for t in tensors])
    return torch.linalg.vector_norm(torch.stack(norms))


def clip_scale(norm: float, max_norm: float) -> float:
    """c = m / max(‖g‖, m), as tf.clip_by_global_norm (1 when no clipping is needed)."""
    return max_norm / max(norm, max_norm)


def rmsprop_update(
    params: Params,
    grads: Params,
    state: RMSPropState,
    learning_rate: float,
    alpha: float,
    eps: float,
) -> tuple[dict[str, torch.Tensor], RMSPropState, dict[str, torch.Tensor]]:
    """One TensorFlow RMSProp step: v ← α v + (1 - α) g², θ_new = θ - lr g / sqrt(v + ε).

    Differentiable in ``grads`` through the numerator only (v is held constant). Returns the new
    parameters, the new state (detached) and the Jacobian diagonal D = ∂θ_new/∂g = -lr/sqrt(v + ε).
    """
    names = list(params)
    for name in names:
        if grads[name].shape != params[name].shape:
            raise ValueError(
                f"gradient of {name} has shape {list(grads[name].shape)}, "
                f"not {list(params[name].shape)}"
            )
    # One fused op per stage over every parameter (torch._foreach_*): a step costs a few ops.
    detached = [grads[name].detach() for name in names]
    squares = torch._foreach_mul([state.square_average[name] for name in names], alpha)
    torch._foreach_addcmul_(squares, detached, detached, value=1 - alpha)
    step_sizes = torch._foreach_add(squares, eps)
    torch._foreach_rsqrt_(step_sizes)
    torch._foreach_mul_(step_sizes, learning_rate)
    if any(grads[name].requires_grad for name in names):
        updated = [params[n] - s * grads[n] for n, s in zip(names, step_sizes, strict=True)]
    else:
        updated = list(
            torch._foreach_sub(
                [params[name] for name in names], torch._foreach_mul(step_sizes, detached)
            )
        )
    new_params = dict(zip(names, updated, strict=True))
    square = dict(zip(names, squares, strict=True))
    jacobian = dict(zip(names, torch._foreach_neg(step_sizes), strict=True))
    return new_params, RMSPropState(square), jacobian


def clipped_rmsprop_step_(
    params: list[torch.Tensor],
    grads: list[torch.Tensor],
    square_average: list[torch.Tensor],
    learning_rate: float,
    alpha: float,
    eps: float,
    max_grad_norm: float,
) -> None:
    """The same step as :func:`clipped_rmsprop_step`, in place (parameters and state), for the
    updates nobody differentiates through: a handful of fused ops over every parameter."""
    scale = clip_scale(float(global_norm(grads)), max_grad_norm)
    clipped = torch._foreach_mul(grads, scale)
    torch._foreach_mul_(square_average, alpha)
    torch._foreach_addcmul_(square_average, clipped, clipped, value=1 - alpha)
    denominators = torch._foreach_add(square_average, eps)
    torch._foreach_sqrt_(denominators)
    torch._foreach_addcdiv_(params, clipped, denominators, value=-learning_rate)


class FlatBuffer:
    """One flat vector over named parameters, and views of it shaped like them, made once.

    The η-gradient's tangent is one vector over every parameter for its few vector ops and a
    tensor per parameter for the JVP; filling these views costs one op per call where
    concatenating and splitting again cost two dozen (each a few microseconds on 80 samples).
    """

    def __init__(self, like: Params) -> None:
        sizes = [p.numel() for p in like.values()]
        first = next(iter(like.values()))
        self.flat = torch.empty(sum(sizes), dtype=first.dtype, device=first.device)
        parts = self.flat.split(sizes)
        self.views = {
            name: part.view(p.shape) for (name, p), part in zip(like.items(), parts, strict=True)
        }
        self._view_list = list(self.views.values())

    def fits(self, like: Params) -> bool:
        """Whether ``like`` has this buffer's names in its order, shapes, dtype and device (a
        network may have been converted since, with ``.double()``)."""
        first = next(iter(like.values()))
        return (
            (self.flat.dtype, self.flat.device) == (first.dtype, first.device)
            and list(like) == list(self.views)
            and all(like[name].shape == view.shape for name, view in self.views.items())
        )

    def fill(self, tensors: Params) -> torch.Tensor:
        """Copies ``tensors`` (named as ``like``) in; returns the flat vector (overwritten by the
        next call)."""
        torch._foreach_copy_(self._view_list, [tensors[name] for name in self.views])
        return self.flat


@dataclass(frozen=True)
class InnerStep:
    """A clipped RMSProp step θ' -> θ'', kept so that it can be differentiated through."""

    params_before: dict[str, torch.Tensor]  # θ' (detached)
    params_after: dict[str, torch.Tensor]  # θ'' (detached)
    grads: dict[str, torch.Tensor]  # g, the loss gradient before clipping
    grad_norm: float  # ‖g‖
    max_grad_norm: float  # m
    step_jacobian: dict[str, torch.Tensor]  # D = ∂θ''/∂(c g), diagonal
    # Where the η-gradient builds its tangent; a learner shares one between its steps.
    buffer: FlatBuffer | None = None

    def __post_init__(self) -> None:
        # The flat vectors below are laid out in params_before's order, as the buffer must be.
        if self.buffer is not None and not self.buffer.fits(self.params_before):
            raise ValueError(
                "the tangent buffer does not fit these parameters (names in their order, "
                "shapes, dtype, device): make it with FlatBuffer(params)"
            )

    @property
    def clip_scale(self) -> float:
        return clip_scale(self.grad_norm, self.max_grad_norm)

    # Flat over every parameter (in params_before's order): the meta-gradient's few vector ops.
    @functools.cached_property
    def flat_grads(self) -> torch.Tensor:
        return _flat(self.grads, self.params_before)

    @functools.cached_property
    def flat_step_jacobian(self) -> torch.Tensor:
        return _flat(self.step_jacobian, self.params_before)

    @functools.cached_property
    def tangent_buffer(self) -> FlatBuffer:
        return self.buffer or FlatBuffer(self.params_before)


def _flat(tensors: Params, order: Params) -> torch.Tensor:
    return torch.cat([tensors[name].reshape(-1) for name in order])


def clipped_rmsprop_step(
    params: Params,
    grads: Params,
    state: RMSPropState,
    learning_rate: float,
    alpha: float,
    eps: float,
    max_grad_norm: float,
    buffer: FlatBuffer | None = None,
) -> tuple[InnerStep, RMSPropState]:
    """Clip ``grads`` to global norm ``max_grad_norm``, then :func:`rmsprop_update` (detached);
    ``buffer`` (of ``params``' shapes) is where the η-gradient will build its tangent."""
    before = {name: p.detach().clone() for name, p in params.items()}  # params change in place
    raw = {name: g.detach() for name, g in grads.items()}
    norm = float(global_norm(list(raw.values())))
    scale = clip_scale(norm, max_grad_norm)
    clipped = {name: g * scale for name, g in raw.items()}
    after, new_state, jacobian = rmsprop_update(before, clipped, state, learning_rate, alpha, eps)
    return InnerStep(before, after, raw, norm, max_grad_norm, jacobian, buffer), new_state


# -- the meta-gradient -------------------------------------------------------------------------


@dataclass(frozen=True)
class PracticeBatch:
    """The practice samples an inner step was computed on (constants but ``r_t``)."""

    obs: torch.Tensor  # [N, ...] s_t
    actions: torch.Tensor  # [N] a_t
    r_t: torch.Tensor  # [N] practice rewards r^in_η, carrying the graph to η
    discount_t: torch.Tensor  # [N] as in discounted_returns
    continues_t: torch.Tensor  # [N]
    bootstrap_t: torch.Tensor  # [N] V_θ'(s_{t+1}) where a piece was cut
    # The actor-critic's forward pass at θ' on obs (practice flag), detached, as the practice
    # update made it (ActorCritic.functional_saving); the JVP reuses it. None: made again. A
    # copy with other obs must drop it (only the batch size and flag are checked).
    saved: Any = None


@dataclass(frozen=True)
class ReplaySamples:
    """Match samples, in no particular order, for the outer (extrinsic) loss."""

    obs: torch.Tensor  # [M, ...] s_k
    actions: torch.Tensor  # [M] a_k
    behaviour_log_pi_t: torch.Tensor  # [M] log μ(a_k|s_k), stored when the sample was played
    returns_t: torch.Tensor  # [M] R_k, the n-step return computed when it was played

    @property
    def size(self) -> int:
        return int(self.actions.shape[0])


def outer_loss(
    forward: ActorCriticFn, params: Params, match: ReplaySamples, coefficients: LossCoefficients
) -> A2CLoss:
    """L^ex at ``params`` on replayed match samples, importance weighted by π/μ."""
    logits, values = forward(params, match.obs, False)
    return a2c_loss(
        logits, values, match.actions, match.returns_t, coefficients, match.behaviour_log_pi_t
    )


def outer_gradient(
    forward: ActorCriticFn, params: Params, match: ReplaySamples, coefficients: LossCoefficients
) -> tuple[dict[str, torch.Tensor], A2CLoss]:
    """∇_θ L^ex at ``params`` (and the loss): the floor every η-gradient pays."""
    leaves = {name: p.detach().requires_grad_(True) for name, p in params.items()}
    loss = outer_loss(forward, leaves, match, coefficients)
    grads = torch.autograd.grad(loss.total, list(leaves.values()), allow_unused=True)
    return {
        name: torch.zeros_like(p) if g is None else g
        for (name, p), g in zip(leaves.items(), grads, strict=True)
    }, loss


def forward_mode_jvp(forward: ActorCriticFn) -> ActorCriticJvpFn:
    """A JVP of any ``forward`` by torch's forward-mode AD (dual tensors); it makes its own pass."""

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
    practice: PracticeBatch,
    match: ReplaySamples,
    coefficients: LossCoefficients,
    jvp: ActorCriticJvpFn | None = None,
) -> tuple[torch.Tensor, A2CLoss]:
    """W = ∂L^ex(θ'')/∂r^in_t for every practice step t (module docstring), and L^ex(θ'').

    No double backward: one backward on the match samples at θ'', one forward-mode JVP on the
    practice samples at θ' (``jvp``, default torch's forward-mode AD through ``forward``).
    """
    n = practice.actions.shape[0]
    outer, loss = outer_gradient(forward, step.params_after, match, coefficients)
    # z and u as one flat vector over every parameter: a few ops instead of a few per parameter.
    buffer = step.tangent_buffer
    u = buffer.fill(outer).mul_(step.flat_step_jacobian)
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
    practice: PracticeBatch,
    match: ReplaySamples,
    coefficients: LossCoefficients,
    wrt: Sequence[torch.Tensor],
    jvp: ActorCriticJvpFn | None = None,
) -> tuple[tuple[torch.Tensor, ...], A2CLoss]:
    """∇_η L^ex(θ'') through the practice step (module docstring), and L^ex(θ'') itself:
    :func:`a2c_reward_gradient`, then one backward through ``practice.r_t``'s graph to ``wrt``."""
    reward_weights_t, loss = a2c_reward_gradient(forward, step, practice, match, coefficients, jvp)
    return through_rewards(reward_weights_t, practice.r_t, wrt), loss


def reference_a2c_meta_gradient(
    forward: ActorCriticFn,
    params_before: Params,
    state: RMSPropState,
    learning_rate: float,
    alpha: float,
    eps: float,
    max_grad_norm: float,
    practice: PracticeBatch,
    match: ReplaySamples,
    coefficients: LossCoefficients,
    wrt: Sequence[torch.Tensor],
) -> tuple[torch.Tensor, ...]:
    """The same gradient by brute force: the practice step is rebuilt from ``state`` (the
    RMSProp state before it) with ``create_graph=True``, the clip factor left in the graph and
    the new second moment detached, and L^ex(θ''(η)) is differentiated back through all of it.
    """
    require_reward_graph(practice.r_t)
    g_in_t = discounted_returns(
        practice.r_t, practice.discount_t, practice.continues_t, practice.bootstrap_t
    )
    before = {name: p.detach().requires_grad_(True) for name, p in params_before.items()}
    logits, values = forward(before, practice.obs, True)
    inner = a2c_loss(logits, values, practice.actions, g_in_t, coefficients)
    grads = torch.autograd.grad(inner.total, list(before.values()), create_graph=True)
    norm = torch.sqrt(torch.stack([(g**2).sum() for g in grads]).sum())
    scale = max_grad_norm / torch.clamp(norm, min=max_grad_norm)
    after = {}
    for (name, param), grad in zip(before.items(), grads, strict=True):
        clipped = scale * grad
        v = alpha * state.square_average[name] + (1 - alpha) * clipped.detach() ** 2
        after[name] = param - learning_rate * clipped / torch.sqrt(v + eps)
    loss = outer_loss(forward, after, match, coefficients)
    return grad_or_zeros(loss.total, wrt)
