"""Pong, after Atari Pong and the paper's practice-match Pong; the manual is ``pong_v1``'s doc.

One file per role, the same in every game folder (examples/new_game.py is the template):

==============  ===========================================================================
constants.py    the fixed numbers: the court's geometry, speeds and time step in court units,
                the actions, the arguments' defaults and limits
state.py        the typed state and config (``PongState``, ``PongConfig``) and the agents' names
rules.py        the rules: pure functions (returns off a paddle, reflections, serves, paddle
                moves) and the rules core (``PongGame``): one episode on a pymunk Space
observation.py  what agents see, with numpy: ``observation_space`` and the drawers
                ``PixelDrawer`` (84 x 84 x 1 grey) and ``FeatureDrawer`` (6 features); the
                oracle reward
viewer.py       what people see: ``draw_frame``, pygame colour frames, imported only when a
                frame is drawn
policies.py     scripted policies: ``ScriptedCPU``, ``default_policies``; the reference
                player ``AimingPlayer`` (``reference_policy``)
env.py          the AEC adapter (``PongEnv``): arguments, agents, spaces
==============  ===========================================================================
"""

from .env import PongEnv
from .observation import returned as oracle_reward
from .policies import AimingPlayer, ScriptedCPU, default_policies, reference_policy
from .rules import PongGame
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
