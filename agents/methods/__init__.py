"""Practice methods, registered by name: match_only, extra_matches, random_reward,
reward_prediction, meta_gradient; and the reproduction study's controls, zero_reward and
oracle_reward.

See :mod:`.base` for the interface a new method implements.
"""

from __future__ import annotations

from .base import (
    HOW_TO_ADD,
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

# Importing registers; this order is the order `practice-bench list` and errors show: the paper's.
# isort: off
from .match_only import MatchOnly
from .extra_matches import ExtraMatches
from .random_reward import RandomReward
from .reward_prediction import RewardPrediction
from .meta_gradient import MetaGradient
from .controls import OracleReward, ZeroReward

# isort: on
from .loading import (
    ENTRY_POINT_GROUP,
    MethodLoadError,
    MethodSource,
    entry_points,
    load_methods_from,
    method_source,
    source_code,
)

__all__ = [
    "ENTRY_POINT_GROUP",
    "HOW_TO_ADD",
    "METHODS",
    "ExtraMatches",
    "Learner",
    "MatchOnly",
    "MetaGradient",
    "MethodLoadError",
    "MethodSource",
    "OracleReward",
    "PracticeMethod",
    "PracticeUpdate",
    "RandomReward",
    "RewardPrediction",
    "ZeroReward",
    "entry_points",
    "get_method",
    "known_methods",
    "load_methods_from",
    "make_options",
    "method_source",
    "options_to_dict",
    "register_method",
    "source_code",
]
