"""Networks on a flagged trunk: the actor-critic A2C learns, and one-head networks for methods.

:class:`ActorCritic` puts a policy and a value head on one :class:`~.trunks.FlaggedTrunk` (A2C
shares it); :class:`FlaggedNetwork` puts one head on a trunk of the same shape (the practice
reward, a reward predictor). Heads are initialised as OpenAI baselines' A2C does: orthogonal, gain
0.01 on the policy head, 1 on value and other heads, biases 0.

They compute as pure functions of a parameter mapping, ``network.functional(params, obs,
practice)`` (names as in ``named_parameters()``; calling the module uses its own): that is what
the meta-gradient needs (the loss at θ'' and a forward-mode pass at θ'), without swapping
parameters into the module (torch.func.functional_call) on every call, which costs as much as the
arithmetic for a small MLP. ``functional_saving`` keeps the pass for the hand-written derivatives:
``ActorCritic.tangent`` (forward mode along parameter tangents) and ``FlaggedNetwork.vjp``
(reverse mode to the parameters).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from .layers import Params, linear, linear_tangent, linear_vjp, orthogonal
from .trunks import GRID_PADDING, FlaggedTrunk, GridTrunk, MLPTrunk, make_trunk, window_cells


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
    """Policy logits and value from one flagged trunk (A2C's shared torso): linear heads for the
    policy and the value, and optionally one more for the values of practice."""

    def __init__(
        self,
        space: gymnasium.spaces.Box,
        n_actions: int,
        hidden_sizes: Sequence[int],
        grid_conv: Sequence[int] = (),
        grid_centre: int | None = None,
        grid_window: tuple[int, int] | None = None,
        practice_value_head: bool = False,
        grid_overview: tuple[int, int] | None = None,
    ):
        super().__init__()
        self.body = FlaggedTrunk(
            make_trunk(space, hidden_sizes, grid_conv, grid_centre, grid_window, grid_overview)
        )
        self.policy_head = orthogonal(nn.Linear(self.body.width, n_actions), 0.01)
        self.value_head = orthogonal(nn.Linear(self.body.width, 1), 1.0)
        # With a head of their own, practice values (returns of a dense practice reward) are not
        # fitted by the head that match values are read from; the trunk is still shared.
        self.practice_value_head = (
            orthogonal(nn.Linear(self.body.width, 1), 1.0) if practice_value_head else None
        )

    def value_head_name(self, practice: bool) -> str:
        """The head the values of a pass with this flag come from."""
        separate = practice and self.practice_value_head is not None
        return "practice_value_head" if separate else "value_head"

    def prepare(self, obs: torch.Tensor) -> torch.Tensor:
        """``obs`` as the trunk's first layer reads it (Trunk.prepare); every pass takes it."""
        return self.body.prepare(obs)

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
        logits = linear(params, "policy_head", features)
        values = linear(params, self.value_head_name(practice), features).squeeze(1)
        return logits, values, SavedPass(practice, saved, features, (logits, values))

    def tangent(
        self, params: Params, tangents: Params, saved: SavedPass
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """The derivatives of the saved pass's (logits, values) along the parameters'
        ``tangents`` (forward mode, written out; the tests hold it to torch's forward-mode AD)."""
        features = saved.features
        dx = self.body.tangent(params, tangents, "body.", saved.trunk, saved.practice)
        d_logits = linear_tangent(params, tangents, "policy_head", features, dx)
        head = self.value_head_name(saved.practice)
        d_values = linear_tangent(params, tangents, head, features, dx)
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
        grid_conv: Sequence[int] = (),
        grid_centre: int | None = None,
        grid_window: tuple[int, int] | None = None,
        grid_overview: tuple[int, int] | None = None,
    ) -> None:
        super().__init__()
        if squash not in (None, "tanh"):
            raise ValueError(f"squash={squash!r} is not allowed; choose None or 'tanh'")
        self.body = FlaggedTrunk(
            make_trunk(space, hidden_sizes, grid_conv, grid_centre, grid_window, grid_overview)
        )
        self.head = orthogonal(nn.Linear(self.body.width, out_size), 1.0)
        self.squash = squash

    def functional(self, params: Params, obs: torch.Tensor, practice: bool) -> torch.Tensor:
        """``obs`` [B, ...] -> [B, out_size] at ``params``."""
        return self.functional_saving(params, obs, practice)[0]

    def functional_saving(
        self, params: Params, obs: torch.Tensor, practice: bool
    ) -> tuple[torch.Tensor, SavedPass]:
        """:meth:`functional`, and the pass kept for :meth:`vjp`."""
        features, saved = self.body.functional_saving(params, "body.", obs, practice)
        out = linear(params, "head", features)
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
        d_features = linear_vjp(params, "head", saved.features, d_out, grads)
        self.body.vjp(params, "body.", saved.trunk, saved.practice, d_features, grads)
        return {name: grads[name] for name in params}

    def forward(self, obs: torch.Tensor, practice: bool) -> torch.Tensor:
        return self.functional(self.own_parameters(), obs, practice)


def _acting_trunk(network: ActorCritic, kind: type, view: str) -> Any:
    """``network``'s trunk, if it is of ``kind`` and every parameter is float32."""
    trunk = network.body.trunk
    if not isinstance(trunk, kind):
        raise TypeError(f"only {'an MLP' if kind is MLPTrunk else 'a grid'} trunk has {view}")
    if any(p.dtype != torch.float32 for p in network.parameters()):
        raise TypeError(f"{view} reads float32 parameters")
    return trunk


def _heads(network: ActorCritic, view: Any) -> tuple[Any, Any, Any]:
    """The policy, value and practice-value heads through ``view`` (the value head where there
    is no practice head of its own)."""
    value = view(network.value_head)
    practice = network.practice_value_head
    return view(network.policy_head), value, value if practice is None else view(practice)


class NumpyActorCritic:
    """A numpy view of an :class:`ActorCritic` with an MLP trunk (float32), for acting.

    Logits and values of a batch without torch's per-call cost, which dominates the one small
    forward A2C makes per env step. The arrays share memory with the network's parameters, so
    the view follows updates made in place (``param.copy_``), as A2C makes them.
    """

    def __init__(self, network: ActorCritic) -> None:
        trunk = _acting_trunk(network, MLPTrunk, "a numpy view")

        def view(layer: Any) -> tuple[np.ndarray, np.ndarray]:
            return layer.weight.detach().numpy().T, layer.bias.detach().numpy()

        self.layers = [view(layer) for layer in trunk.layers]
        self.centre = trunk.obs_centre.numpy()
        self.half_range = trunk.obs_half_range.numpy()
        self.embedding = network.body.embedding.detach().numpy()
        self.policy, self.value, self.practice_value = _heads(network, view)

    def __call__(self, obs: np.ndarray, practice: bool) -> tuple[np.ndarray, np.ndarray]:
        """``obs`` [B, ...] -> (logits [B, A], values [B]), float32."""
        *_, logits, values = self.activations(self.scaled(obs), practice)
        return logits, values

    def scaled(self, obs: np.ndarray) -> np.ndarray:
        """``obs`` [B, ...] as the first layer reads it: flat, float32, centred and scaled."""
        flat = obs.reshape(len(obs), -1).astype(np.float32, copy=False)
        return (flat - self.centre) / self.half_range

    def activations(self, x: np.ndarray, practice: bool) -> list[np.ndarray]:
        """[``x`` (scaled), each layer's output after its ReLU, the flagged features, logits,
        values]: the whole forward pass, kept for a backward one (agents/numpy_updates.py)."""
        outputs = [x]
        for weight, bias in self.layers:
            x = np.maximum(x @ weight + bias, 0.0)
            outputs.append(x)
        features = x + self.embedding[1 if practice else 0]
        weight, bias = self.practice_value if practice else self.value
        logits = features @ self.policy[0] + self.policy[1]
        return [*outputs, features, logits, (features @ weight + bias)[:, 0]]


class GridActing:
    """A lean acting view of an :class:`ActorCritic` with a grid trunk: (logits, values) of a
    batch from numpy observations, the same numbers as :meth:`ActorCritic.functional` bit for
    bit, at a fraction of its per-call cost (A2C acts once per env step, on 2 observations).

    The centring is a gather, exact in numpy; the convolutions and layers are the same torch ops
    on detached views of θ, which share memory with the parameters (so the view follows updates
    made in place) and record no graph.
    """

    def __init__(self, network: ActorCritic) -> None:
        trunk = _acting_trunk(network, GridTrunk, "this acting view")

        def view(layer: Any) -> tuple[torch.Tensor, torch.Tensor]:
            return layer.weight.detach(), layer.bias.detach()

        self.convs = [view(conv) for conv in trunk.convs]
        self.layers = [view(layer) for layer in trunk.layers]
        self.embedding = network.body.embedding.detach()
        self.policy, self.value, self.practice_value = _heads(network, view)
        self.obs_shape = trunk.obs_shape
        self.centre, self.centred = trunk.centre, trunk.prepared_shape != trunk.obs_shape
        # An overview's block averages are torch's pooling, so the view calls the trunk's own
        # preparation for them (the same ops, the same bits).
        self.prepare = trunk.prepare if trunk.overview is not None else None
        if self.centred and self.prepare is None:
            assert trunk.centre is not None
            _, height, width = trunk.obs_shape
            rows, columns = trunk.prepared_shape[1] // 2, trunk.prepared_shape[2] // 2
            cells, on_grid = window_cells(height, width, rows, columns, torch.device("cpu"))
            self.cells, self.on_grid = cells.numpy(), on_grid.numpy()
        self.prepared_grid = trunk.prepared_shape[1:]

    def __call__(self, obs: np.ndarray, practice: bool) -> tuple[torch.Tensor, torch.Tensor]:
        """``obs`` [B, C, H, W] float32 -> (logits [B, A], values [B])."""
        if obs.shape[1:] != self.obs_shape or obs.dtype != np.float32:
            raise ValueError(
                f"obs must be float32 [B, {', '.join(map(str, self.obs_shape))}], got "
                f"{obs.dtype} {list(obs.shape)}"
            )
        batch, depth = obs.shape[:2]
        if self.prepare is not None:
            obs = self.prepare(torch.from_numpy(obs)).numpy()
        elif self.centred:
            flat = obs.reshape(batch, depth, -1)
            where = flat[:, self.centre].argmax(1)  # the first hottest cell, as torch's argmax
            picked = np.take_along_axis(flat, self.cells[where][:, None, :], 2)
            obs = np.where(self.on_grid[where][:, None, :], picked, np.float32(0.0))
            obs = obs.reshape(batch, depth, *self.prepared_grid)
        x = torch.from_numpy(obs)
        for weight, bias in self.convs:
            x = torch.relu(F.conv2d(x, weight, bias, padding=GRID_PADDING))
        x = x.flatten(1)
        for weight, bias in self.layers:
            x = torch.relu(F.linear(x, weight, bias))
        x = x + self.embedding[1 if practice else 0]
        weight, bias = self.practice_value if practice else self.value
        return F.linear(x, *self.policy), F.linear(x, weight, bias).squeeze(1)
