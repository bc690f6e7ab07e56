"""The maths of learning practice rewards by meta-gradient, as small pure functions.

Notation follows the paper ("How Should an Agent Practice?", section "Algorithm for learning
practice rewards"): θ' are the policy parameters before a practice update and θ'' after it; η the
practice reward parameters; r^in_η the practice (intrinsic) reward, G^in its return; G^ex the
extrinsic return of match samples. Arrays are time-indexed: ``r_t``, ``discount_t``,
``continues_t`` are [T] over the steps of one or more consecutive episodes.

The practice update (the paper's Eq. practice_policy_update, with a baseline b_t)::

    L^in(θ', η) = -(1/N) Σ_t (G^in_t(η) - b_t) log π_θ'(a_t | s_t)            (practice samples)
    θ'' = θ' + U(∇_θ' L^in)                                       (U: the optimiser's step)

The meta-gradient (the paper's Eqs. intrinsic_update, intrinsic_update_1a/1b, intrinsic_update_2)::

    ∇_η L^ex(θ'') = (∂θ''/∂η)^T ∇_θ'' L^ex(θ''),
    L^ex(θ'') = -(1/M) Σ_k ρ_k (G^ex_k - b_k),   ρ_k = π_θ''(a_k|s_k) / μ(a_k|s_k)   (match samples)

with μ the policy that played the match. For the next-match variant μ = π_θ'' and ρ = 1 at the
value, so the gradient is the paper's on-policy Eq. 1a; for the previous-match variant μ = π_θ and
the ratio is the importance weight (the paper prints a division by log π_θ; that is a typo for the
ratio). With the Adam step U and its second moment held constant (as LIRPG's code does with
RMSProp), θ'' is linear in the practice gradient g through the first moment, with the diagonal
Jacobian D = ∂θ''/∂g (for plain SGD, D = -α). Then (Eq. intrinsic_update_2, chain rule written
out)::

    ∂L^ex/∂G^in_t = -(1/N) ∇_θ log π_θ'(a_t|s_t) · (D ⊙ ∇_θ'' L^ex)        (one forward-mode JVP)
    ∇_η L^ex = Σ_i W_i ∇_η r^in_η(i),   W = returns_vjp(∂L^ex/∂G^in)    (one backward through r_η)

:func:`reward_gradient` computes W, :func:`through_rewards` the last line;
:func:`reference_meta_gradient` differentiates the same quantity by double-backward
(``create_graph=True``) through ``torch.func.functional_call``, and the tests hold the two
together.
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass

import torch
from torch.autograd import forward_ad

Params = Mapping[str, torch.Tensor]
# log_prob(params, obs, actions, practice) -> [T] log π_params(a_t | s_t, flag), flag from practice.
LogProbFn = Callable[[Params, torch.Tensor, torch.Tensor, bool], torch.Tensor]


def _check_time_series(name: str, x: torch.Tensor, length: int | None = None) -> None:
    if x.ndim != 1:
        raise ValueError(f"{name} must be 1-D [T], got shape {list(x.shape)}")
    if length is not None and x.shape[0] != length:
        raise ValueError(f"{name} has {x.shape[0]} steps, expected {length}")


# -- returns -----------------------------------------------------------------------------------


def _returns_scan(
    r_t: torch.Tensor,
    discount_t: torch.Tensor,
    continues_t: torch.Tensor,
    bootstrap_t: torch.Tensor,
) -> torch.Tensor:
    rewards, discounts = r_t.tolist(), discount_t.tolist()
    continues, bootstraps = continues_t.tolist(), bootstrap_t.tolist()
    g_t = [0.0] * len(rewards)
    following = 0.0
    for t in range(len(rewards) - 1, -1, -1):
        ahead = following if continues[t] else bootstraps[t]
        following = rewards[t] + discounts[t] * ahead
        g_t[t] = following
    return torch.tensor(g_t, dtype=r_t.dtype)


def returns_vjp(
    w_t: torch.Tensor, discount_t: torch.Tensor, continues_t: torch.Tensor
) -> torch.Tensor:
    """The vector-Jacobian product of :func:`discounted_returns` with respect to ``r_t``.

    Since G_t = Σ_{i>=t} (Π_{k=t}^{i-1} discount_k continues_k) r_i is linear in r, for weights w_t
    on the returns the weights on the rewards are W_i = ∂(Σ_t w_t G_t)/∂r_i, computed forward in
    time: W_i = w_i + discount_{i-1} continues_{i-1} W_{i-1}.
    """
    _check_time_series("w_t", w_t)
    _check_time_series("discount_t", discount_t, w_t.shape[0])
    _check_time_series("continues_t", continues_t, w_t.shape[0])
    weights, carries = w_t.tolist(), (discount_t * continues_t).tolist()
    out = [0.0] * len(weights)
    carried = 0.0
    for i, weight in enumerate(weights):
        carried = weight + carried
        out[i] = carried
        carried *= carries[i]
    return torch.tensor(out, dtype=w_t.dtype)


class _DiscountedReturns(torch.autograd.Function):
    """O(T) returns with an O(T) backward (returns_vjp), differentiable in r_t only."""

    @staticmethod
    def forward(ctx, r_t, discount_t, continues_t, bootstrap_t):  # type: ignore[no-untyped-def]
        ctx.save_for_backward(discount_t, continues_t)
        return _returns_scan(r_t.detach(), discount_t, continues_t, bootstrap_t.detach())

    @staticmethod
    def backward(ctx, grad_g):  # type: ignore[no-untyped-def]
        discount_t, continues_t = ctx.saved_tensors
        return returns_vjp(grad_g, discount_t, continues_t), None, None, None


def discounted_returns(
    r_t: torch.Tensor,
    discount_t: torch.Tensor,
    continues_t: torch.Tensor,
    bootstrap_t: torch.Tensor | None = None,
) -> torch.Tensor:
    """Returns of consecutive episodes, the paper's G(s_t, a_t) = Σ_{i>=t} γ^{i-t} r_i per episode.

    G_t = r_t + discount_t (continues_t G_{t+1} + (1 - continues_t) bootstrap_t).

    Args:
        r_t: [T] rewards.
        discount_t: [T] γ, or 0 where the episode terminated at step t.
        continues_t: [T] 1 where step t+1 belongs to the same episode, else 0 (last must be 0).
        bootstrap_t: [T] value estimates of s_{t+1}, used only where an episode was cut after
            step t (continues 0, discount > 0); default zeros. Treated as constants.

    Differentiable with respect to ``r_t`` (the backward is :func:`returns_vjp`).
    """
    _check_time_series("r_t", r_t)
    length = r_t.shape[0]
    _check_time_series("discount_t", discount_t, length)
    _check_time_series("continues_t", continues_t, length)
    if length and continues_t[-1]:
        raise ValueError("continues_t[-1] must be 0: the last step has no successor in r_t")
    if bootstrap_t is None:
        bootstrap_t = torch.zeros_like(r_t)
    _check_time_series("bootstrap_t", bootstrap_t, length)
    if not r_t.requires_grad:  # constants: the scan alone, without autograd's bookkeeping
        return _returns_scan(r_t, discount_t, continues_t, bootstrap_t)
    return _DiscountedReturns.apply(r_t, discount_t, continues_t, bootstrap_t)


# -- losses ------------------------------------------------------------------------------------


def policy_gradient_loss(log_pi_t: torch.Tensor, advantage_t: torch.Tensor) -> torch.Tensor:
    """-(1/T) Σ_t A_t log π(a_t|s_t): its gradient is minus the REINFORCE estimate (Eq. 1)."""
    _check_time_series("log_pi_t", log_pi_t)
    _check_time_series("advantage_t", advantage_t, log_pi_t.shape[0])
    return -(advantage_t * log_pi_t).mean()


def importance_weighted_policy_gradient_loss(
    log_pi_t: torch.Tensor, behaviour_log_pi_t: torch.Tensor, advantage_t: torch.Tensor
) -> torch.Tensor:
    """-(1/T) Σ_t ρ_t A_t with ρ_t = π(a_t|s_t) / μ(a_t|s_t): the outer (extrinsic) loss.

    Its gradient is -(1/T) Σ_t ρ_t A_t ∇ log π(a_t|s_t), the paper's Eq. 1b with the ratio; at
    π = μ it equals :func:`policy_gradient_loss`'s gradient (Eq. 1a).
    """
    _check_time_series("log_pi_t", log_pi_t)
    _check_time_series("behaviour_log_pi_t", behaviour_log_pi_t, log_pi_t.shape[0])
    _check_time_series("advantage_t", advantage_t, log_pi_t.shape[0])
    ratio_t = torch.exp(log_pi_t - behaviour_log_pi_t.detach())
    return -(ratio_t * advantage_t).mean()


# -- the differentiable inner update -----------------------------------------------------------


@dataclass(frozen=True)
class AdamState:
    """Adam's moments per parameter, and the number of steps taken."""

    step: int
    first_moment: dict[str, torch.Tensor]
    second_moment: dict[str, torch.Tensor]

    @staticmethod
    def zeros_like(params: Params) -> AdamState:
        return AdamState(
            0,
            {name: torch.zeros_like(p) for name, p in params.items()},
            {name: torch.zeros_like(p) for name, p in params.items()},
        )


def adam_update(
    params: Params,
    grads: Params,
    state: AdamState,
    learning_rate: float,
    betas: tuple[float, float] = (0.9, 0.999),
    eps: float = 1e-8,
) -> tuple[dict[str, torch.Tensor], AdamState, dict[str, torch.Tensor]]:
    """One Adam step, θ_new = θ - lr m̂ / (sqrt(v̂) + eps), as torch.optim.Adam computes it.

    Differentiable with respect to ``grads`` through the first moment m only: the second moment v
    (and so the per-parameter step size) is held constant, as LIRPG does with RMSProp. Returns the
    new parameters, the new state (detached) and the step's Jacobian diagonal
    D = ∂θ_new/∂g = -lr (1 - β1) / ((1 - β1^t) (sqrt(v̂) + eps)), exact under that convention.
    """
    beta1, beta2 = betas
    step = state.step + 1
    bias1, bias2 = 1 - beta1**step, 1 - beta2**step
    new_params, first, second, jacobian = {}, {}, {}, {}
    for name, param in params.items():
        grad = grads[name]
        if grad.shape != param.shape:
            raise ValueError(
                f"gradient of {name} has shape {list(grad.shape)}, not {list(param.shape)}"
            )
        m = beta1 * state.first_moment[name] + (1 - beta1) * grad
        v = (beta2 * state.second_moment[name] + (1 - beta2) * grad.detach() ** 2).detach()
        denominator = (v / bias2).sqrt() + eps
        new_params[name] = param - learning_rate * (m / bias1) / denominator
        first[name], second[name] = m.detach(), v
        jacobian[name] = -learning_rate * (1 - beta1) / bias1 / denominator
    return new_params, AdamState(step, first, second), jacobian


def sgd_update(
    params: Params, grads: Params, learning_rate: float
) -> tuple[dict[str, torch.Tensor], dict[str, torch.Tensor]]:
    """θ_new = θ - lr g, differentiable in ``grads``; returns it and its Jacobian D = -lr."""
    new_params = {name: p - learning_rate * grads[name] for name, p in params.items()}
    jacobian = {name: torch.full_like(p, -learning_rate) for name, p in params.items()}
    return new_params, jacobian


# -- the meta-gradient -------------------------------------------------------------------------


@dataclass(frozen=True)
class PracticeSamples:
    """The practice update's data: what the inner loss L^in was computed on."""

    obs: torch.Tensor  # [N, ...] observations s_t the policy saw
    actions: torch.Tensor  # [N] actions a_t
    r_t: torch.Tensor  # [N] practice rewards r^in_η, differentiable in η
    discount_t: torch.Tensor  # [N] as in discounted_returns
    continues_t: torch.Tensor  # [N]
    bootstrap_t: torch.Tensor  # [N] constants
    baseline_t: torch.Tensor  # [N] b_t, constants


@dataclass(frozen=True)
class MatchSamples:
    """Match data the updated policy θ'' is evaluated on by the outer loss L^ex."""

    obs: torch.Tensor  # [M, ...]
    actions: torch.Tensor  # [M]
    behaviour_log_pi_t: torch.Tensor  # [M] log μ(a_k|s_k) of the policy that played them
    advantage_t: torch.Tensor  # [M] G^ex_k - b_k, constants


def _outer_gradient(log_prob: LogProbFn, params_after: Params, match: MatchSamples) -> dict:
    after = {name: p.detach().requires_grad_(True) for name, p in params_after.items()}
    log_pi_t = log_prob(after, match.obs, match.actions, False)
    loss = importance_weighted_policy_gradient_loss(
        log_pi_t, match.behaviour_log_pi_t, match.advantage_t
    )
    grads = torch.autograd.grad(loss, list(after.values()), allow_unused=True)
    return {
        name: torch.zeros_like(p) if g is None else g
        for (name, p), g in zip(after.items(), grads, strict=True)
    }


@contextlib.contextmanager
def forward_mode() -> Iterator[None]:
    """torch's forward-mode AD level (``forward_ad.dual_level``), quietly."""
    with forward_ad.dual_level(), warnings.catch_warnings():
        # torch loads its forward-mode decompositions through torch.jit on first use and warns
        # that torch.jit is deprecated; nothing here uses torch.jit.
        warnings.filterwarnings("ignore", "`torch.jit.script` is deprecated", DeprecationWarning)
        yield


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
    without double-backward: one backward at θ'', one forward-mode JVP at θ'.

    Args:
        log_prob: ``log_prob(params, obs, actions, practice) -> [T]`` log π_params(a_t|s_t); the
            practice samples are evaluated with the practice flag, the match samples without.
        params_before, params_after: θ' and θ'' (the values the practice update produced).
        step_jacobian: D = ∂θ''/∂g per parameter (:func:`adam_update`'s third result).
        practice: the inner loss's samples.
        match: the outer loss's samples.
    """
    n = practice.actions.shape[0]
    _check_time_series("practice.r_t", practice.r_t, n)
    outer = _outer_gradient(log_prob, params_after, match)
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


def through_rewards(
    reward_weights_t: torch.Tensor, r_t: torch.Tensor, wrt: Sequence[torch.Tensor]
) -> tuple[torch.Tensor, ...]:
    """Σ_t W_t ∇_wrt r_t: the gradient with respect to the rewards carried back through their
    autograd graph (one backward)."""
    require_reward_graph(r_t)
    return grad_or_zeros((reward_weights_t.to(r_t.dtype) * r_t).sum(), wrt)


def require_reward_graph(r_t: torch.Tensor) -> None:
    """A gradient through the rewards needs their graph (zeros would be silently wrong)."""
    if not r_t.requires_grad:
        raise ValueError(
            "the practice rewards of this update carry no autograd graph (computed under "
            "no_grad, or not from parameters), so they do not depend on any parameters: "
            "update.meta_gradient needs that graph; update.reward_gradient(match) does not"
        )


def reference_meta_gradient(
    log_prob: LogProbFn,
    params_before: Params,
    inner_update: Callable[[Params, Params], Params],
    practice: PracticeSamples,
    match: MatchSamples,
    wrt: Sequence[torch.Tensor],
) -> tuple[torch.Tensor, ...]:
    """The same gradient by brute force, for tests and checks: the inner gradient is taken with
    ``create_graph=True``, ``inner_update(θ', g) -> θ''`` applied to it (e.g. :func:`adam_update`
    with its state bound), and the outer loss differentiated back through both (double-backward).
    """
    require_reward_graph(practice.r_t)
    g_in_t = discounted_returns(
        practice.r_t, practice.discount_t, practice.continues_t, practice.bootstrap_t
    )
    before = {name: p.detach().requires_grad_(True) for name, p in params_before.items()}
    inner = policy_gradient_loss(
        log_prob(before, practice.obs, practice.actions, True), g_in_t - practice.baseline_t
    )
    grads = torch.autograd.grad(inner, list(before.values()), create_graph=True)
    after = inner_update(before, dict(zip(before, grads, strict=True)))
    outer = importance_weighted_policy_gradient_loss(
        log_prob(after, match.obs, match.actions, False),
        match.behaviour_log_pi_t,
        match.advantage_t,
    )
    return grad_or_zeros(outer, wrt)


def grad_or_zeros(loss: torch.Tensor, wrt: Sequence[torch.Tensor]) -> tuple[torch.Tensor, ...]:
    """∇_wrt ``loss``, zeros for what it does not depend on."""
    # The graph is kept: a method may evaluate one practice update on several match rollouts.
    grads = torch.autograd.grad(loss, list(wrt), allow_unused=True, retain_graph=True)
    return tuple(torch.zeros_like(w) if g is None else g for w, g in zip(wrt, grads, strict=True))
