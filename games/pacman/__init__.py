"""PacMan, after the Berkeley (CS188) game; the manual is ``pacman_v1``'s docstring.

One file per role, the same in every game folder (PacMan has no constants.py: its mazes are data):

==============  ===========================================================================
layout.py       the mazes: the text legend, its validation, the move and distance tables
state.py        the typed episode state (``PacmanState``) and the agents' names
rules.py        pure rule functions: moves, legal actions, collisions, scoring
game.py         the rules core (``PacmanGame``) the AEC adapter drives
observation.py  numpy observations: 42 x 75 x 1 grey pixels and feature channels (channels last)
viewer.py       pygame colour frames for rendering, imported only when a frame is drawn
policies.py     scripted policies: ``RandomGhost``, ``DirectionalGhost``, ``default_policies``;
                the reference player ``GreedyPacman`` (``reference_policy``)
env.py          the AEC adapter (``PacmanEnv``): arguments, agents, spaces
==============  ===========================================================================
"""

from .env import PacmanEnv
from .game import PacmanGame
from .layout import LayoutError, load_layout, registered_layouts
from .observation import pellets_eaten as oracle_reward
from .policies import (
    DirectionalGhost,
    GreedyPacman,
    RandomGhost,
    default_policies,
    reference_policy,
)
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
