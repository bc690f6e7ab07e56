"""The corridor agent's networks: an MLP on the observation with the practice/match flag appended.

The paper's corridor agent feeds each of its networks "the concatenation of its X position, a flag
indicating if it has the trash and a flag indicating if the agent is in practice or match"
(Appendix, Grid-world experiments): :class:`FlaggedMLP` appends the flag (0 in a match, 1 in
practice) to the observation itself, so a network can never be called without saying which
setting a sample comes from. :class:`NumpyMLP` is a numpy copy of one for acting.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from torch import nn

from .layers import MATCH_FLAG, PRACTICE_FLAG, observation_scaling


class FlaggedMLP(nn.Module):
    """An MLP on ``[observation, flag]``: hidden ReLU layers, then a linear output.

    Observations are first rescaled by the fixed buffers ``(obs - obs_centre) / obs_half_range``.

    Args:
        obs_size: length of a (flat) observation, without the flag.
        out_size: number of outputs (actions for a policy, 1 for a value or a reward).
        hidden_sizes: widths of the hidden layers; the paper's (64, 64).
        squash: "tanh" to bound the output in (-1, 1) (the practice reward), or None.
        obs_low, obs_high: the observation space's bounds, to rescale observations to [-1, 1]
            (layers.observation_scaling); neither: unscaled.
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
        if (obs_low is None) != (obs_high is None):
            raise ValueError("give both obs_low and obs_high, or neither")
        layers: list[nn.Module] = []
        width = obs_size + 1
        for hidden in hidden_sizes:
            layers += [nn.Linear(width, hidden), nn.ReLU()]
            width = hidden
        layers.append(nn.Linear(width, out_size))
        self.layers = nn.Sequential(*layers)
        self.obs_size = obs_size
        self.squash = squash
        centre, half_range = observation_scaling(
            None if obs_low is None else np.asarray(obs_low),
            None if obs_high is None else np.asarray(obs_high),
            obs_size,
        )
        self.obs_centre: torch.Tensor
        self.obs_half_range: torch.Tensor
        self.register_buffer("obs_centre", centre)
        self.register_buffer("obs_half_range", half_range)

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
