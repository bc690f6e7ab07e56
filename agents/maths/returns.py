"""Discounted returns of consecutive episode pieces, and their vector-Jacobian product.

``r_t``, ``discount_t``, ``continues_t`` and ``bootstrap_t`` are [T] over the steps of one or more
consecutive pieces: ``discount_t`` is γ, or 0 where the episode terminated at step t;
``continues_t`` is 1 where step t+1 belongs to the same piece (0 where a piece ends);
``bootstrap_t`` a value estimate of s_{t+1}, read where a piece was cut (continues 0,
discount > 0)::

    G_t = r_t + discount_t (continues_t G_{t+1} + (1 - continues_t) bootstrap_t)

With continues λ inside a piece (and bootstrap_t = V(s_{t+1}) at every step) the same recursion
gives the λ-returns of GAE (Schulman et al. 2016): G_t = r_t + γ (λ G_{t+1} + (1 - λ) V(s_{t+1})).
"""

from __future__ import annotations

import torch


def check_time_series(name: str, x: torch.Tensor, length: int | None = None) -> None:
    if x.ndim != 1:
        raise ValueError(f"{name} must be 1-D [T], got shape {list(x.shape)}")
    if length is not None and x.shape[0] != length:
        raise ValueError(f"{name} has {x.shape[0]} steps, expected {length}")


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
        carry = continues[t]
        # Binary continuations pick one term exactly (n-step returns stay bit for bit).
        if carry == 1.0:
            ahead = following
        elif carry == 0.0:
            ahead = bootstraps[t]
        else:
            ahead = carry * following + (1.0 - carry) * bootstraps[t]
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
    check_time_series("w_t", w_t)
    check_time_series("discount_t", discount_t, w_t.shape[0])
    check_time_series("continues_t", continues_t, w_t.shape[0])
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
    """Returns of consecutive pieces, the paper's G(s_t, a_t) = Σ_{i>=t} γ^{i-t} r_i per episode
    (the module docstring's recursion); ``bootstrap_t`` defaults to zeros and is a constant.

    Differentiable with respect to ``r_t`` (the backward is :func:`returns_vjp`).
    """
    check_time_series("r_t", r_t)
    length = r_t.shape[0]
    check_time_series("discount_t", discount_t, length)
    check_time_series("continues_t", continues_t, length)
    if length and continues_t[-1]:
        raise ValueError("continues_t[-1] must be 0: the last step has no successor in r_t")
    if bootstrap_t is None:
        bootstrap_t = torch.zeros_like(r_t)
    check_time_series("bootstrap_t", bootstrap_t, length)
    if not r_t.requires_grad:  # constants: the scan alone, without autograd's bookkeeping
        return _returns_scan(r_t, discount_t, continues_t, bootstrap_t)
    return _DiscountedReturns.apply(r_t, discount_t, continues_t, bootstrap_t)
