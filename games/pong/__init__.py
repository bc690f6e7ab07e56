"""Pong, after Atari Pong and the paper's practice-match Pong; the manual is ``pong_v1``'s doc.

One file per role, the same in every game folder:

==============  ===========================================================================
constants.py    the court's geometry, speeds, time step and default limits, in court units
state.py        the typed state and config (``PongState``, ``PongConfig``) and the agents' names
rules.py        pure rule functions: returns off a paddle, reflections, serves, paddle moves
game.py         the rules core (``PongGame``): one episode on a pymunk Space
observation.py  numpy observations: 84 x 84 grey pixels and 6 features
viewer.py       pygame colour frames for rendering, imported only when a frame is drawn
policies.py     scripted policies: ``ScriptedCPU``, ``default_policies``; the reference
                player ``AimingPlayer`` (``reference_policy``)
env.py          the AEC adapter (``PongEnv``): arguments, agents, spaces
==============  ===========================================================================
"""

from .env import PongEnv
from .game import PongGame
from .observation import returned as oracle_reward
from .policies import AimingPlayer, ScriptedCPU, default_policies, reference_policy
from .state import PongConfig, PongState

__all__ = [
    "AimingPlayer",
    "PongConfig",
    "PongEnv",
    "PongGame",
    "PongState",
    "ScriptedCPU",
    "default_policies",
    "oracle_reward",
    "reference_policy",
]
