"""The practice method interface: what a researcher writes to benchmark an idea about practice.

A method decides *what the agent practises*. It never updates the policy: the learner owns the
policy and updates it on match data (extrinsic rewards) and on practice data (the rewards the
method returns). A method subclasses :class:`PracticeMethod` and overrides up to three hooks:

``practice_reward(practice) -> Tensor[T]``
    The practice reward of every step of a practice rollout (the paper's r^in), the rollout the
    learner is about to update on (REINFORCE: a practice period; A2C: each n-step window of all
    env copies). Return it differentiable in your parameters if you learn them by meta-gradient.
``learn_from_practice(practice, update)``
    Called after each practice update. ``update.meta_gradient(match, wrt)`` gives the gradient of
    the extrinsic loss, at the updated policy θ'', on match samples, with respect to the tensors
    ``wrt`` your practice rewards depend on (the paper's ∇_η J^ex(θ''), importance weighted by
    π_θ''/μ for samples that another policy μ played). ``update.reward_gradient(match)`` is the
    same with respect to the practice rewards themselves ([T], ∂J^ex/∂r_t), for rewards that are
    not a torch graph (a table, say) or that you differentiate yourself. ``match`` is a match
    rollout; A2C also takes replayed samples (agents/replay.py).
``learn_from_match(match)``
    Called with every match rollout the learner learns from, before its update (so ``match`` is
    exactly what the policy that played it saw): REINFORCE's match episodes, A2C's n-step windows
    (with ``match.returns``, the learner's return targets). Extra matches (the paper's Question 4)
    are included.
``diagnostics() -> Mapping[str, float]``
    Called after every block: what the method measured in it (agents/methods/diagnostics.py),
    stored beside the block's matches as ``diag_<name>`` columns of the metrics. The same names
    every block (NaN where a block measured nothing); the default reports nothing.

Class attributes: ``name`` (the registered name), ``practises`` (False skips practice periods:
match_only), ``plays_extra_matches`` (True spends the practice budgets on extra matches:
extra_matches), and ``Options``, a frozen dataclass of the method's settings (recorded in
results). A method whose defaults depend on the learner or the game fills them in
``resolve_options`` (meta_gradient does: the paper's Atari agents replay match samples).

The learner a method is given offers what :class:`~practice_bench.agents.base.Learner` lists:
``new_network(out_size, squash=None)``, a network of the learner's own architecture and flag
handling (``network(obs, practice=True)``), for rewards or predictors; ``discount``,
``n_actions``, ``name`` ("reinforce", "a2c") and ``progress`` (the fraction of the run's blocks
already played, for annealing); in a run, also ``game``, the practice env's game (an env id,
"pong_v1"; None for a learner built outside a run). Register a method with
:func:`register_method` to run it by name.
"""

from __future__ import annotations

import dataclasses
import inspect
import types
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import torch

from ..base import Learner
from ..rollout import Rollout
from ..settings import check_fields, settings_from_mapping


class PracticeUpdate(Protocol):
    """What a learner's practice update exposes to methods."""

    def meta_gradient(self, match: Any, wrt: Sequence[torch.Tensor]) -> tuple[torch.Tensor, ...]:
        """∇_wrt of the extrinsic loss at the updated policy θ'' on ``match`` (descend it)."""
        ...

    def reward_gradient(self, match: Any) -> torch.Tensor:
        """[T] ∂ of the extrinsic loss at θ'' on ``match`` with respect to each practice reward."""
        ...


class PracticeMethod:
    """Base class of practice methods (see the module docstring); by default, practice reward 0."""

    name: ClassVar[str] = ""
    practises: ClassVar[bool] = True
    plays_extra_matches: ClassVar[bool] = False

    @dataclass(frozen=True)
    class Options:
        """No settings."""

    def __init__(self, learner: Learner, options: Any = None) -> None:
        self.learner = learner
        self.options = type(self).Options() if options is None else options

    @classmethod
    def resolve_options(cls, options: Any, learner: str, game: str) -> Any:
        """The options a run with ``learner`` on ``game`` (an env id) uses; these by default."""
        return options

    def practice_reward(self, practice: Rollout) -> torch.Tensor:
        """[T] practice rewards for a practice rollout."""
        return torch.zeros(practice.steps)

    def learn_from_practice(self, practice: Rollout, update: PracticeUpdate) -> None:
        """Learn from a practice rollout and the practice update the learner made with it."""

    def learn_from_match(self, match: Rollout) -> None:
        """Learn from one match rollout."""

    def diagnostics(self) -> Mapping[str, float]:
        """What the method measured in the block just played (see the module docstring)."""
        return {}


METHODS: dict[str, type[PracticeMethod]] = {}


def _code(code: types.CodeType) -> tuple[Any, ...]:
    """A function's code without where it was written (a notebook cell run again has another
    file name and line)."""
    consts = tuple(_code(c) if isinstance(c, types.CodeType) else repr(c) for c in code.co_consts)
    return (code.co_code, consts, code.co_names, code.co_varnames)


def _definition(cls: type) -> Any:
    """What a class says: its source text where Python can find it, else (a class defined in a
    notebook or in ``python -c``) its attributes and its functions' code."""
    try:
        return inspect.getsource(cls)
    except (OSError, TypeError):
        parts = []
        for name, value in sorted(vars(cls).items()):
            function = getattr(value, "__func__", value)
            if isinstance(getattr(function, "__code__", None), types.CodeType):
                parts.append((name, _code(function.__code__)))
            elif isinstance(value, type) and dataclasses.is_dataclass(value):
                fields = [
                    (f.name, repr(f.type), repr(f.default)) for f in dataclasses.fields(value)
                ]
                parts.append((name, tuple(fields)))
            elif not name.startswith("__"):
                parts.append((name, repr(value)))
        return tuple(parts)


def _same_code(one: type, other: type) -> bool:
    """Whether two classes are the same definition: the same module, name and code (a notebook
    cell run again makes a new class object of the same code)."""
    if (one.__module__, one.__qualname__) != (other.__module__, other.__qualname__):
        return False
    return bool(_definition(one) == _definition(other))


def register_method(method: type[PracticeMethod]) -> type[PracticeMethod]:
    """Register a method class under its ``name`` (usable as a class decorator).

    Registering the same definition again (a notebook cell run twice) replaces it; a different
    class under a name already taken is refused.
    """
    if not (isinstance(method, type) and issubclass(method, PracticeMethod)):
        raise TypeError(f"{method!r} is not a PracticeMethod subclass")
    if not method.name or not method.name.isidentifier():
        raise ValueError(f"method name {method.name!r} must be a non-empty identifier")
    known = METHODS.get(method.name)
    if known is not None and known is not method and not _same_code(known, method):
        raise ValueError(
            f"a different method is already registered as {method.name!r} "
            f"({known.__module__}.{known.__qualname__}); give yours another name"
        )
    if not dataclasses.is_dataclass(method.Options):
        raise TypeError(f"{method.__name__}.Options must be a dataclass")
    METHODS[method.name] = method
    return method


def known_methods() -> str:
    return ", ".join(METHODS)


HOW_TO_ADD = (
    "a method of your own becomes known when its file is loaded (practice-bench run "
    "--methods-from FILE, or agents.methods.load_methods_from(FILE)) or when its package is "
    "installed with an entry point in the group 'practice_bench.methods'"
)


def get_method(name: str) -> type[PracticeMethod]:
    """The method registered as ``name`` (an installed package's is loaded on first use); a
    ValueError listing the known ones and saying how to add one otherwise."""
    if not isinstance(name, str):
        raise ValueError(f"a method is named by a string, not {name!r}")
    if name not in METHODS:
        from .loading import entry_points, load_entry_point

        if name in entry_points():
            return load_entry_point(name)
        raise ValueError(f"unknown method {name!r}; known methods: {known_methods()}; {HOW_TO_ADD}")
    return METHODS[name]


def make_options(
    method: type[PracticeMethod],
    values: Mapping[str, Any],
    learner: str | None = None,
    game: str | None = None,
) -> Any:
    """``method.Options`` from a mapping, with clear errors for unknown names and bad values;
    resolved for ``learner`` and ``game`` (an env id) when both are given."""
    from .loading import origin_note

    owner = f"method {method.name!r}{origin_note(method.name)}"
    options = settings_from_mapping(method.Options, values, "options", owner)
    try:  # a method's own Options may check less than their annotations say
        check_fields(options)
    except ValueError as error:
        raise ValueError(f"options for {owner}: {error}") from None
    if learner is not None and game is not None:
        options = method.resolve_options(options, learner, game)
    return options


def options_to_dict(options: Any) -> dict[str, Any]:
    return dataclasses.asdict(options)
