"""Networks that see an observation together with the practice/match flag.

``layers`` (flag values, observation scaling, linear layers and their hand-written derivatives),
``mlp`` (the corridor agent's FlaggedMLP, the flag appended to the observation), ``trunks`` (the
Atari agents' conv and MLP trunks with the flag's embedding added), ``actor_critic`` (A2C's
ActorCritic and the one-head FlaggedNetwork on such a trunk).
"""

from .actor_critic import ActorCritic, FlaggedNetwork, GridActing, NumpyActorCritic, SavedPass
from .layers import MATCH_FLAG, PRACTICE_FLAG, Params, observation_scaling
from .mlp import FlaggedMLP, NumpyMLP
from .trunks import (
    ConvTrunk,
    FlaggedTrunk,
    GridTrunk,
    MLPTrunk,
    Trunk,
    is_pixels,
    make_trunk,
)

__all__ = [
    "MATCH_FLAG",
    "PRACTICE_FLAG",
    "ActorCritic",
    "ConvTrunk",
    "FlaggedMLP",
    "FlaggedNetwork",
    "FlaggedTrunk",
    "GridActing",
    "GridTrunk",
    "MLPTrunk",
    "NumpyActorCritic",
    "NumpyMLP",
    "Params",
    "SavedPass",
    "Trunk",
    "is_pixels",
    "make_trunk",
    "observation_scaling",
]
