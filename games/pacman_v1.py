"""pacman_v1: PacMan as a PettingZoo AEC env, pacman against ghost agents; practice has no ghosts.

The rules and scores are those of the Berkeley (CS188) PacMan, on which "How Should an Agent
Practice?" (Rajendran et al., AAAI 2020) built its PacMan experiments. ::

    from practice_bench.games import pacman_v1, learner_env

    env = pacman_v1.env(variant="match", obs_type="features")       # AEC, wrapped
    par = pacman_v1.parallel_env(variant="practice")                # Parallel API
    gym_env = learner_env("pacman", obs_type="pixels")              # pacman vs DirectionalGhosts
    # or, after `import practice_bench.games`:
    #   pettingzoo.make("parallel", "practice_bench/pacman-v1"),
    #   gymnasium.make("practice_bench/PacmanMatch-v1") (or PacmanPractice-v1), gymnasium.make_vec

Agents and spaces
-----------------

==============  ===============  ==========================================  =====================
agent           variant          action space                                observation space
==============  ===============  ==========================================  =====================
``pacman_0``    match, practice  Discrete(5): 0 up, 1 right, 2 down,         pixels, features or
                                 3 left, 4 stop                              directions
``ghost_i``     match only,      Discrete(4): 0 up, 1 right, 2 down, 3 left  the same as pacman's
                i < num_ghosts   (ghosts cannot stop)
==============  ===============  ==========================================  =====================

Observations are the same for every agent, channels last as Gymnasium's image spaces and
SuperSuit's image wrappers (``frame_stack_v1``, ``agent_indicator_v0``) expect:
``obs_type="pixels"`` a ``Box(0, 255, (42, 75, 1), uint8)`` grayscale image, height 42 by width 75
(the paper's size), each ghost in its own gray so that a ghost agent can find itself;
``obs_type="features"`` a ``Box(0, 1, (rows, columns, 5 + G), float32)`` grid, G the number of
ghost starts in the layout (11 x 20 x 7 on "medium"), channel k at ``obs[..., k]``:

=========  ==================================================================================
channel    contents
=========  ==================================================================================
0          walls (1 on a wall)
1          pellets left
2          power pellets left
3          pacman
4 + i      ghost i, scared or not (channels of ghosts not in play, and all of them in practice,
           stay 0, so that a match and its practice share one space)
4 + G      scared ghosts: scared moves left / 40 at each scared ghost's cell
=========  ==================================================================================

``obs_type="directions"`` is a ``Box(0, 1, (22,), float32)`` vector of what lies each way pacman
can move (open or not, and 1 / (1 + the maze distance) to the nearest pellet, power pellet, ghost
and scared ghost from the cell the move reaches), then the fraction of pellets left and the scared
moves left / 40: the kind of features Berkeley's approximate Q-learning reads, on which a small
network learns in a fraction of the matches a grid needs.

The drawing of all three is documented in :mod:`practice_bench.games.pacman.observation`. Infos of
every agent carry ``action_mask`` (int8, 1 on the legal actions: pacman's open directions and
stop; a ghost's directions that hit no wall and do not reverse, unless at a dead end; a ghost
that pacman's move sends home has its mask updated at once, before it acts), ``pellets_eaten``,
``power_pellets_eaten``, ``pellets_left`` and ``outcome``, an int: 0 playing, 1 cleared (every
pellet eaten), 2 caught (``Outcome(info["outcome"]).name``; numbers, not strings, so that
TorchRL and other array-minded wrappers can stack infos), and in a match ``ghosts_eaten`` and
``score`` (the Berkeley score so far). Every info value is an int or an int8 array.

Vectorising a match: pacman has 5 actions and each ghost 4, and SuperSuit's
``pettingzoo_env_to_vec_env_v1`` refuses agents whose spaces differ ("action spaces not
consistent"). Pad them and say who is who: ``agent_indicator_v0(pad_action_space_v0(par))``
(SuperSuit turns a ghost's padded action 4 into 0, up); see examples/cleanrl_ppo_supersuit.py.
The practice env has one agent and needs neither.

A cycle: order of moves, collisions, rewards
--------------------------------------------

Every cycle, pacman moves first, then ghost_0, ghost_1, ... (the AEC order). Each move is
applied the moment the agent acts, and collisions are checked right after every single move:
after pacman's move against every ghost, after a ghost's move against pacman. Moves are one cell,
so pacman and a ghost can never pass through each other. When a move ends the episode, the
remaining agents of the cycle still act, and their actions change nothing.

Scores (Berkeley): each pacman move -1 (stop included); a pellet +10; the last pellet +500 and the
maze is cleared (a win); a power pellet scares every ghost for its next 40 moves (no points); a
scared ghost met +200, and it returns to its start, unscared; an unscared ghost met -500 and
pacman is caught (a loss; not once the maze is already cleared). A scared ghost counts its
scared moves down by one per move, before the collision check; ghosts move one cell per cycle,
scared or not (Berkeley slows scared ghosts to half speed; a grid has no half cells).

Rewards arrive at the end of the cycle, after the last agent has moved: then pacman's reward is
the change in the score during that cycle (its move and every ghost's move after it), and every
ghost's reward is the negative of pacman's. ``last()`` gives each agent the reward accumulated
since its own previous action. In practice every reward is 0 (no match reward exists there);
infos count the pellets and power pellets eaten.

Illegal actions are not errors: pacman moving into a wall stays where it is (like stop) and pays
the -1; a ghost choosing a wall or a reversal away from a dead end turns clockwise (up, right,
down, left) from its choice to the first legal direction, so it always moves. Actions outside the
action space raise a ValueError naming the action and the allowed ones.

Termination and truncation
--------------------------

Terminated: pacman caught, or every pellet ('.') eaten (power pellets need not be). Truncated:
``max_cycles`` cycles (pacman moves) completed without termination: 200 in a match and 100 in
practice by default (the paper). After either, every agent takes one dead step (``step(None)``).
The rules have no chance in them: given the actions an episode is fully determined, and a seed
matters through the scripted policies that drive agents (``learner_env`` seeds them from
``reset(seed=...)``).

Arguments (``env``, ``raw_env``, ``parallel_env``)
--------------------------------------------------

- ``variant``: "match" (default) pacman and ``num_ghosts`` ghost agents; "practice" the same maze
  and pellets with no ghosts at all, reward 0.
- ``layout``: a registered layout name, "medium" (default; 20 x 11 cells, 2 ghost starts, 2 power
  pellets) or "small" (13 x 7, 2 ghost starts, 2 power pellets), or the path of a text file in the
  Berkeley legend: ``%`` wall, ``.`` pellet, ``o`` power pellet, ``P`` pacman, ``G`` ghost start,
  space empty. A malformed file raises :class:`LayoutError` naming the problem with its line and
  column (unknown character, rows of different widths, no or two pacman starts, no pellets, a
  pellet, power pellet or ghost start no path from pacman reaches).
- ``num_ghosts``: ghosts in a match, default 2, at most the layout's ghost starts; ghost i starts
  on the i-th 'G' in reading order. Not allowed with "practice" (which has none).
- ``obs_type``: "pixels" (default) or "features", as above.
- ``max_cycles``: cycles before truncation; default 200 (match) or 100 (practice).
- ``render_mode``: None, "rgb_array" (``render()`` returns an H x W x 3 uint8 colour frame) or
  "human" (a pygame window). Colour frames are drawn with pygame; observations never are.

Scripted ghosts
---------------

``RandomGhost()`` picks uniformly among a ghost's legal directions. ``DirectionalGhost(
prob_attack=0.8, prob_scared_flee=0.8, distance="maze")`` takes, with probability
``prob_attack``, a direction whose next cell is nearest pacman (farthest while scared, with
``prob_scared_flee``) and otherwise a uniformly random legal one; ``distance`` is "maze" (fewest
moves, precomputed for the layout) or "manhattan" (as Berkeley). Both are
:class:`~practice_bench.games.aec_env.ScriptedPolicy` objects: ``policy.reset(rng)``, then
``policy(state, "ghost_0")``, where ``state`` is ``raw_env.game_state``, a :class:`PacmanState`
(its fields are documented in :mod:`practice_bench.games.pacman.state`). They draw randomness only
from the generator given to ``reset``. ``default_policies(env)`` gives a DirectionalGhost per
ghost; that is what ``learner_env`` uses unless told otherwise.

Reference player and score anchors
----------------------------------
``reference_policy()`` is ``GreedyPacman(keep_away=2, chase=2, scared_margin=2)``: each move it
looks at the cells its open directions reach (it never walks into a wall and never stops while a
move exists) and prefers, first, a cell that every threatening ghost is more than ``keep_away``
moves (maze distance) away from: a ghost threatens unless it stays scared for more than
``scared_margin`` further moves. Among those it takes the one nearest its goal by maze distance:
a scared ghost within ``chase`` moves (to eat it, +200), else the nearest pellet or power
pellet; ties go to up, right, down, left in that order. When no move is safe it takes the one
farthest from the nearest threat. It is deterministic; against two DirectionalGhosts on "medium"
it eats 79 of the 99 pellets a match on average and clears the maze in 38 % of its matches
(the quick suite's anchor matches: seeds 0-4, 200 each).

Every suite stores two anchors for PacMan (``random_score``, ``reference_score``;
``practice-bench anchors --suite NAME`` re-measures them): the mean match return of
``UniformRandomPlayer(5)`` (all five actions, stop and moves into walls included) and of the
reference player in the suite's match env (``learner_env("pacman", **match_env.kwargs)``, the
DirectionalGhosts of ``default_policies``). For each of the suite's seeds s, 200 matches are
played in one env, the first after ``reset(seed=s)``, the rest after plain ``reset()`` (the env's
generator seeds the ghosts); the random player draws from ``default_rng(SeedSequence(s).spawn(1)
[0])``; the anchor is the mean over all those matches, rounded to 2 decimals
(practice_bench/anchors.py). Stored: quick (features, seeds 0-4) -477.33 and +726.03; paper
(pixels, seeds 0-9) -477.23 and +729.29; smoke ("small", 30 cycles, seeds 0-1) -484.33 and +365.4.

Version history
---------------

- v1: PettingZoo's ``<descriptor>_<number>`` agent names: "pacman" is now "pacman_0" (ghosts
  keep "ghost_i"); pixel observations gained a channel axis, (42, 75) -> (42, 75, 1); the feature
  grid is channels last, (5 + G, rows, columns) -> (rows, columns, 5 + G), the same values
  transposed; ``outcome`` in the infos is an int (0 playing, 1 cleared, 2 caught) instead of a
  string. Rules and rewards are unchanged. ``pacman_v0`` is retired, not aliased: its
  constructors raise ``DeprecatedEnv`` naming pacman_v1.
- v0: first version.
"""

from __future__ import annotations

from .aec_env import VARIANTS, module_constructors
from .pacman import (
    DirectionalGhost,
    GreedyPacman,
    LayoutError,
    Outcome,
    PacmanEnv,
    PacmanState,
    RandomGhost,
    default_policies,
    load_layout,
    oracle_reward,
    reference_policy,
    registered_layouts,
)

raw_env = PacmanEnv
env, parallel_env = module_constructors(raw_env)

__all__ = [
    "VARIANTS",
    "DirectionalGhost",
    "GreedyPacman",
    "LayoutError",
    "Outcome",
    "PacmanState",
    "RandomGhost",
    "default_policies",
    "env",
    "load_layout",
    "oracle_reward",
    "parallel_env",
    "raw_env",
    "reference_policy",
    "registered_layouts",
]
