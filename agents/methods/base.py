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
results); subclass :class:`MethodOptions` and its fields are checked against their annotations
when they are made. A method whose defaults depend on the learner or the game fills them in
``resolve_options`` (meta_gradient does: the paper's Atari agents replay match samples).

The learner a method is given offers what
:class:`~practice_bench.agents.learner_interface.Learner` lists:
``new_network(out_size, squash=None)``, a network of the learner's own architecture and flag
handling (``network(obs, practice=True)``), for rewards or predictors;
``prepare_observations(obs)``, observations as the learner's networks take them (for samples a
method keeps, such as a replay buffer's); ``discount``,
``n_actions``, ``name`` ("reinforce", "a2c") and ``progress`` (the fraction of the run's blocks
already played, for annealing); in a run, also ``game``, the practice env's game (an env id,
"pong_v1"; None for a learner built outside a run). Register a method with
:func:`~practice_bench.agents.methods.registry.register_method` to run it by name. A method
author imports everything from :mod:`practice_bench.agents.methods`, the facade.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import torch

from ..learner_interface import Learner
from ..rollout import Rollout
from ..settings import check_fields


class PracticeUpdate(Protocol):
    """What every learner's practice update θ' -> θ'' offers to methods (REINFORCE's, A2C's)."""

    def meta_gradient(self, match: Any, wrt: Sequence[torch.Tensor]) -> tuple[torch.Tensor, ...]:
        """∇_wrt of the extrinsic loss at the updated policy θ'' on ``match`` (descend it)."""
        ...

    def reward_gradient(self, match: Any, how: Any = None) -> torch.Tensor:
        """[T] ∂ of the extrinsic loss at θ'' on ``match`` with respect to each practice reward.

        ``how`` chooses the outer loss where the learner offers a choice (A2C: an
        ``agents.maths.a2c_meta_gradient.Outer``; None: the paper's); REINFORCE has one and
        refuses any other value."""
        ...


class ReplayPracticeUpdate(PracticeUpdate, Protocol):
    """What A2C's practice update offers besides: the measurements meta_gradient's and the
    practice-update diagnostics take (agents/methods/diagnostics.py)."""

    @property
    def clipped(self) -> bool:
        """Whether the update's gradient was clipped to the learner's max_grad_norm."""
        ...

    def importance_ratios(self, match: Any) -> torch.Tensor:
        """[M] π_θ''(a|s) / μ(a|s) on ``match``, untruncated."""
        ...

    def gradient_norms(self) -> dict[str, float]:
        """The global norms of the practice loss's "policy", "value" and "entropy" terms."""
        ...


@dataclass(frozen=True)
class MethodOptions:
    """The base of a method's ``Options``: a frozen dataclass whose fields are checked against
    their annotations (``Annotated[float, Gt(0)]``, ``Literal[...]``) whenever one is made, so
    that a bad value fails where it is given, naming the field."""

    def __post_init__(self) -> None:
        check_fields(self)


class PracticeMethod:
    """Base class of practice methods (see the module docstring); by default, practice reward 0."""

    name: ClassVar[str] = ""
    practises: ClassVar[bool] = True
    plays_extra_matches: ClassVar[bool] = False

    @dataclass(frozen=True)
    class Options(MethodOptions):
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


# match_only.py and extra_matches.py import register_method from here: their bytes are the
# digests published boards verify, so the name stays importable where they found it.
from .registry import register_method  # noqa: E402, F401  (after PracticeMethod, which it needs)
