"""What both meta-gradients share: gradients at given parameters, forward mode, the rewards' graph.

``Params`` maps parameter names (as ``named_parameters()`` gives them) to tensors; the networks
compute as pure functions of such a mapping, so a loss can be evaluated at θ'' or θ' without
touching the module's own parameters.
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any

import torch
from torch.autograd import forward_ad

Params = Mapping[str, torch.Tensor]


def gradient_at(
    params: Params, loss_of: Callable[[Params], Any]
) -> tuple[dict[str, torch.Tensor], Any]:
    """∇ of ``loss_of(params)`` with respect to every parameter (zeros for those it does not
    use), and the loss itself; ``loss_of`` returns a scalar tensor, or an object holding it as
    ``.total`` (:class:`~.losses.A2CLoss`)."""
    leaves = {name: p.detach().requires_grad_(True) for name, p in params.items()}
    loss = loss_of(leaves)
    scalar = loss if isinstance(loss, torch.Tensor) else loss.total
    grads = torch.autograd.grad(scalar, list(leaves.values()), allow_unused=True)
    return {
        name: torch.zeros_like(p) if g is None else g
        for (name, p), g in zip(leaves.items(), grads, strict=True)
    }, loss


@contextlib.contextmanager
def forward_mode() -> Iterator[None]:
    """torch's forward-mode AD level (``forward_ad.dual_level``), quietly."""
    with forward_ad.dual_level(), warnings.catch_warnings():
        # torch loads its forward-mode decompositions through torch.jit on first use and warns
        # that torch.jit is deprecated; nothing here uses torch.jit.
        warnings.filterwarnings("ignore", "`torch.jit.script` is deprecated", DeprecationWarning)
        yield


def grad_or_zeros(
    loss: torch.Tensor, wrt: Sequence[torch.Tensor], keep_graph: bool = True
) -> tuple[torch.Tensor, ...]:
    """∇_wrt ``loss``, zeros for what it does not depend on. The graph is kept by default: a
    method may evaluate one practice update on several match rollouts."""
    grads = torch.autograd.grad(loss, list(wrt), allow_unused=True, retain_graph=keep_graph)
    return tuple(torch.zeros_like(w) if g is None else g for w, g in zip(wrt, grads, strict=True))


def require_reward_graph(r_t: torch.Tensor) -> None:
    """A gradient through the rewards needs their graph (zeros would be silently wrong)."""
    if not r_t.requires_grad:
        raise ValueError(
            "the practice rewards of this update carry no autograd graph (computed under "
            "no_grad, or not from parameters), so they do not depend on any parameters: "
            "update.meta_gradient needs that graph; update.reward_gradient(match) does not"
        )


def through_rewards(
    reward_weights_t: torch.Tensor, r_t: torch.Tensor, wrt: Sequence[torch.Tensor]
) -> tuple[torch.Tensor, ...]:
    """Σ_t W_t ∇_wrt r_t: the gradient with respect to the rewards carried back through their
    autograd graph (one backward)."""
    require_reward_graph(r_t)
    return grad_or_zeros((reward_weights_t.to(r_t.dtype) * r_t).sum(), wrt)


def flat(tensors: Params, order: Params) -> torch.Tensor:
    """``tensors`` as one vector, in ``order``'s order of names."""
    return torch.cat([tensors[name].reshape(-1) for name in order])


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
