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
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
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


# Forward mode by hand: each layer maps (x, ẋ) to (y, ẏ), the tangent ẏ = ∂y/∂x ẋ + ∂y/∂θ θ̇ along
# the tangents θ̇ of the parameters (``tangents``, named as ``params``); ẋ is None for an input.


def _linear_jvp(
    params: Params, tangents: Params, name: str, x: torch.Tensor, dx: torch.Tensor | None
) -> tuple[torch.Tensor, torch.Tensor]:
    weight = params[name + ".weight"]
    dy = F.linear(x, tangents[name + ".weight"], tangents[name + ".bias"])
    if dx is not None:
        dy = dy + F.linear(dx, weight)
    return F.linear(x, weight, params[name + ".bias"]), dy


def _relu_jvp(y: torch.Tensor, dy: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    active = y > 0
    return y * active, dy * active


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
            flat = self._convolve(
                dict(self.named_parameters()), "", torch.zeros(1, *self.frame_shape)
            )
        self.fc = _orthogonal(nn.Linear(flat.shape[1], width), math.sqrt(2))
        self.width = width

    def _convolve(self, params: Params, prefix: str, x: torch.Tensor) -> torch.Tensor:
        for name, stride in CONV_STRIDES:
            weight, bias = params[f"{prefix}{name}.weight"], params[f"{prefix}{name}.bias"]
            x = torch.relu(F.conv2d(x, weight, bias, stride=stride))
        return x.flatten(1)

    def functional(self, params: Params, prefix: str, obs: torch.Tensor) -> torch.Tensor:
        if obs.shape[1:] != self.frame_shape:
            raise ValueError(
                f"frames must be [B, {', '.join(map(str, self.frame_shape))}], "
                f"got {list(obs.shape)}"
            )
        x = obs.to(params[prefix + "fc.weight"].dtype) / 255.0
        return torch.relu(_linear(params, prefix + "fc", self._convolve(params, prefix, x)))

    def functional_jvp(
        self, params: Params, tangents: Params, prefix: str, obs: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        x = obs.to(params[prefix + "fc.weight"].dtype) / 255.0
        dx: torch.Tensor | None = None
        for name, stride in CONV_STRIDES:
            weight, bias = params[f"{prefix}{name}.weight"], params[f"{prefix}{name}.bias"]
            dy = F.conv2d(
                x, tangents[f"{prefix}{name}.weight"], tangents[f"{prefix}{name}.bias"], stride
            )
            if dx is not None:
                dy = dy + F.conv2d(dx, weight, None, stride)
            x, dx = _relu_jvp(F.conv2d(x, weight, bias, stride), dy)
        assert dx is not None
        y, dy = _linear_jvp(params, tangents, prefix + "fc", x.flatten(1), dx.flatten(1))
        return _relu_jvp(y, dy)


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
        if obs.shape[1:] != self.obs_shape:
            raise ValueError(
                f"obs must be [B, {', '.join(map(str, self.obs_shape))}], got {list(obs.shape)}"
            )
        x = obs.reshape(obs.shape[0], -1).to(self.obs_centre.dtype)
        x = (x - self.obs_centre) / self.obs_half_range
        for i in range(len(self.layers)):
            x = torch.relu(_linear(params, f"{prefix}layers.{i}", x))
        return x

    def functional_jvp(
        self, params: Params, tangents: Params, prefix: str, obs: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        x = obs.reshape(obs.shape[0], -1).to(self.obs_centre.dtype)
        x = (x - self.obs_centre) / self.obs_half_range
        dx: torch.Tensor | None = None
        for i in range(len(self.layers)):
            x, dx = _relu_jvp(*_linear_jvp(params, tangents, f"{prefix}layers.{i}", x, dx))
        assert dx is not None
        return x, dx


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
        features = self.trunk.functional(params, prefix + "trunk.", obs)
        return features + params[prefix + "embedding"][1 if practice else 0]

    def functional_jvp(
        self, params: Params, tangents: Params, prefix: str, obs: torch.Tensor, practice: bool
    ) -> tuple[torch.Tensor, torch.Tensor]:
        features, d_features = self.trunk.functional_jvp(params, tangents, prefix + "trunk.", obs)
        row = 1 if practice else 0
        return (
            features + params[prefix + "embedding"][row],
            d_features + tangents[prefix + "embedding"][row],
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
        features = self.body.functional(params, "body.", obs, practice)
        return (
            _linear(params, "policy_head", features),
            _linear(params, "value_head", features).squeeze(1),
        )

    def functional_jvp(
        self, params: Params, tangents: Params, obs: torch.Tensor, practice: bool
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """(logits, values) at ``params`` and their directional derivatives along ``tangents``
        (a forward-mode JVP written out; the tests hold it to torch's forward-mode AD)."""
        x, dx = self.body.functional_jvp(params, tangents, "body.", obs, practice)
        logits, d_logits = _linear_jvp(params, tangents, "policy_head", x, dx)
        values, d_values = _linear_jvp(params, tangents, "value_head", x, dx)
        return logits, values.squeeze(1), d_logits, d_values.squeeze(1)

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
        out = _linear(params, "head", self.body.functional(params, "body.", obs, practice))
        return torch.tanh(out) if self.squash == "tanh" else out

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
