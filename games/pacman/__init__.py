"""PacMan, after the Berkeley (CS188) game; the manual is ``pacman_v1``'s docstring.

One file per role, the same in every game folder (examples/new_game.py is the template), and
layout.py for what only PacMan has, its mazes:

==============  ===========================================================================
constants.py    the fixed numbers: directions, actions, the Berkeley scores, the arguments'
                defaults
state.py        the typed episode state (``PacmanState``) and the agents' names
rules.py        the rules: pure functions (moves, legal actions, collisions, scoring) and the
                rules core (``PacmanGame``) the AEC adapter drives
observation.py  what agents see, with numpy: ``observation_space`` and the drawers
                ``PixelDrawer`` (42 x 75 x 1 grey) and ``FeatureDrawer`` (feature channels,
                channels last); the oracle reward
viewer.py       what people see: ``draw_frame``, pygame colour frames, imported only when a
                frame is drawn
policies.py     scripted policies: ``RandomGhost``, ``DirectionalGhost``, ``default_policies``;
                the reference player ``GreedyPacman`` (``reference_policy``)
env.py          the AEC adapter (``PacmanEnv``): arguments, agents, spaces
layout.py       the mazes: the text legend, its validation, the move and distance tables
==============  ===========================================================================
"""

from .env import PacmanEnv
from .layout import LayoutError, load_layout, registered_layouts
from .observation import pellets_eaten as oracle_reward
from .policies import (
    DirectionalGhost,
    GreedyPacman,
    RandomGhost,
    default_policies,
    reference_policy,
)
from .rules import PacmanGame
from .state import Outcome, PacmanState

__all__ = [
    "DirectionalGhost",
    "GreedyPacman",
    "LayoutError",
    "Outcome",
    "PacmanEnv",
    "PacmanGame",
    "PacmanState",
    "RandomGhost",
    "default_policies",
    "load_layout",
    "oracle_reward",
    "reference_policy",
    "registered_layouts",
]
