"""Pong's colour frames for render_mode "rgb_array" and "human": pygame draws, and only here.

The game imports this module only when a frame is asked for.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..render import font, import_pygame, surface_to_rgb
from .constants import (
    BALL_RADIUS,
    COURT_HEIGHT,
    COURT_WIDTH,
    OPPONENT_X,
    PADDLE_HALF_HEIGHT,
    PADDLE_HALF_WIDTH,
    PLAYER_X,
    PRACTICE_WALL_X,
    WALL_THICKNESS,
)
from .state import PongConfig, PongState

SCALE = 4  # screen pixels per court unit
FRAME_WIDTH = int(COURT_WIDTH * SCALE)
FRAME_HEIGHT = int((COURT_HEIGHT + 2 * WALL_THICKNESS) * SCALE)

# Atari Pong's palette: a brown court, white walls and ball, an orange CPU and a green player.
COURT_COLOUR = (144, 72, 17)
WALL_COLOUR = (236, 236, 236)
LINE_COLOUR = (190, 120, 70)
BALL_COLOUR = (236, 236, 236)
PLAYER_COLOUR = (92, 186, 92)
OPPONENT_COLOUR = (213, 130, 74)
TEXT_COLOUR = (236, 236, 236)


def _screen_y(y: float) -> float:
    return (y + WALL_THICKNESS) * SCALE


def draw_frame(state: PongState, config: PongConfig) -> np.ndarray:
    """The scene in colour, FRAME_HEIGHT x FRAME_WIDTH x 3 uint8, with the score or, in
    practice, the counts of hits and misses."""
    pygame = import_pygame()
    surface = pygame.Surface((FRAME_WIDTH, FRAME_HEIGHT))
    surface.fill(COURT_COLOUR)
    wall = int(WALL_THICKNESS * SCALE)
    pygame.draw.rect(surface, WALL_COLOUR, (0, 0, FRAME_WIDTH, wall))
    pygame.draw.rect(surface, WALL_COLOUR, (0, FRAME_HEIGHT - wall, FRAME_WIDTH, wall))
    for y in range(wall, FRAME_HEIGHT - wall, 4 * SCALE):  # a dashed centre line
        pygame.draw.rect(surface, LINE_COLOUR, (FRAME_WIDTH // 2 - 1, y, 2, 2 * SCALE))
    _paddle(pygame, surface, PLAYER_X, state.player_y, PLAYER_COLOUR)
    if config.variant == "practice":
        left = (PRACTICE_WALL_X - WALL_THICKNESS) * SCALE
        pygame.draw.rect(surface, WALL_COLOUR, (left, 0, WALL_THICKNESS * SCALE, FRAME_HEIGHT))
        text = f"practice   hits {state.player_hits}   misses {state.opponent_score}"
        label = font(28).render(text, True, TEXT_COLOUR)
        surface.blit(label, ((FRAME_WIDTH - label.get_width()) // 2, wall + 8))
    else:
        _paddle(pygame, surface, OPPONENT_X, state.opponent_y, OPPONENT_COLOUR)
        score_font = font(64)
        for score, colour, centre in (
            (state.opponent_score, OPPONENT_COLOUR, FRAME_WIDTH // 4),
            (state.player_score, PLAYER_COLOUR, 3 * FRAME_WIDTH // 4),
        ):
            label = score_font.render(str(score), True, colour)
            surface.blit(label, (centre - label.get_width() // 2, wall + 6))
    ball_centre = (state.ball_x * SCALE, _screen_y(state.ball_y))
    pygame.draw.circle(surface, BALL_COLOUR, ball_centre, BALL_RADIUS * SCALE)
    return surface_to_rgb(surface)


def _paddle(pygame: Any, surface: Any, x: float, y: float, colour: tuple[int, int, int]) -> None:
    rect = (
        (x - PADDLE_HALF_WIDTH) * SCALE,
        _screen_y(y - PADDLE_HALF_HEIGHT),
        2 * PADDLE_HALF_WIDTH * SCALE,
        2 * PADDLE_HALF_HEIGHT * SCALE,
    )
    pygame.draw.rect(surface, colour, rect)
