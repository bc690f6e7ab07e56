"""What every network is made of: the flag values, observation scaling, initialisation, a linear
layer as a function of a parameter mapping, and each layer's derivatives written out.

Differentiation by hand, from saved activations. Forward mode: a layer maps the tangent ẋ of its
input to ẏ = ∂y/∂x ẋ + ∂y/∂θ θ̇ along the parameters' tangents θ̇ (``tangents``, named as
``params``; ẋ is None for the observation). Reverse mode: it maps ∂L/∂y to ∂L/∂x and ∂L/∂θ. A
ReLU's derivative is read off its saved output (y > 0), as torch's own backward does. On the
meta-gradient's 80 practice samples each torch op costs a few microseconds and autograd's engine
around a hundred per call, which is why these are written out; the tests hold them to autograd.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TypeVar

import numpy as np
import torch
import torch.nn.functional as F
import torch.nn.grad  # torch.nn loads it only through torch.nn.functional's own import
from torch import nn

Params = Mapping[str, torch.Tensor]
MATCH_FLAG, PRACTICE_FLAG = 0.0, 1.0  # the flag a network sees: 0 in a match, 1 in practice
LayerT = TypeVar("LayerT", nn.Linear, nn.Conv2d)


def observation_scaling(
    low: np.ndarray | None, high: np.ndarray | None, size: int
) -> tuple[torch.Tensor, torch.Tensor]:
    """(centre, half range) [size] float32 so that (obs - centre) / half_range maps each bounded
    entry of an observation space to [-1, 1]; entries without finite bounds (high > low), or all
    of them when no bounds are given, pass unchanged."""
    if low is None or high is None:
        return torch.zeros(size), torch.ones(size)
    low = np.asarray(low, dtype=np.float64).reshape(-1)
    high = np.asarray(high, dtype=np.float64).reshape(-1)
    if low.shape != (size,) or high.shape != (size,):
        raise ValueError(
            f"observation bounds must hold {size} entries, got {low.size}, {high.size}"
        )
    bounded = np.isfinite(low) & np.isfinite(high) & (high > low)
    centre = np.where(bounded, (high + low) / 2, 0.0)
    half_range = np.where(bounded, (high - low) / 2, 1.0)
    return torch.tensor(centre, dtype=torch.float32), torch.tensor(half_range, dtype=torch.float32)


def orthogonal(layer: LayerT, gain: float) -> LayerT:
    """OpenAI baselines' initialisation: orthogonal weights with ``gain``, zero biases."""
    nn.init.orthogonal_(layer.weight, gain)
    assert layer.bias is not None
    nn.init.zeros_(layer.bias)
    return layer


def linear(params: Params, name: str, x: torch.Tensor) -> torch.Tensor:
    return F.linear(x, params[name + ".weight"], params[name + ".bias"])


def relu_backward(grad: torch.Tensor, relu_output: torch.Tensor) -> torch.Tensor:
    """``grad`` where the ReLU was active, 0 elsewhere (one fused op)."""
    return torch.ops.aten.threshold_backward(grad, relu_output, 0)


def linear_tangent(
    params: Params,
    tangents: Params,
    name: str,
    x: torch.Tensor,
    dx: torch.Tensor | None,
) -> torch.Tensor:
    dy = torch.addmm(tangents[name + ".bias"], x, tangents[name + ".weight"].T)
    return dy if dx is None else dy.addmm_(dx, params[name + ".weight"].T)


def linear_vjp(
    params: Params, name: str, x: torch.Tensor, dy: torch.Tensor, grads: dict[str, torch.Tensor]
) -> torch.Tensor:
    """Adds ∂L/∂W and ∂L/∂b of ``y = x W^T + b`` to ``grads``; returns ∂L/∂x."""
    linear_parameter_vjp(name, x, dy, grads)
    return dy @ params[name + ".weight"]


def conv_tangent(
    params: Params,
    tangents: Params,
    name: str,
    x: torch.Tensor,
    dx: torch.Tensor | None,
    stride: int,
    padding: int = 0,
) -> torch.Tensor:
    """ẏ of ``y = conv2d(x, W, b)``: the conv of x with the tangents of W and b, plus the conv of
    ẋ with W (ẋ None for the observation)."""
    dy = F.conv2d(x, tangents[name + ".weight"], tangents[name + ".bias"], stride, padding)
    if dx is not None:
        dy = dy + F.conv2d(dx, params[name + ".weight"], None, stride, padding)
    return dy


def conv_vjp(
    params: Params,
    name: str,
    x: torch.Tensor,
    dy: torch.Tensor,
    grads: dict[str, torch.Tensor],
    stride: int,
    padding: int = 0,
    input_gradient: bool = True,
) -> torch.Tensor | None:
    """Adds ∂L/∂W and ∂L/∂b of ``y = conv2d(x, W, b)`` to ``grads``; returns ∂L/∂x (None when
    ``input_gradient`` is False: the observation needs none)."""
    weight = params[name + ".weight"]
    grads[name + ".weight"] = torch.nn.grad.conv2d_weight(x, weight.shape, dy, stride, padding)
    grads[name + ".bias"] = dy.sum((0, 2, 3))
    if not input_gradient:
        return None
    return torch.nn.grad.conv2d_input(x.shape, weight, dy, stride, padding)


def linear_parameter_vjp(
    name: str, x: torch.Tensor, dy: torch.Tensor, grads: dict[str, torch.Tensor]
) -> None:
    grads[name + ".weight"] = dy.T @ x
    grads[name + ".bias"] = dy.sum(0)
