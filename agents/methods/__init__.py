"""The method author's facade: everything a practice method needs, and nothing else.

A method subclasses ``PracticeMethod``, gives its settings as an ``Options`` dataclass derived
from ``MethodOptions``, reads what its learner offers through ``Learner`` and its rollouts as
``Rollout``, differentiates through the learner's practice update with ``PracticeUpdate``
(A2C's offers ``ReplayPracticeUpdate`` besides), and registers with ``register_method``::

    from practice_bench.agents.methods import PracticeMethod, register_method

They are documented where they are defined: :mod:`practice_bench.agents.methods.base`,
:class:`~practice_bench.agents.learner_interface.Learner`,
:class:`~practice_bench.agents.rollout.Rollout` and :mod:`practice_bench.agents.methods.registry`.

Importing this package registers the built-in methods, in the paper's order (the order
``practice-bench list`` and errors show): match_only, extra_matches, random_reward,
reward_prediction, meta_gradient; and the reproduction study's controls, zero_reward and
oracle_reward. Looking methods up by name (``get_method``, ``METHODS``) is the registry's;
loading them from files and entry points, with their digests, is
:mod:`practice_bench.agents.methods.loading`'s.
"""

from __future__ import annotations

from ..learner_interface import Learner
from ..rollout import Rollout
from .base import MethodOptions, PracticeMethod, PracticeUpdate, ReplayPracticeUpdate
from .registry import register_method

# Importing registers; isort would reorder them, and the order is the paper's.
# isort: off
from . import match_only, extra_matches, random_reward, reward_prediction  # noqa: F401
from . import meta_gradient, controls  # noqa: F401

# isort: on

__all__ = [
    "Learner",
    "MethodOptions",
    "PracticeMethod",
    "PracticeUpdate",
    "ReplayPracticeUpdate",
    "Rollout",
    "register_method",
]
