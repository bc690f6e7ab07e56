"""The Atari agents' trunks: the paper's conv torso for frames, an MLP for feature vectors, and
the flag's embedding added to their last activations.

The Atari agents (the paper's Appendix, Atari experiments) embed the practice/match flag: "The
practice/match flag is represented as a one-hot vector, and this is used to produce an embedding
of size 512. This vector is then added to the activations produced by the penultimate
fully-connected layer of the policy, value and intrinsic reward networks." :class:`FlaggedTrunk`
is that, on any :class:`Trunk`. Weights are initialised as OpenAI baselines' A2C does: orthogonal,
gain sqrt(2).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Protocol

import gymnasium
import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from .layers import (
    Params,
    conv_tangent,
    conv_vjp,
    linear,
    linear_parameter_vjp,
    linear_tangent,
    linear_vjp,
    observation_scaling,
    orthogonal,
    relu_backward,
)

CONV_STRIDES = (("conv1", 4), ("conv2", 2), ("conv3", 1))
GRID_PADDING = 1  # a 3x3 filter with padding 1 keeps a grid's rows and columns


class Trunk(Protocol):
    """A torso computed as a function of a parameter mapping, differentiable by hand.

    ``functional_saving`` returns the features [B, width] and the activations that ``tangent``
    (forward mode along parameter tangents) and ``vjp`` (reverse mode to the parameters, added to
    ``grads``) read; parameter names carry ``prefix``.
    """

    width: int

    def prepare(self, obs: torch.Tensor) -> torch.Tensor:
        """``obs`` as the first layer reads it, for samples read many times; ``functional_saving``
        takes it in place of ``obs`` (the same result)."""
        ...

    def functional_saving(
        self, params: Params, prefix: str, obs: torch.Tensor
    ) -> tuple[torch.Tensor, tuple[torch.Tensor, ...]]: ...

    def tangent(
        self, params: Params, tangents: Params, prefix: str, saved: tuple[torch.Tensor, ...]
    ) -> torch.Tensor: ...

    def vjp(
        self,
        params: Params,
        prefix: str,
        saved: tuple[torch.Tensor, ...],
        d_features: torch.Tensor,
        grads: dict[str, torch.Tensor],
    ) -> None: ...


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
        self.conv1 = orthogonal(nn.Conv2d(channels, 32, 8, stride=4), math.sqrt(2))
        self.conv2 = orthogonal(nn.Conv2d(32, 64, 4, stride=2), math.sqrt(2))
        self.conv3 = orthogonal(nn.Conv2d(64, 64, 3, stride=1), math.sqrt(2))
        with torch.no_grad():
            outputs = self._convolve(
                dict(self.named_parameters()), "", torch.zeros(1, *self.frame_shape)
            )
        self.fc = orthogonal(nn.Linear(outputs[-1].flatten(1).shape[1], width), math.sqrt(2))
        self.width = width

    def _convolve(self, params: Params, prefix: str, x: torch.Tensor) -> list[torch.Tensor]:
        """Each conv layer's output (after its ReLU), in order."""
        outputs = []
        for name, stride in CONV_STRIDES:
            weight, bias = params[f"{prefix}{name}.weight"], params[f"{prefix}{name}.bias"]
            x = torch.relu(F.conv2d(x, weight, bias, stride=stride))
            outputs.append(x)
        return outputs

    def prepare(self, obs: torch.Tensor) -> torch.Tensor:
        return obs  # frames stay uint8 until they are read: a quarter of float32's memory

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
        features = torch.relu(linear(params, prefix + "fc", convolved[-1].flatten(1)))
        return features, (x, *convolved, features)

    def tangent(
        self, params: Params, tangents: Params, prefix: str, saved: tuple[torch.Tensor, ...]
    ) -> torch.Tensor:
        """The features' derivative along the parameters' ``tangents``."""
        dx: torch.Tensor | None = None
        for (name, stride), x, y in zip(CONV_STRIDES, saved[:-2], saved[1:-1], strict=True):
            dx = relu_backward(conv_tangent(params, tangents, prefix + name, x, dx, stride), y)
        assert dx is not None
        flat, flat_dx = saved[-2].flatten(1), dx.flatten(1)
        return relu_backward(
            linear_tangent(params, tangents, prefix + "fc", flat, flat_dx), saved[-1]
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
        dy = relu_backward(d_features, saved[-1])
        dx = linear_vjp(params, prefix + "fc", last_conv.flatten(1), dy, grads).view_as(last_conv)
        layers = list(zip(CONV_STRIDES, saved[:-2], saved[1:-1], strict=True))
        for i in reversed(range(len(layers))):
            (name, stride), x, y = layers[i]
            # The frames need no gradient.
            d_input = conv_vjp(
                params, prefix + name, x, relu_backward(dx, y), grads, stride, input_gradient=i > 0
            )
            if d_input is not None:
                dx = d_input


def dense_tangent(
    params: Params,
    tangents: Params,
    prefix: str,
    inputs: Sequence[torch.Tensor],
    outputs: Sequence[torch.Tensor],
    dx: torch.Tensor | None,
) -> torch.Tensor:
    """The derivative of the last of a trunk's ReLU layers (``prefix`` layers.0, 1, ...) along
    the parameters' ``tangents``, from each layer's saved input and output and the tangent
    ``dx`` of the first layer's input (None: the observation, which has none)."""
    for i, (x, y) in enumerate(zip(inputs, outputs, strict=True)):
        dx = relu_backward(linear_tangent(params, tangents, f"{prefix}layers.{i}", x, dx), y)
    assert dx is not None
    return dx


def dense_vjp(
    params: Params,
    prefix: str,
    inputs: Sequence[torch.Tensor],
    outputs: Sequence[torch.Tensor],
    d_features: torch.Tensor,
    grads: dict[str, torch.Tensor],
    input_gradient: bool,
) -> torch.Tensor | None:
    """Adds ∂L/∂θ of a trunk's ReLU layers to ``grads``, from ∂L/∂(the last one's output);
    returns ∂L/∂(the first one's input), or None without ``input_gradient``."""
    dx = d_features
    for i in reversed(range(1, len(inputs))):
        dy = relu_backward(dx, outputs[i])
        dx = linear_vjp(params, f"{prefix}layers.{i}", inputs[i], dy, grads)
    dy = relu_backward(dx, outputs[0])
    if not input_gradient:
        linear_parameter_vjp(f"{prefix}layers.0", inputs[0], dy, grads)
        return None
    return linear_vjp(params, f"{prefix}layers.0", inputs[0], dy, grads)


class MLPTrunk(nn.Module):
    """Hidden ReLU layers on a flattened observation rescaled to [-1, 1] from its bounds
    (layers.observation_scaling: entries without finite bounds pass unscaled)."""

    def __init__(self, space: gymnasium.spaces.Box, hidden_sizes: Sequence[int] = (64, 64)) -> None:
        super().__init__()
        if not hidden_sizes:
            raise ValueError("an MLP trunk needs at least one hidden layer")
        self.obs_shape = tuple(space.shape)
        size = int(np.prod(self.obs_shape))
        centre, half_range = observation_scaling(space.low, space.high, size)
        self.obs_centre: torch.Tensor
        self.obs_half_range: torch.Tensor
        self.register_buffer("obs_centre", centre)
        self.register_buffer("obs_half_range", half_range)
        self.layers = nn.ModuleList()
        width = size
        for hidden in hidden_sizes:
            self.layers.append(orthogonal(nn.Linear(width, int(hidden)), math.sqrt(2)))
            width = int(hidden)
        self.width = width

    def prepare(self, obs: torch.Tensor) -> torch.Tensor:
        return obs  # its scaling is two cheap ops a pass: nothing worth storing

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
            x = torch.relu(linear(params, f"{prefix}layers.{i}", x))
            saved.append(x)
        return x, tuple(saved)

    def tangent(
        self, params: Params, tangents: Params, prefix: str, saved: tuple[torch.Tensor, ...]
    ) -> torch.Tensor:
        """The features' derivative along the parameters' ``tangents``."""
        return dense_tangent(params, tangents, prefix, saved[:-1], saved[1:], None)

    def vjp(
        self,
        params: Params,
        prefix: str,
        saved: tuple[torch.Tensor, ...],
        d_features: torch.Tensor,
        grads: dict[str, torch.Tensor],
    ) -> None:
        """Adds ∂L/∂θ of every trunk parameter to ``grads``, from ∂L/∂features."""
        # The observation needs no gradient.
        dense_vjp(params, prefix, saved[:-1], saved[1:], d_features, grads, False)


@functools.cache
def window_cells(
    height: int, width: int, rows: int, columns: int, device: torch.device
) -> tuple[torch.Tensor, torch.Tensor]:
    """For every cell a grid may be centred on: the flat cell of the observation under each cell
    of the window (clamped onto the grid) and whether it is on the grid, [H W, window cells] each.
    A table once per shape, so that centring a batch is a lookup, a gather and a mask: each torch
    op costs microseconds, and the acting and practice updates centre batches of 2 and 20."""
    centre = torch.arange(height * width, device=device)
    row = (centre // width)[:, None] + torch.arange(-rows, rows + 1, device=device)
    column = (centre % width)[:, None] + torch.arange(-columns, columns + 1, device=device)
    row_on, column_on = (row >= 0) & (row < height), (column >= 0) & (column < width)
    on_grid = row_on[:, :, None] & column_on[:, None]
    cell = row.clamp(0, height - 1)[:, :, None] * width + column.clamp(0, width - 1)[:, None]
    return cell.reshape(height * width, -1), on_grid.reshape(height * width, -1)


def centre_grid(
    obs: torch.Tensor, channel: int, window: tuple[int, int] | None = None
) -> torch.Tensor:
    """``obs`` [B, C, H, W] shifted so that the hottest cell of ``channel`` (the first, on ties)
    is the centre of a [B, C, 2H - 1, 2W - 1] grid, zeros where the shifted grid is not: every
    cell of the observation is on it wherever the centred cell is (an egocentric view).
    ``window`` (rows, columns) keeps only the cells that many rows and columns either side of the
    centre: [B, C, 2 rows + 1, 2 columns + 1]."""
    batch, channels, height, width = obs.shape
    rows, columns = (height - 1, width - 1) if window is None else window
    where = obs[:, channel].reshape(batch, -1).argmax(1)
    # One gather from the observation itself: padding it first wrote a copy eight times its
    # size, which took half of a PacMan meta_gradient run (its η-gradient centres 1,000 samples).
    cells, on_grid = window_cells(height, width, rows, columns, obs.device)
    index = cells[where][:, None].expand(batch, channels, -1)
    picked = obs.reshape(batch, channels, -1).gather(2, index)
    centred = torch.where(on_grid[where][:, None], picked, 0.0)
    return centred.view(batch, channels, 2 * rows + 1, 2 * columns + 1)


def overview_inputs(
    obs: torch.Tensor, channel: int, window: tuple[int, int] | None, blocks: tuple[int, int]
) -> torch.Tensor:
    """``obs`` [B, C, H, W] centred on ``channel``'s cell (:func:`centre_grid`), as [B, C
    window cells + C blocks]: the window's cells, then the whole centred grid averaged over
    ``blocks`` (rows, columns) of about equal size (adaptive average pooling), which says how
    much of each channel (pellets, ghosts) lies in each direction beyond the window."""
    _, _, height, width = obs.shape
    centred = centre_grid(obs, channel)  # one gather; the window is a slice of it (exact)
    rows, columns = (height - 1, width - 1) if window is None else window
    near = centred[:, :, height - 1 - rows : height + rows, width - 1 - columns : width + columns]
    far = F.adaptive_avg_pool2d(centred, blocks)
    return torch.cat((near.flatten(1), far.flatten(1)), 1)


class GridTrunk(nn.Module):
    """Hidden ReLU layers over a grid of feature maps, after same-size 3x3 convolutions if any,
    on the grid as it is or centred on one channel's cell.

    For observations [C, H, W] whose channels are maps of the same grid (PacMan's walls, pellets,
    pacman, ghosts). ``centre`` (a channel, e.g. PacMan's pacman) shifts the grid so that
    channel's cell is always at the centre (:func:`centre_grid`): what lies next to pacman is
    then always at the same inputs, where on the flat grid the network must learn it once for
    every cell; ``window`` (rows, columns) keeps only that many either side of the centre,
    fewer inputs to learn from, and ``overview`` (rows, columns of blocks) adds the whole centred
    grid averaged over that many blocks, each channel, so that a small window still tells which
    way the pellets and ghosts beyond it lie (no convs then). Every conv has 3x3 filters, stride
    1 and padding 1: it keeps the grid's size and reads a cell's neighbourhood the same way
    anywhere. The values are used as
    they are ([0, 1] for PacMan), so zeros (the padding, the centred grid's margins) read as
    empty cells. The centring has no parameters: the derivatives see the centred grid as the
    observation.
    """

    def __init__(
        self,
        space: gymnasium.spaces.Box,
        channels: Sequence[int],
        hidden_sizes: Sequence[int],
        centre: int | None = None,
        window: tuple[int, int] | None = None,
        overview: tuple[int, int] | None = None,
    ) -> None:
        super().__init__()
        if len(space.shape) != 3:
            raise ValueError(
                f"a grid trunk needs observations [channels, rows, columns], got shape "
                f"{tuple(space.shape)}"
            )
        if not hidden_sizes:
            raise ValueError("a grid trunk needs at least one hidden layer")
        self.obs_shape = tuple(int(n) for n in space.shape)
        depth, height, width = self.obs_shape
        if centre is not None and not 0 <= centre < depth:
            raise ValueError(f"centre={centre!r}: the observation's channels are 0..{depth - 1}")
        self.centre = centre
        if window is not None:
            if centre is None:
                raise ValueError(f"window={window!r} crops a centred grid: give a centre too")
            rows, columns = window
            if not (0 <= rows < height and 0 <= columns < width):
                raise ValueError(
                    f"window={window!r}: at most ({height - 1}, {width - 1}) rows and columns "
                    "either side of the centre fit on a grid of this size"
                )
        self.window = window
        if overview is not None:
            if centre is None or channels:
                raise ValueError(
                    f"overview={overview!r} averages a centred grid into blocks beside the "
                    "layers' inputs: give a centre and no conv channels"
                )
            blocks = (2 * height - 1, 2 * width - 1)
            if not all(1 <= n <= most for n, most in zip(overview, blocks, strict=True)):
                raise ValueError(
                    f"overview={overview!r}: 1 to {blocks} blocks of rows and columns fit on "
                    "the centred grid"
                )
        self.overview = overview
        if centre is not None:
            rows, columns = (height - 1, width - 1) if window is None else window
            height, width = 2 * rows + 1, 2 * columns + 1
        # What :meth:`prepare` makes: the centred grid, or the observation as it is when the two
        # shapes are the same (then a centred grid could not be told from one to centre); with
        # an overview, the window's cells and the blocks' averages as one flat vector.
        centred = (depth, height, width)
        self.prepared_shape: tuple[int, ...] = (
            self.obs_shape if centred == self.obs_shape else centred
        )
        if overview is not None:
            self.prepared_shape = (depth * (height * width + overview[0] * overview[1]),)
        self.convs = nn.ModuleList()
        for out in channels:
            self.convs.append(
                orthogonal(nn.Conv2d(depth, int(out), 3, padding=GRID_PADDING), math.sqrt(2))
            )
            depth = int(out)
        self.layers = nn.ModuleList()
        size = depth * height * width if overview is None else self.prepared_shape[0]
        for hidden in hidden_sizes:
            self.layers.append(orthogonal(nn.Linear(size, int(hidden)), math.sqrt(2)))
            size = int(hidden)
        self.width = size

    def prepare(self, obs: torch.Tensor) -> torch.Tensor:
        """``obs`` centred (:func:`centre_grid`), made once for samples read many times:
        meta_gradient's replay buffer, whose 1,000-sample batch centred at every η step took 37 %
        of a PacMan run. Gathers are exact, so passes on either form are bit-identical."""
        if obs.shape[1:] != self.obs_shape:
            raise ValueError(
                f"obs must be [B, {', '.join(map(str, self.obs_shape))}], got {list(obs.shape)}"
            )
        if self.prepared_shape == self.obs_shape:
            return obs
        assert self.centre is not None
        if self.overview is None:
            return centre_grid(obs, self.centre, self.window)
        return overview_inputs(obs, self.centre, self.window, self.overview)

    def functional_saving(
        self, params: Params, prefix: str, obs: torch.Tensor
    ) -> tuple[torch.Tensor, tuple[torch.Tensor, ...]]:
        """The features and what :meth:`tangent` and :meth:`vjp` need: the (centred)
        observation and each layer's output (after its ReLU), convs first. ``obs`` is the
        observation or what :meth:`prepare` made of it."""
        shape = tuple(obs.shape[1:])
        if shape not in (self.obs_shape, self.prepared_shape):
            raise ValueError(
                f"obs must be [B, {', '.join(map(str, self.obs_shape))}] (or prepared, [B, "
                f"{', '.join(map(str, self.prepared_shape))}]), got {list(obs.shape)}"
            )
        x = obs.to(params[prefix + "layers.0.weight"].dtype)
        if self.centre is not None and shape == self.obs_shape:
            # Not prepare: where the centred grid has the observation's shape, it is centred here.
            if self.overview is None:
                x = centre_grid(x, self.centre, self.window)
            else:
                x = overview_inputs(x, self.centre, self.window, self.overview)
        saved = [x]
        for i in range(len(self.convs)):
            weight, bias = params[f"{prefix}convs.{i}.weight"], params[f"{prefix}convs.{i}.bias"]
            x = torch.relu(F.conv2d(x, weight, bias, padding=GRID_PADDING))
            saved.append(x)
        x = x.flatten(1)
        for i in range(len(self.layers)):
            x = torch.relu(linear(params, f"{prefix}layers.{i}", x))
            saved.append(x)
        return x, tuple(saved)

    def tangent(
        self, params: Params, tangents: Params, prefix: str, saved: tuple[torch.Tensor, ...]
    ) -> torch.Tensor:
        """The features' derivative along the parameters' ``tangents``."""
        convs = len(self.convs)
        dx: torch.Tensor | None = None
        for i in range(convs):
            dy = conv_tangent(params, tangents, f"{prefix}convs.{i}", saved[i], dx, 1, GRID_PADDING)
            dx = relu_backward(dy, saved[i + 1])
        if dx is not None:
            dx = dx.flatten(1)
        inputs = (saved[convs].flatten(1), *saved[convs + 1 : -1])
        return dense_tangent(params, tangents, prefix, inputs, saved[convs + 1 :], dx)

    def vjp(
        self,
        params: Params,
        prefix: str,
        saved: tuple[torch.Tensor, ...],
        d_features: torch.Tensor,
        grads: dict[str, torch.Tensor],
    ) -> None:
        """Adds ∂L/∂θ of every trunk parameter to ``grads``, from ∂L/∂features."""
        convs = len(self.convs)
        last_conv = saved[convs]
        inputs = (last_conv.flatten(1), *saved[convs + 1 : -1])
        # Without convs the layers' input is the observation, which needs no gradient.
        d_input = dense_vjp(
            params, prefix, inputs, saved[convs + 1 :], d_features, grads, convs > 0
        )
        if d_input is None:
            return
        dx = d_input.view_as(last_conv)
        for i in reversed(range(convs)):
            dy = relu_backward(dx, saved[i + 1])
            d_input = conv_vjp(
                params, f"{prefix}convs.{i}", saved[i], dy, grads, 1, GRID_PADDING, i > 0
            )
            if d_input is not None:
                dx = d_input


def is_pixels(space: gymnasium.spaces.Space) -> bool:
    """Whether observations are stacked uint8 frames [C, H, W] (the conv trunk's input)."""
    return (
        isinstance(space, gymnasium.spaces.Box)
        and space.dtype == np.uint8
        and len(space.shape) == 3
    )


def make_trunk(
    space: gymnasium.spaces.Box,
    hidden_sizes: Sequence[int],
    grid_conv: Sequence[int] = (),
    grid_centre: int | None = None,
    grid_window: tuple[int, int] | None = None,
    grid_overview: tuple[int, int] | None = None,
) -> Trunk:
    """The paper's conv trunk for frames (:func:`is_pixels`); for features, a :class:`GridTrunk`
    when ``grid_conv`` channels or a ``grid_centre`` channel are given (``grid_window`` crops the
    centred grid, ``grid_overview`` adds its block averages), an MLP trunk otherwise."""
    grid = bool(grid_conv) or grid_centre is not None or grid_window is not None
    grid = grid or grid_overview is not None
    if is_pixels(space):
        if grid:
            raise ValueError(
                f"grid_conv={tuple(grid_conv)!r}, grid_centre={grid_centre!r}, grid_window="
                f"{grid_window!r}, grid_overview={grid_overview!r} are for feature grids; pixel "
                "observations get the paper's conv trunk (leave them unset)"
            )
        return ConvTrunk(space.shape)
    if grid:
        return GridTrunk(space, grid_conv, hidden_sizes, grid_centre, grid_window, grid_overview)
    return MLPTrunk(space, hidden_sizes)


class FlaggedTrunk(nn.Module):
    """A trunk whose last activations get an embedding of the one-hot practice/match flag added.

    ``trunk(obs) + embedding[flag]``, the embedding of the trunk's width; a linear map of a one-hot
    vector is one row of its matrix, which is what ``embedding`` holds (row 0 match, row 1
    practice), initialised like a trunk layer.
    """

    def __init__(self, trunk: Trunk) -> None:
        super().__init__()
        self.trunk: Trunk = trunk
        self.width = int(trunk.width)
        self.embedding = nn.Parameter(torch.empty(2, self.width))
        nn.init.orthogonal_(self.embedding, math.sqrt(2))

    def prepare(self, obs: torch.Tensor) -> torch.Tensor:
        return self.trunk.prepare(obs)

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
