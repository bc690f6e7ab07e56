"""The practice method interface: what a researcher writes to benchmark an idea about practice.

A method decides *what the agent practises*. It never updates the policy: the learner owns the
policy and updates it on match data (extrinsic rewards) and on practice data (the rewards the
method returns). A method subclasses :class:`PracticeMethod` and overrides up to three hooks:

``practice_reward(practice) -> Tensor[T]``
    The practice reward of every step of a practice rollout (the paper's r^in). Return it
    differentiable in your parameters if you learn them by meta-gradient.
``learn_from_practice(practice, update)``
    Called after each practice update. ``update.meta_gradient(match, wrt)`` gives the gradient of
    the extrinsic loss, at the updated policy θ'', on a match rollout, with respect to the tensors
    ``wrt`` your practice rewards depend on (the paper's ∇_η J^ex(θ''), importance weighted by
    π_θ''/μ for matches that another policy μ played).
``learn_from_match(match)``
    Called after each match episode, before the learner's match update (so ``match`` is exactly what
    the policy that played it saw). Also called for extra matches (the paper's Question 4).

Class attributes: ``name`` (the registered name), ``practises`` (False skips practice periods:
match_only), and ``Options``, a frozen dataclass of the method's settings (recorded in results).

The learner a method is given offers ``new_network(out_size, squash=None)``: a network of the
learner's own architecture and flag handling (``network(obs, practice=True)``), for rewards or
predictors; and ``discount``. Register a method with :func:`register_method` to run it by name.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import torch

from ..networks import FlaggedMLP
from ..rollout import Rollout


class PracticeUpdate(Protocol):
    """What a learner's practice update exposes to methods."""

    def meta_gradient(
        self, match: Rollout, wrt: Sequence[torch.Tensor]
    ) -> tuple[torch.Tensor, ...]:
        """∇_wrt of the extrinsic loss at the updated policy θ'' on ``match`` (descend it)."""
        ...


class Learner(Protocol):
    """What a learner offers to methods."""

    discount: float

    def new_network(self, out_size: int, squash: str | None = None) -> FlaggedMLP: ...


class PracticeMethod:
    """Base class of practice methods (see the module docstring); by default, practice reward 0."""

    name: ClassVar[str] = ""
    practises: ClassVar[bool] = True

    @dataclass(frozen=True)
    class Options:
        """No settings."""

    def __init__(self, learner: Learner, options: Any = None) -> None:
        self.learner = learner
        self.options = type(self).Options() if options is None else options

    def practice_reward(self, practice: Rollout) -> torch.Tensor:
        """[T] practice rewards for a practice rollout."""
        return torch.zeros(practice.steps)

    def learn_from_practice(self, practice: Rollout, update: PracticeUpdate) -> None:
        """Learn from a practice rollout and the practice update the learner made with it."""

    def learn_from_match(self, match: Rollout) -> None:
        """Learn from one match episode."""


METHODS: dict[str, type[PracticeMethod]] = {}


def register_method(method: type[PracticeMethod]) -> type[PracticeMethod]:
    """Register a method class under its ``name`` (usable as a class decorator)."""
    if not (isinstance(method, type) and issubclass(method, PracticeMethod)):
        raise TypeError(f"{method!r} is not a PracticeMethod subclass")
    if not method.name or not method.name.isidentifier():
        raise ValueError(f"method name {method.name!r} must be a non-empty identifier")
    if method.name in METHODS and METHODS[method.name] is not method:
        raise ValueError(f"a different method is already registered as {method.name!r}")
    if not dataclasses.is_dataclass(method.Options):
        raise TypeError(f"{method.__name__}.Options must be a dataclass")
    METHODS[method.name] = method
    return method


def known_methods() -> str:
    return ", ".join(METHODS)


def get_method(name: str) -> type[PracticeMethod]:
    """The method registered as ``name``; a ValueError listing the known ones otherwise."""
    if name not in METHODS:
        raise ValueError(f"unknown method {name!r}; known methods: {known_methods()}")
    return METHODS[name]


def make_options(method: type[PracticeMethod], values: Mapping[str, Any]) -> Any:
    """``method.Options`` from a mapping, with clear errors for unknown names and bad values."""
    fields = {field.name: field for field in dataclasses.fields(method.Options)}
    unknown = sorted(set(values) - set(fields))
    if unknown:
        raise ValueError(
            f"unknown options {unknown} for method {method.name!r}; its options: "
            f"{sorted(fields) or 'none'}"
        )
    return method.Options(**values)


def options_to_dict(options: Any) -> dict[str, Any]:
    return dataclasses.asdict(options)
