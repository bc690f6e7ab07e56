"""Pong's fixed numbers: geometry, speeds and time step in court units (about one Atari pixel
each), the actions, and the arguments' defaults and limits.

The court spans x in [0, COURT_WIDTH] (the opponent's goal line at 0, the player's at
COURT_WIDTH) and y in [0, COURT_HEIGHT], y growing downwards as in an image. Speeds are in court
units per second of simulated time.
"""

from __future__ import annotations

import math

COURT_WIDTH = 160.0
COURT_HEIGHT = 120.0
WALL_THICKNESS = 4.0  # the top and bottom walls lie just outside the court, drawn in frames

PHYSICS_HZ = 60  # physics frames per simulated second, as the Atari 2600's video frames
DT = 1.0 / PHYSICS_HZ  # the fixed time step of every physics frame, in seconds

BALL_RADIUS = 3.0
SERVE_SPEED = 100.0  # the ball's speed after a serve and after a return off a paddle's centre
EDGE_SPEEDUP = 0.6  # a return off a paddle's very edge is this much faster than off its centre
MAX_BALL_SPEED = SERVE_SPEED * (1.0 + EDGE_SPEEDUP)  # normalises velocities in feature vectors
MAX_RETURN_ANGLE = math.radians(60.0)  # from the horizontal, off a paddle's very edge
MAX_SERVE_ANGLE = math.radians(30.0)  # serves leave within this angle of the horizontal

PADDLE_HALF_WIDTH = 2.0
PADDLE_HALF_HEIGHT = 8.0
PADDLE_SPEED = 150.0  # faster than the ball ever moves vertically, so any ball can be reached
OPPONENT_X = 12.0  # the centre of the left paddle (the CPU or the agent "opponent")
PLAYER_X = COURT_WIDTH - OPPONENT_X  # the centre of the right paddle (the agent "player")
PADDLE_MIN_Y = PADDLE_HALF_HEIGHT  # paddle centres stay within these bounds: on court
PADDLE_MAX_Y = COURT_HEIGHT - PADDLE_HALF_HEIGHT
# Practice: the wall's face stands where the left paddle's face would, so rallies keep their length.
PRACTICE_WALL_X = OPPONENT_X + PADDLE_HALF_WIDTH

STAY, UP, DOWN = 0, 1, 2  # the actions of a paddle
ACTION_MEANINGS = ("stay", "up", "down")
PADDLE_DIRECTIONS = (0.0, -1.0, 1.0)  # y direction of each action (y grows downwards)
PADDLE_REACH = PADDLE_HALF_HEIGHT + BALL_RADIUS  # farthest ball-centre offset that meets a paddle

DEFAULT_POINTS_TO_WIN = 21
DEFAULT_MATCH_MAX_CYCLES = 27_000  # ALE Pong-v5's 108,000-frame limit at 4 frames per decision
DEFAULT_PRACTICE_MAX_CYCLES = 3_000  # the paper practises 3,000 steps after every match
MAX_POINTS = 1_000  # a match past this is a typo: Atari Pong plays to 21
MAX_FRAME_SKIP = 600  # ten seconds of play a decision
