"""PacMan's fixed numbers: the directions, the actions, the Berkeley scores, the arguments'
defaults. The mazes are data (``layouts/*.txt``), read by layout.py."""

from __future__ import annotations

# Directions clockwise from up, then standing still; a cell's neighbour in direction d is DELTAS[d].
UP, RIGHT, DOWN, LEFT, STOP = 0, 1, 2, 3, 4
DIRECTIONS = (UP, RIGHT, DOWN, LEFT)
DIRECTION_NAMES = ("up", "right", "down", "left", "stop")
# The reverse of STOP is STOP, so that a ghost at rest (at its start) may go any open way.
REVERSE = (DOWN, LEFT, UP, RIGHT, STOP)
DELTAS = ((-1, 0), (0, 1), (1, 0), (0, -1))  # (row, column) change of each direction

PACMAN_ACTIONS = (*DIRECTIONS, STOP)  # pacman: Discrete(5)
GHOST_ACTIONS = DIRECTIONS  # a ghost: Discrete(4); ghosts never stop

PELLET_SCORE = 10  # eating a pellet
TIME_PENALTY = 1  # every pacman move, standing still included
GHOST_SCORE = 200  # eating a scared ghost
CLEAR_SCORE = 500  # eating the last pellet (the match is won)
CAUGHT_PENALTY = 500  # caught by an unscared ghost (the match is lost)
SCARED_MOVES = 40  # a power pellet scares every ghost for its next 40 moves

DEFAULT_LAYOUT = "medium"
DEFAULT_NUM_GHOSTS = 2
DEFAULT_MAX_CYCLES = {"match": 200, "practice": 100}  # the paper's match limit and practice length
