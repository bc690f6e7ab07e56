"""Networks that see an observation together with the practice/match flag.

The paper's corridor agent feeds each of its networks "the concatenation of its X position, a flag
indicating if it has the trash and a flag indicating if the agent is in practice or match"
(Appendix, Grid-world experiments): :class:`FlaggedMLP` appends the flag (0 in a match, 1 in
practice) to the observation itself, so a network can never be called without saying which
setting a sample comes from.

The Atari agents (Appendix, Atari experiments) embed the flag instead: "The practice/match flag is
represented as a one-hot vector, and this is used to produce an embedding of size 512. This vector
is then added to the activations produced by the penultimate fully-connected layer of the policy,
value and intrinsic reward networks." :class:`FlaggedTrunk` is that: a trunk (the paper's
:class:`ConvTrunk` for pixels, an :class:`MLPTrunk` for feature vectors) whose last activations get
the flag's embedding added. :class:`ActorCritic` puts a policy and a value head on one such trunk
(A2C shares it); :class:`FlaggedNetwork` puts one head on a trunk of the same shape (the practice
reward, a reward predictor). Weights are initialised as OpenAI baselines' A2C does: orthogonal,
gain sqrt(2) in the trunk, 0.01 on the policy head, 1 on value and other heads, biases 0.

These networks compute as pure functions of a parameter mapping, ``network.functional(params, obs,
practice)`` (names as in ``named_parameters()``; calling the module uses its own): that is what the
meta-gradient needs (the loss at θ'' and a forward-mode pass at θ'), without swapping parameters
into the module (torch.func.functional_call) on every call, which costs as much as the arithmetic
for a small MLP.

The meta-gradient also differentiates these networks by hand, from a forward pass that kept its
activations (``functional_saving``): ``tangent`` is forward mode along parameter tangents (the
actor-critic's ∂(logits, values)/∂θ · θ̇), ``vjp`` reverse mode to the parameters (the practice
reward's Σ_t w_t ∇_η r_η(s_t)). On the meta-gradient's 80 practice samples each torch op costs a
few microseconds, autograd's engine around a hundred per call, and a forward pass already made
need not be made again; the tests hold both to torch's autograd.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import gymnasium
import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

MATCH_FLAG, PRACTICE_FLAG = 0.0, 1.0


class FlaggedMLP(nn.Module):
    """An MLP on ``[observation, flag]``: hidden ReLU layers, then a linear output.

    Observations are first rescaled by the fixed buffers ``(obs - obs_centre) / obs_half_range``.

    Args:
        obs_size: length of a (flat) observation, without the flag.
        out_size: number of outputs (actions for a policy, 1 for a value or a reward).
        hidden_sizes: widths of the hidden layers; the paper's (64, 64).
        squash: "tanh" to bound the output in (-1, 1) (the practice reward), or None.
        obs_low, obs_high: the observation space's bounds, to rescale observations to [-1, 1].
    """

    def __init__(
        self,
        obs_size: int,
        out_size: int,
        hidden_sizes: Sequence[int] = (64, 64),
        squash: str | None = None,
        obs_low: Sequence[float] | np.ndarray | None = None,
        obs_high: Sequence[float] | np.ndarray | None = None,
    ) -> None:
        super().__init__()
        if squash not in (None, "tanh"):
            raise ValueError(f"squash={squash!r} is not allowed; choose None or 'tanh'")
        layers: list[nn.Module] = []
        width = obs_size + 1
        for hidden in hidden_sizes:
            layers += [nn.Linear(width, hidden), nn.ReLU()]
            width = hidden
        layers.append(nn.Linear(width, out_size))
        self.layers = nn.Sequential(*layers)
        self.obs_size = obs_size
        self.squash = squash
        # Observations are rescaled to [-1, 1] from their bounds when both are given (the
        # corridor's X runs 0..7); otherwise they pass through unchanged.
        if (obs_low is None) != (obs_high is None):
            raise ValueError("give both obs_low and obs_high, or neither")
        if obs_low is None or obs_high is None:
            low, high = -torch.ones(obs_size), torch.ones(obs_size)
        else:
            low = torch.as_tensor(np.asarray(obs_low, dtype=np.float32))
            high = torch.as_tensor(np.asarray(obs_high, dtype=np.float32))
        if low.shape != (obs_size,) or high.shape != (obs_size,) or not bool((high > low).all()):
            raise ValueError(f"obs bounds must be [{obs_size}] arrays with high > low")
        self.obs_centre: torch.Tensor
        self.obs_half_range: torch.Tensor
        self.register_buffer("obs_centre", (high + low) / 2)
        self.register_buffer("obs_half_range", (high - low) / 2)

    def forward(self, obs: torch.Tensor, practice: bool) -> torch.Tensor:
        """``obs`` [B, obs_size] -> [B, out_size]; ``practice`` sets the flag of the whole batch."""
        if obs.ndim != 2 or obs.shape[1] != self.obs_size:
            raise ValueError(f"obs must be [B, {self.obs_size}], got {list(obs.shape)}")
        flag = torch.full((obs.shape[0], 1), PRACTICE_FLAG if practice else MATCH_FLAG)
        scaled = (obs - self.obs_centre) / self.obs_half_range
        out = self.layers(torch.cat([scaled, flag.to(obs.dtype)], dim=1))
        return torch.tanh(out) if self.squash == "tanh" else out


class NumpyMLP:
    """A frozen numpy copy of a :class:`FlaggedMLP` for fast single-observation forwards."""

    def __init__(self, network: FlaggedMLP) -> None:
        linears = [layer for layer in network.layers if isinstance(layer, nn.Linear)]
        self.weights = [layer.weight.detach().double().numpy().T.copy() for layer in linears]
        self.biases = [layer.bias.detach().double().numpy().copy() for layer in linears]
        self.centre = network.obs_centre.double().numpy()
        self.half_range = network.obs_half_range.double().numpy()
        self.squash = network.squash

    def __call__(self, obs: np.ndarray, practice: bool) -> np.ndarray:
        flag = PRACTICE_FLAG if practice else MATCH_FLAG
        x = np.append((np.asarray(obs, dtype=np.float64) - self.centre) / self.half_range, flag)
        last = len(self.weights) - 1
        for i, (weight, bias) in enumerate(zip(self.weights, self.biases, strict=True)):
            x = x @ weight + bias
            if i < last:
                x = np.maximum(x, 0.0)
        return np.tanh(x) if self.squash == "tanh" else x


# -- the Atari agents' networks ----------------------------------------------------------------

Params = Mapping[str, torch.Tensor]


CONV_STRIDES = (("conv1", 4), ("conv2", 2), ("conv3", 1))
LayerT = TypeVar("LayerT", nn.Linear, nn.Conv2d)


def _orthogonal(layer: LayerT, gain: float) -> LayerT:
    nn.init.orthogonal_(layer.weight, gain)
    assert layer.bias is not None
    nn.init.zeros_(layer.bias)
    return layer


def _linear(params: Params, name: str, x: torch.Tensor) -> torch.Tensor:
    return F.linear(x, params[name + ".weight"], params[name + ".bias"])


# Differentiation by hand, from saved activations. Forward mode: each layer maps the tangent ẋ of
# its input to ẏ = ∂y/∂x ẋ + ∂y/∂θ θ̇ along the parameters' tangents θ̇ (``tangents``, named as
# ``params``; ẋ is None for the observation). Reverse mode: each maps ∂L/∂y to ∂L/∂x and ∂L/∂θ.
# A ReLU's derivative is read off its saved output (y > 0), as torch's own backward does.


def _relu_backward(grad: torch.Tensor, relu_output: torch.Tensor) -> torch.Tensor:
    """``grad`` where the ReLU was active, 0 elsewhere (one fused op)."""
    return torch.ops.aten.threshold_backward(grad, relu_output, 0)


def _linear_tangent(
    params: Params,
    tangents: Params,
    name: str,
    x: torch.Tensor,
    dx: torch.Tensor | None,
) -> torch.Tensor:
    dy = torch.addmm(tangents[name + ".bias"], x, tangents[name + ".weight"].T)
    return dy if dx is None else dy.addmm_(dx, params[name + ".weight"].T)


def _linear_vjp(
    params: Params, name: str, x: torch.Tensor, dy: torch.Tensor, grads: dict[str, torch.Tensor]
) -> torch.Tensor:
    """Adds ∂L/∂W and ∂L/∂b of ``y = x W^T + b`` to ``grads``; returns ∂L/∂x."""
    _linear_parameter_vjp(name, x, dy, grads)
    return dy @ params[name + ".weight"]


def _linear_parameter_vjp(
    name: str, x: torch.Tensor, dy: torch.Tensor, grads: dict[str, torch.Tensor]
) -> None:
    grads[name + ".weight"] = dy.T @ x
    grads[name + ".bias"] = dy.sum(0)


class ConvTrunk(nn.Module):
    """The paper's (and Mnih et al. 2015's) torso for stacked grey frames.

    uint8 frames [B, C, H, W] are scaled to [0, 1], then: conv 32 filters 8x8 stride 4, conv 64
    4x4 stride 2, conv 64 3x3 stride 1, a 512-unit fully-connected layer, ReLU after each. 84x84
    Pong frames give 64 x 7 x 7 features before the 512 layer, 42x75 PacMan frames 64 x 1 x 5.
    """

    def __init__(self, frame_shape: Sequence[int], width: int = 512) -> None:
        super().__init__()
        channels, height, width_px = (int(n) for n in frame_shape)
        self.frame_shape = (channels, height, width_px)
        self.conv1 = _orthogonal(nn.Conv2d(channels, 32, 8, stride=4), math.sqrt(2))
        self.conv2 = _orthogonal(nn.Conv2d(32, 64, 4, stride=2), math.sqrt(2))
        self.conv3 = _orthogonal(nn.Conv2d(64, 64, 3, stride=1), math.sqrt(2))
        with torch.no_grad():
            outputs = self._convolve(
                dict(self.named_parameters()), "", torch.zeros(1, *self.frame_shape)
            )
        self.fc = _orthogonal(nn.Linear(outputs[-1].flatten(1).shape[1], width), math.sqrt(2))
        self.width = width

    def _convolve(self, params: Params, prefix: str, x: torch.Tensor) -> list[torch.Tensor]:
        """Each conv layer's output (after its ReLU), in order."""
        outputs = []
        for name, stride in CONV_STRIDES:
            weight, bias = params[f"{prefix}{name}.weight"], params[f"{prefix}{name}.bias"]
            x = torch.relu(F.conv2d(x, weight, bias, stride=stride))
            outputs.append(x)
        return outputs

    def functional(self, params: Params, prefix: str, obs: torch.Tensor) -> torch.Tensor:
        return self.functional_saving(params, prefix, obs)[0]

    def functional_saving(
        self, params: Params, prefix: str, obs: torch.Tensor
    ) -> tuple[torch.Tensor, tuple[torch.Tensor, ...]]:
        """The features and what :meth:`tangent` and :meth:`vjp` need: the scaled frames, each
        conv layer's output and the fc layer's (all after their ReLU)."""
        if obs.shape[1:] != self.frame_shape:
            raise ValueError(
                f"frames must be [B, {', '.join(map(str, self.frame_shape))}], "
                f"got {list(obs.shape)}"
            )
        x = obs.to(params[prefix + "fc.weight"].dtype) / 255.0
        convolved = self._convolve(params, prefix, x)
        features = torch.relu(_linear(params, prefix + "fc", convolved[-1].flatten(1)))
        return features, (x, *convolved, features)

    def tangent(
        self, params: Params, tangents: Params, prefix: str, saved: tuple[torch.Tensor, ...]
    ) -> torch.Tensor:
        """The features' derivative along the parameters' ``tangents``."""
        dx: torch.Tensor | None = None
        for (name, stride), x, y in zip(CONV_STRIDES, saved[:-2], saved[1:-1], strict=True):
            dy = F.conv2d(
                x, tangents[f"{prefix}{name}.weight"], tangents[f"{prefix}{name}.bias"], stride
            )
            if dx is not None:
                dy = dy + F.conv2d(dx, params[f"{prefix}{name}.weight"], None, stride)
            dx = _relu_backward(dy, y)
        assert dx is not None
        flat, flat_dx = saved[-2].flatten(1), dx.flatten(1)
        return _relu_backward(
            _linear_tangent(params, tangents, prefix + "fc", flat, flat_dx), saved[-1]
        )

    def vjp(
        self,
        params: Params,
        prefix: str,
        saved: tuple[torch.Tensor, ...],
        d_features: torch.Tensor,
        grads: dict[str, torch.Tensor],
    ) -> None:
        """Adds ∂L/∂θ of every trunk parameter to ``grads``, from ∂L/∂features."""
        last_conv = saved[-2]
        dy = _relu_backward(d_features, saved[-1])
        dx = _linear_vjp(params, prefix + "fc", last_conv.flatten(1), dy, grads).view_as(last_conv)
        layers = list(zip(CONV_STRIDES, saved[:-2], saved[1:-1], strict=True))
        for i in reversed(range(len(layers))):
            (name, stride), x, y = layers[i]
            weight = params[f"{prefix}{name}.weight"]
            dy = _relu_backward(dx, y)
            grads[f"{prefix}{name}.weight"] = torch.nn.grad.conv2d_weight(
                x, weight.shape, dy, stride
            )
            grads[f"{prefix}{name}.bias"] = dy.sum((0, 2, 3))
            if i:  # the frames need no gradient
                dx = torch.nn.grad.conv2d_input(x.shape, weight, dy, stride)


class MLPTrunk(nn.Module):
    """Hidden ReLU layers on a flattened observation rescaled to [-1, 1] from its bounds.

    Bounds that are not finite leave the observation unscaled.
    """

    def __init__(self, space: gymnasium.spaces.Box, hidden_sizes: Sequence[int] = (64, 64)) -> None:
        super().__init__()
        if not hidden_sizes:
            raise ValueError("an MLP trunk needs at least one hidden layer")
        self.obs_shape = tuple(space.shape)
        size = int(np.prod(self.obs_shape))
        low = np.asarray(space.low, dtype=np.float64).reshape(-1)
        high = np.asarray(space.high, dtype=np.float64).reshape(-1)
        bounded = np.isfinite(low) & np.isfinite(high) & (high > low)
        centre = np.where(bounded, (high + low) / 2, 0.0)
        half_range = np.where(bounded, (high - low) / 2, 1.0)
        self.obs_centre: torch.Tensor
        self.obs_half_range: torch.Tensor
        self.register_buffer("obs_centre", torch.tensor(centre, dtype=torch.float32))
        self.register_buffer("obs_half_range", torch.tensor(half_range, dtype=torch.float32))
        self.layers = nn.ModuleList()
        width = size
        for hidden in hidden_sizes:
            self.layers.append(_orthogonal(nn.Linear(width, int(hidden)), math.sqrt(2)))
            width = int(hidden)
        self.width = width

    def functional(self, params: Params, prefix: str, obs: torch.Tensor) -> torch.Tensor:
        return self.functional_saving(params, prefix, obs)[0]

    def functional_saving(
        self, params: Params, prefix: str, obs: torch.Tensor
    ) -> tuple[torch.Tensor, tuple[torch.Tensor, ...]]:
        """The features and what :meth:`tangent` and :meth:`vjp` need: the scaled observation
        and each layer's output (after its ReLU)."""
        if obs.shape[1:] != self.obs_shape:
            raise ValueError(
                f"obs must be [B, {', '.join(map(str, self.obs_shape))}], got {list(obs.shape)}"
            )
        x = obs.reshape(obs.shape[0], -1).to(self.obs_centre.dtype)
        x = (x - self.obs_centre) / self.obs_half_range
        saved = [x]
        for i in range(len(self.layers)):
            x = torch.relu(_linear(params, f"{prefix}layers.{i}", x))
            saved.append(x)
        return x, tuple(saved)

    def tangent(
        self, params: Params, tangents: Params, prefix: str, saved: tuple[torch.Tensor, ...]
    ) -> torch.Tensor:
        """The features' derivative along the parameters' ``tangents``."""
        dx: torch.Tensor | None = None
        for i, (x, y) in enumerate(itertools.pairwise(saved)):
            dx = _relu_backward(_linear_tangent(params, tangents, f"{prefix}layers.{i}", x, dx), y)
        assert dx is not None
        return dx

    def vjp(
        self,
        params: Params,
        prefix: str,
        saved: tuple[torch.Tensor, ...],
        d_features: torch.Tensor,
        grads: dict[str, torch.Tensor],
    ) -> None:
        """Adds ∂L/∂θ of every trunk parameter to ``grads``, from ∂L/∂features."""
        dx = d_features
        for i in reversed(range(1, len(self.layers))):
            dy = _relu_backward(dx, saved[i + 1])
            dx = _linear_vjp(params, f"{prefix}layers.{i}", saved[i], dy, grads)
        # The observation needs no gradient.
        _linear_parameter_vjp(f"{prefix}layers.0", saved[0], _relu_backward(dx, saved[1]), grads)


def is_pixels(space: gymnasium.spaces.Space) -> bool:
    """Whether observations are stacked uint8 frames [C, H, W] (the conv trunk's input)."""
    return (
        isinstance(space, gymnasium.spaces.Box)
        and space.dtype == np.uint8
        and len(space.shape) == 3
    )


def make_trunk(space: gymnasium.spaces.Box, hidden_sizes: Sequence[int]) -> ConvTrunk | MLPTrunk:
    """The paper's conv trunk for frames (:func:`is_pixels`), an MLP trunk otherwise."""
    if is_pixels(space):
        return ConvTrunk(space.shape)
    return MLPTrunk(space, hidden_sizes)


class FlaggedTrunk(nn.Module):
    """A trunk whose last activations get an embedding of the one-hot practice/match flag added.

    ``trunk(obs) + embedding[flag]``, the embedding of the trunk's width; a linear map of a one-hot
    vector is one row of its matrix, which is what ``embedding`` holds (row 0 match, row 1
    practice), initialised like a trunk layer.
    """

    def __init__(self, trunk: ConvTrunk | MLPTrunk) -> None:
        super().__init__()
        self.trunk = trunk
        self.width = int(trunk.width)
        self.embedding = nn.Parameter(torch.empty(2, self.width))
        nn.init.orthogonal_(self.embedding, math.sqrt(2))

    def functional(
        self, params: Params, prefix: str, obs: torch.Tensor, practice: bool
    ) -> torch.Tensor:
        return self.functional_saving(params, prefix, obs, practice)[0]

    def functional_saving(
        self, params: Params, prefix: str, obs: torch.Tensor, practice: bool
    ) -> tuple[torch.Tensor, tuple[torch.Tensor, ...]]:
        features, saved = self.trunk.functional_saving(params, prefix + "trunk.", obs)
        return features + params[prefix + "embedding"][1 if practice else 0], saved

    def tangent(
        self,
        params: Params,
        tangents: Params,
        prefix: str,
        saved: tuple[torch.Tensor, ...],
        practice: bool,
    ) -> torch.Tensor:
        d_features = self.trunk.tangent(params, tangents, prefix + "trunk.", saved)
        return d_features.add_(tangents[prefix + "embedding"][1 if practice else 0])

    def vjp(
        self,
        params: Params,
        prefix: str,
        saved: tuple[torch.Tensor, ...],
        practice: bool,
        d_features: torch.Tensor,
        grads: dict[str, torch.Tensor],
    ) -> None:
        used = d_features.sum(0)  # the flag's row; the other row gets no gradient
        unused = torch.zeros_like(used)
        grads[prefix + "embedding"] = torch.stack((unused, used) if practice else (used, unused))
        self.trunk.vjp(params, prefix + "trunk.", saved, d_features, grads)


@dataclass(frozen=True)
class SavedPass:
    """A forward pass of a flagged network, kept so that it can be differentiated by hand."""

    practice: bool
    trunk: tuple[torch.Tensor, ...]  # the trunk's functional_saving
    features: torch.Tensor  # the flagged trunk's output, the heads' input
    outputs: tuple[torch.Tensor, ...]  # (logits, values) of an ActorCritic, (out,) otherwise

    def detached(self) -> SavedPass:
        """The same pass without its autograd graph (it may have been made with one)."""
        return SavedPass(
            self.practice,
            tuple(t.detach() for t in self.trunk),
            self.features.detach(),
            tuple(t.detach() for t in self.outputs),
        )


class _Functional(nn.Module):
    """A module computed by ``functional(params, obs, practice)``; calling it uses its own.

    Its own are read through attributes at each call, so that torch.func.functional_call, which
    swaps them, sees the module compute with the swapped ones.
    """

    def __init__(self) -> None:
        super().__init__()
        self._names: list[list[str]] | None = None

    def own_parameters(self) -> dict[str, torch.Tensor]:
        if self._names is None:
            self._names = [name.split(".") for name, _ in self.named_parameters()]
        own: Any = self
        return {".".join(path): functools.reduce(getattr, path, own) for path in self._names}


class ActorCritic(_Functional):
    """Policy logits and value from one flagged trunk (A2C's shared torso), two linear heads."""

    def __init__(self, space: gymnasium.spaces.Box, n_actions: int, hidden_sizes: Sequence[int]):
        super().__init__()
        self.body = FlaggedTrunk(make_trunk(space, hidden_sizes))
        self.policy_head = _orthogonal(nn.Linear(self.body.width, n_actions), 0.01)
        self.value_head = _orthogonal(nn.Linear(self.body.width, 1), 1.0)

    def functional(
        self, params: Params, obs: torch.Tensor, practice: bool
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """``obs`` [B, ...] -> (logits [B, n_actions], values [B]) at ``params``."""
        logits, values, _ = self.functional_saving(params, obs, practice)
        return logits, values

    def functional_saving(
        self, params: Params, obs: torch.Tensor, practice: bool
    ) -> tuple[torch.Tensor, torch.Tensor, SavedPass]:
        """:meth:`functional`, and the pass kept for :meth:`tangent`."""
        features, saved = self.body.functional_saving(params, "body.", obs, practice)
        logits = _linear(params, "policy_head", features)
        values = _linear(params, "value_head", features).squeeze(1)
        return logits, values, SavedPass(practice, saved, features, (logits, values))

    def tangent(
        self, params: Params, tangents: Params, saved: SavedPass
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """The derivatives of the saved pass's (logits, values) along the parameters'
        ``tangents`` (forward mode, written out; the tests hold it to torch's forward-mode AD)."""
        features = saved.features
        dx = self.body.tangent(params, tangents, "body.", saved.trunk, saved.practice)
        d_logits = _linear_tangent(params, tangents, "policy_head", features, dx)
        d_values = _linear_tangent(params, tangents, "value_head", features, dx)
        return d_logits, d_values.squeeze(1)

    def functional_jvp(
        self,
        params: Params,
        tangents: Params,
        obs: torch.Tensor,
        practice: bool,
        saved: SavedPass | None = None,
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """(logits, values) at ``params`` and their derivatives along ``tangents``; ``saved``,
        this network's pass on ``obs`` at ``params`` with this flag, spares the forward pass."""
        if saved is None:
            saved = self.functional_saving(params, obs, practice)[2].detached()
        elif saved.practice != practice or saved.features.shape[0] != obs.shape[0]:
            raise ValueError("the saved pass was made on other observations or another flag")
        logits, values = saved.outputs
        return (logits, values, *self.tangent(params, tangents, saved))

    def forward(self, obs: torch.Tensor, practice: bool) -> tuple[torch.Tensor, torch.Tensor]:
        return self.functional(self.own_parameters(), obs, practice)


class FlaggedNetwork(_Functional):
    """One linear head (tanh-squashed or not) on a flagged trunk shaped like the policy's."""

    def __init__(
        self,
        space: gymnasium.spaces.Box,
        out_size: int,
        hidden_sizes: Sequence[int],
        squash: str | None = None,
    ) -> None:
        super().__init__()
        if squash not in (None, "tanh"):
            raise ValueError(f"squash={squash!r} is not allowed; choose None or 'tanh'")
        self.body = FlaggedTrunk(make_trunk(space, hidden_sizes))
        self.head = _orthogonal(nn.Linear(self.body.width, out_size), 1.0)
        self.squash = squash

    def functional(self, params: Params, obs: torch.Tensor, practice: bool) -> torch.Tensor:
        """``obs`` [B, ...] -> [B, out_size] at ``params``."""
        return self.functional_saving(params, obs, practice)[0]

    def functional_saving(
        self, params: Params, obs: torch.Tensor, practice: bool
    ) -> tuple[torch.Tensor, SavedPass]:
        """:meth:`functional`, and the pass kept for :meth:`vjp`."""
        features, saved = self.body.functional_saving(params, "body.", obs, practice)
        out = _linear(params, "head", features)
        if self.squash == "tanh":
            out = torch.tanh(out)
        return out, SavedPass(practice, saved, features, (out,))

    def vjp(self, params: Params, saved: SavedPass, d_out: torch.Tensor) -> dict[str, torch.Tensor]:
        """Σ_b d_out[b] · ∂out[b]/∂θ for every parameter θ (named as ``params``), at the saved
        pass (made at ``params``, without a graph): reverse mode, written out."""
        (out,) = saved.outputs
        if d_out.shape != out.shape:
            raise ValueError(f"d_out must be {list(out.shape)}, got {list(d_out.shape)}")
        if self.squash == "tanh":
            d_out = torch.ops.aten.tanh_backward(d_out, out)
        grads: dict[str, torch.Tensor] = {}
        d_features = _linear_vjp(params, "head", saved.features, d_out, grads)
        self.body.vjp(params, "body.", saved.trunk, saved.practice, d_features, grads)
        return {name: grads[name] for name in params}

    def forward(self, obs: torch.Tensor, practice: bool) -> torch.Tensor:
        return self.functional(self.own_parameters(), obs, practice)


class NumpyActorCritic:
    """A numpy view of an :class:`ActorCritic` with an MLP trunk (float32), for acting.

    Logits and values of a batch without torch's per-call cost, which dominates the one small
    forward A2C makes per env step. The arrays share memory with the network's parameters, so
    the view follows updates made in place (``param.copy_``), as A2C makes them.
    """

    def __init__(self, network: ActorCritic) -> None:
        trunk = network.body.trunk
        if not isinstance(trunk, MLPTrunk):
            raise TypeError("only an MLP trunk has a numpy view")
        if any(p.dtype != torch.float32 for p in network.parameters()):
            raise TypeError("the numpy view reads float32 parameters")

        def view(layer: Any) -> tuple[np.ndarray, np.ndarray]:
            return layer.weight.detach().numpy().T, layer.bias.detach().numpy()

        self.layers = [view(layer) for layer in trunk.layers]
        self.centre = trunk.obs_centre.numpy()
        self.half_range = trunk.obs_half_range.numpy()
        self.embedding = network.body.embedding.detach().numpy()
        self.policy, self.value = view(network.policy_head), view(network.value_head)

    def __call__(self, obs: np.ndarray, practice: bool) -> tuple[np.ndarray, np.ndarray]:
        """``obs`` [B, ...] -> (logits [B, A], values [B]), float32."""
        x = (obs.reshape(len(obs), -1).astype(np.float32) - self.centre) / self.half_range
        for weight, bias in self.layers:
            x = np.maximum(x @ weight + bias, 0.0)
        x = x + self.embedding[1 if practice else 0]
        return x @ self.policy[0] + self.policy[1], (x @ self.value[0] + self.value[1])[:, 0]
