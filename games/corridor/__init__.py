"""The paper's corridor world; the manual is ``corridor_v1``'s docstring.

One file per role, the same in every game folder (examples/new_game.py is the template):

==============  ===========================================================================
constants.py    the fixed numbers: 8 cells, the pile at X=0, the bin at X=7, the actions
state.py        the typed state (``CorridorState``) and the agent's name
rules.py        the rules: ``next_state`` (a pure function) and the rules core
                (``CorridorGame``): one episode of a drawn length
observation.py  what the agent sees, with numpy: ``observation_space`` and ``FeatureDrawer``
                (``[X, has_trash]``); the oracle reward
viewer.py       what people see: ``draw_frame``, colour frames (numpy), imported only when a
                frame is drawn
policies.py     scripted policies: the reference player ``Shuttle`` (``reference_policy``);
                no opponents (one agent), so ``default_policies`` is empty
env.py          the AEC adapter (``CorridorEnv``): arguments, agents, spaces
==============  ===========================================================================
"""

from __future__ import annotations

from .constants import BIN_X, LEFT, LENGTH, RIGHT, TRASH_X
from .env import CorridorEnv
from .observation import delivered as oracle_reward
from .policies import Shuttle, default_policies, reference_policy
from .rules import CorridorGame, next_state
from .state import CorridorState, initial_state

__all__ = [
    "BIN_X",
    "LEFT",
    "LENGTH",
    "RIGHT",
    "TRASH_X",
    "CorridorEnv",
    "CorridorGame",
    "CorridorState",
    "Shuttle",
    "default_policies",
    "initial_state",
    "next_state",
    "oracle_reward",
    "reference_policy",
]
