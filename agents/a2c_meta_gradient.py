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
N practice samples (the actor-critic's own, written out layer by layer in agents/networks.py, or
torch's forward-mode AD), and the last line one backward through the reward network on them. So the
whole η-gradient costs the floor (one forward and backward of L^ex on the M match samples) plus
work on the N practice samples only. :func:`a2c_meta_gradient` computes it;
:func:`reference_a2c_meta_gradient` differentiates the same update by double backward
(``create_graph=True`` through ``torch.func.functional_call``); the tests hold them together.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import torch
from torch.autograd import forward_ad

from .meta_gradient import Params, discounted_returns, returns_vjp

# forward(params, obs, practice) -> (logits [B, A], values [B]) of the actor-critic at params.
ActorCriticFn = Callable[[Params, torch.Tensor, bool], tuple[torch.Tensor, torch.Tensor]]
# jvp(params, tangents, obs, practice) -> (logits, values, their derivatives along tangents).
ActorCriticJvpFn = Callable[
    [Params, Params, torch.Tensor, bool],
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


@dataclass(frozen=True)
class InnerStep:
    """A clipped RMSProp step θ' -> θ'', kept so that it can be differentiated through."""

    params_before: dict[str, torch.Tensor]  # θ' (detached)
    params_after: dict[str, torch.Tensor]  # θ'' (detached)
    grads: dict[str, torch.Tensor]  # g, the loss gradient before clipping
    grad_norm: float  # ‖g‖
    max_grad_norm: float  # m
    step_jacobian: dict[str, torch.Tensor]  # D = ∂θ''/∂(c g), diagonal

    @property
    def clip_scale(self) -> float:
        return clip_scale(self.grad_norm, self.max_grad_norm)


def clipped_rmsprop_step(
    params: Params,
    grads: Params,
    state: RMSPropState,
    learning_rate: float,
    alpha: float,
    eps: float,
    max_grad_norm: float,
) -> tuple[InnerStep, RMSPropState]:
    """Clip ``grads`` to global norm ``max_grad_norm``, then :func:`rmsprop_update` (detached)."""
    before = {name: p.detach().clone() for name, p in params.items()}  # params change in place
    raw = {name: g.detach() for name, g in grads.items()}
    norm = float(global_norm(list(raw.values())))
    scale = clip_scale(norm, max_grad_norm)
    clipped = {name: g * scale for name, g in raw.items()}
    after, new_state, jacobian = rmsprop_update(before, clipped, state, learning_rate, alpha, eps)
    return InnerStep(before, after, raw, norm, max_grad_norm, jacobian), new_state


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
    """A JVP of any ``forward`` by torch's forward-mode AD (dual tensors)."""

    def jvp(
        params: Params, tangents: Params, obs: torch.Tensor, practice: bool
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        with forward_ad.dual_level(), warnings.catch_warnings():
            # torch loads its forward-mode decompositions through torch.jit on first use and
            # warns that torch.jit is deprecated; nothing here uses torch.jit.
            warnings.filterwarnings(
                "ignore", "`torch.jit.script` is deprecated", DeprecationWarning
            )
            dual = {name: forward_ad.make_dual(p, tangents[name]) for name, p in params.items()}
            logits, values = forward(dual, obs, practice)
            logits_, d_logits = forward_ad.unpack_dual(logits)
            values_, d_values = forward_ad.unpack_dual(values)
        return logits_, values_, d_logits, d_values

    return jvp


def a2c_meta_gradient(
    forward: ActorCriticFn,
    step: InnerStep,
    practice: PracticeBatch,
    match: ReplaySamples,
    coefficients: LossCoefficients,
    wrt: Sequence[torch.Tensor],
    jvp: ActorCriticJvpFn | None = None,
) -> tuple[tuple[torch.Tensor, ...], A2CLoss]:
    """∇_η L^ex(θ'') through the practice step (module docstring), and L^ex(θ'') itself.

    No double backward: one backward on the match samples at θ'', one forward-mode JVP on the
    practice samples at θ' (``jvp``, default torch's forward-mode AD through ``forward``), one
    backward through r_η.
    """
    n = practice.actions.shape[0]
    outer, loss = outer_gradient(forward, step.params_after, match, coefficients)
    # z and u as flat vectors over every parameter: a few ops instead of a few per parameter.
    names = list(step.params_before)

    def flat(tensors: Mapping[str, torch.Tensor]) -> torch.Tensor:
        return torch.cat([tensors[name].reshape(-1) for name in names])

    z = flat(step.step_jacobian) * flat(outer)
    if step.grad_norm > step.max_grad_norm:
        g = flat(step.grads)
        z = step.clip_scale * (z - (torch.dot(g, z) / step.grad_norm**2) * g)
    sizes = [step.params_before[name].numel() for name in names]
    tangents = {
        name: part.view_as(step.params_before[name])
        for name, part in zip(names, z.split(sizes), strict=True)
    }
    logits, _, d_logits, d_values = (jvp or forward_mode_jvp(forward))(
        step.params_before, tangents, practice.obs, True
    )
    # d log π(a_t) = d logit(a_t) - Σ_b π(b) d logit(b), the derivative of log-softmax.
    probs = torch.softmax(logits.detach(), 1)
    taken = d_logits.gather(1, practice.actions[:, None]).squeeze(1)
    d_log_pi_t = taken - (probs * d_logits).sum(1)
    return_weights_t = -(d_log_pi_t + 2 * coefficients.value * d_values).detach() / n
    reward_weights_t = returns_vjp(return_weights_t, practice.discount_t, practice.continues_t)
    surrogate = (reward_weights_t.to(practice.r_t.dtype) * practice.r_t).sum()
    return _grad_or_zeros(surrogate, wrt), loss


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
    return _grad_or_zeros(loss.total, wrt)


def _grad_or_zeros(loss: torch.Tensor, wrt: Sequence[torch.Tensor]) -> tuple[torch.Tensor, ...]:
    # The graph is kept: one practice update may be evaluated on several replay batches.
    grads = torch.autograd.grad(loss, list(wrt), allow_unused=True, retain_graph=True)
    return tuple(torch.zeros_like(w) if g is None else g for w, g in zip(wrt, grads, strict=True))
