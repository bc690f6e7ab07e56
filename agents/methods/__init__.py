"""Practice methods, registered by name: match_only, random_reward, meta_gradient.

See :mod:`.base` for the interface a new method implements.
"""

from __future__ import annotations

from .base import (
    METHODS,
    Learner,
    PracticeMethod,
    PracticeUpdate,
    get_method,
    known_methods,
    make_options,
    options_to_dict,
    register_method,
)
from .match_only import MatchOnly
from .meta_gradient import MetaGradient
from .random_reward import RandomReward

__all__ = [
    "METHODS",
    "Learner",
    "MatchOnly",
    "MetaGradient",
    "PracticeMethod",
    "PracticeUpdate",
    "RandomReward",
    "get_method",
    "known_methods",
    "make_options",
    "options_to_dict",
    "register_method",
]
