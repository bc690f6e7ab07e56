"""The error a run stops with when a loss stops being a number."""

from __future__ import annotations

import math

import torch


class NonFiniteLossError(ValueError):
    """A NaN or infinity in a loss, a practice reward or a gradient: the run cannot go on.

    The message names the practice method of the run, the update (which one, and how many of its
    kind came before) and the quantity, e.g. ``meta_gradient: practice update 12 of the a2c
    learner: the value loss is nan``.
    """


def check_finite(value: torch.Tensor | float, method: str, update: str, quantity: str) -> None:
    """Raise :class:`NonFiniteLossError` unless every entry of ``value`` is finite."""
    if isinstance(value, torch.Tensor):
        if bool(torch.isfinite(value).all()):
            return
        bad = value[~torch.isfinite(value)].flatten()[0].item()
    else:
        if math.isfinite(value):
            return
        bad = value
    raise NonFiniteLossError(f"{method}: {update}: the {quantity} is {bad}")
