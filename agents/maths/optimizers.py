"""Optimiser steps written as functions, so that the meta-gradient can differentiate through them.

**Adam** (REINFORCE's steps; torch.optim.Adam's arithmetic) and **SGD** return the new parameters
and the step's Jacobian diagonal D = ∂θ_new/∂g.

**Clipped RMSProp** (A2C's; OpenAI baselines: ``tf.clip_by_global_norm``, then TensorFlow's
RMSProp), with settings m (the norm clipped to), α and ε::

    g = ∇_θ L,   c = m / max(‖g‖, m)                       (global-norm clip to m)
    v ← α v + (1 - α) (c g)²,   θ_new = θ - lr (c g) / sqrt(v + ε)

TensorFlow puts ε inside the square root and starts v at ones; torch.optim.RMSprop does neither,
and torch's ``clip_grad_norm_`` divides by ‖g‖ + 1e-6, which is why the step is written here: the
match updates take it in place (:func:`clipped_rmsprop_step_`), the practice updates as a
function kept for the meta-gradient (:func:`clipped_rmsprop_step`, an :class:`InnerStep`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import torch

from .autodiff import FlatBuffer, Params, flat

# -- Adam and SGD --------------------------------------------------------------------------------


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
    (and so the per-parameter step size) is held constant. Returns the new parameters, the new
    state (detached) and the step's Jacobian diagonal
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


# -- TensorFlow's RMSProp, after a global-norm clip ----------------------------------------------


@dataclass(frozen=True)
class RMSPropSettings:
    """The step's settings but its step size (which a learner anneals)."""

    alpha: float  # decay of the average of squared gradients
    eps: float  # inside the square root, as TensorFlow's
    max_grad_norm: float | None = None  # m, the global norm clipped to; None: no clipping


@dataclass(frozen=True)
class RMSPropState:
    """TensorFlow RMSProp's running average of squared gradients, per parameter."""

    square_average: dict[str, torch.Tensor]

    @staticmethod
    def initial(params: Params) -> RMSPropState:
        """Ones, as TensorFlow starts it (so the first steps are small)."""
        return RMSPropState({name: torch.ones_like(p) for name, p in params.items()})


def global_norm(tensors: list[torch.Tensor]) -> torch.Tensor:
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
    settings: RMSPropSettings,
) -> tuple[dict[str, torch.Tensor], RMSPropState, dict[str, torch.Tensor]]:
    """One TensorFlow RMSProp step (no clipping): v ← α v + (1 - α) g², θ_new = θ - lr g /
    sqrt(v + ε).

    Differentiable in ``grads`` through the numerator only (v is held constant). Returns the new
    parameters, the new state (detached) and the Jacobian diagonal D = ∂θ_new/∂g = -lr/sqrt(v + ε).
    """
    alpha, eps = settings.alpha, settings.eps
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


def _max_norm(settings: RMSPropSettings) -> float:
    if settings.max_grad_norm is None:
        raise ValueError("a clipped RMSProp step needs settings.max_grad_norm")
    return settings.max_grad_norm


def clipped_rmsprop_step_(
    params: list[torch.Tensor],
    grads: list[torch.Tensor],
    square_average: list[torch.Tensor],
    learning_rate: float,
    settings: RMSPropSettings,
) -> None:
    """The clipped step in place (parameters and state), for the updates nobody differentiates
    through: a handful of fused ops over every parameter."""
    scale = clip_scale(float(global_norm(grads)), _max_norm(settings))
    clipped = torch._foreach_mul(grads, scale)
    torch._foreach_mul_(square_average, settings.alpha)
    torch._foreach_addcmul_(square_average, clipped, clipped, value=1 - settings.alpha)
    denominators = torch._foreach_add(square_average, settings.eps)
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
    step_jacobian: dict[str, torch.Tensor]  # D = ∂θ''/∂(c g), diagonal, the second moment held
    # Where the η-gradient builds its tangent; a learner shares one between its steps.
    buffer: FlatBuffer | None = None
    # The new second moment v and the step's α and ε, for the Jacobian with v differentiated.
    square_average: dict[str, torch.Tensor] | None = None
    alpha: float = 0.0
    eps: float = 0.0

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
        return flat(self.grads, self.params_before)

    @functools.cached_property
    def flat_step_jacobian(self) -> torch.Tensor:
        return flat(self.step_jacobian, self.params_before)

    @functools.cached_property
    def flat_step_jacobian_moment(self) -> torch.Tensor:
        """∂θ''/∂(c g) with the second moment v = α v_0 + (1 - α) (c g)² differentiated too (as
        LIRPG's code does): D ⊙ (1 - (1 - α) (c g)² / (v + ε)), still diagonal."""
        if self.square_average is None:
            raise ValueError("this step kept no second moment to differentiate")
        clipped = self.flat_grads * self.clip_scale
        moment = flat(self.square_average, self.params_before)
        factor = 1 - (1 - self.alpha) * clipped.square() / (moment + self.eps)
        return self.flat_step_jacobian * factor

    @functools.cached_property
    def tangent_buffer(self) -> FlatBuffer:
        return self.buffer or FlatBuffer(self.params_before)


def clipped_rmsprop_step(
    params: Params,
    grads: Params,
    state: RMSPropState,
    learning_rate: float,
    settings: RMSPropSettings,
    buffer: FlatBuffer | None = None,
) -> tuple[InnerStep, RMSPropState]:
    """Clip ``grads`` to global norm ``settings.max_grad_norm``, then :func:`rmsprop_update`
    (detached); ``buffer`` (of ``params``' shapes) is where the η-gradient will build its
    tangent."""
    max_norm = _max_norm(settings)
    before = {name: p.detach().clone() for name, p in params.items()}  # params change in place
    raw = {name: g.detach() for name, g in grads.items()}
    norm = float(global_norm(list(raw.values())))
    scale = clip_scale(norm, max_norm)
    clipped = {name: g * scale for name, g in raw.items()}
    after, new_state, jacobian = rmsprop_update(before, clipped, state, learning_rate, settings)
    step = InnerStep(
        before,
        after,
        raw,
        norm,
        max_norm,
        jacobian,
        buffer,
        new_state.square_average,
        settings.alpha,
        settings.eps,
    )
    return step, new_state
