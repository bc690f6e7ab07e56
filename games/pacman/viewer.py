"""Colour frames for render_mode "rgb_array" and "human", drawn with pygame (imported late).

Blue-outlined walls, cream pellets, large power pellets, a yellow pacman with its mouth towards its
last move, ghosts in red, pink, cyan and orange (blue while scared, flashing white in their last
8 scared moves), and a status line with the score, the pellets left and the step.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

from ..render import font, import_pygame, surface_to_rgb
from .constants import DELTAS, DIRECTIONS, STOP
from .layout import Layout
from .state import PacmanState

CELL = 24  # pixels per maze cell
STATUS_HEIGHT = 22  # pixels of the status line under the maze
BACKGROUND = (0, 0, 0)
WALL_FILL = (10, 10, 70)
WALL_EDGE = (50, 90, 255)
PELLET = (255, 225, 190)
PACMAN = (255, 230, 0)
GHOST_COLOURS = ((235, 40, 40), (255, 150, 210), (0, 225, 230), (255, 165, 40))
SCARED = (40, 60, 255)
SCARED_FLASH = (235, 235, 255)
TEXT = (230, 230, 230)
# The on-screen angle (counter-clockwise from east) pacman's mouth opens to; STOP faces east.
FACING_ANGLE = (math.pi / 2, 0.0, -math.pi / 2, math.pi, 0.0)


def frame_size(layout: Layout) -> tuple[int, int]:
    """(height, width) of a colour frame."""
    return layout.height * CELL + STATUS_HEIGHT, layout.width * CELL


@functools.lru_cache(maxsize=8)
def _maze_surface(layout: Layout) -> Any:
    """The walls, drawn once per layout."""
    pygame = import_pygame()
    height, width = frame_size(layout)
    surface = pygame.Surface((width, height))
    surface.fill(BACKGROUND)
    walls = layout.walls
    for row, column in zip(*np.nonzero(walls), strict=True):
        x, y = int(column) * CELL, int(row) * CELL
        pygame.draw.rect(surface, WALL_FILL, (x, y, CELL, CELL))
        for direction, (d_row, d_column) in zip(DIRECTIONS, DELTAS, strict=True):
            to_row, to_column = row + d_row, column + d_column
            inside = 0 <= to_row < layout.height and 0 <= to_column < layout.width
            if inside and not walls[to_row, to_column]:
                _edge(pygame, surface, x, y, direction)
    return surface


def _edge(pygame: Any, surface: Any, x: int, y: int, direction: int) -> None:
    """A bright line along the side of a wall cell that faces open floor."""
    last = CELL - 2
    ends = {
        0: ((x, y + 1), (x + last + 1, y + 1)),
        1: ((x + last, y), (x + last, y + last + 1)),
        2: ((x, y + last), (x + last + 1, y + last)),
        3: ((x + 1, y), (x + 1, y + last + 1)),
    }[direction]
    pygame.draw.line(surface, WALL_EDGE, *ends, 3)


def _centre(layout: Layout, cell: int) -> tuple[int, int]:
    row, column = layout.position(cell)
    return column * CELL + CELL // 2, row * CELL + CELL // 2


def _draw_pacman(pygame: Any, surface: Any, state: PacmanState) -> None:
    x, y = _centre(state.layout, state.pacman)
    radius = CELL // 2 - 2
    pygame.draw.circle(surface, PACMAN, (x, y), radius)
    if state.pacman_moves % 2 == 0:
        return  # mouth closed on every other move, as the arcade chomp
    facing = FACING_ANGLE[state.pacman_facing]
    opening = math.radians(35)
    points: list[tuple[float, float]] = [(x, y)]
    for angle in (facing - opening, facing, facing + opening):
        points.append((x + (radius + 2) * math.cos(angle), y - (radius + 2) * math.sin(angle)))
    pygame.draw.polygon(surface, BACKGROUND, points)


def _draw_ghost(pygame: Any, surface: Any, state: PacmanState, index: int) -> None:
    cell = state.ghosts[index]
    x, y = _centre(state.layout, cell)
    radius = CELL // 2 - 2
    scared = state.scared[index]
    if scared:
        colour = SCARED_FLASH if scared <= 8 and scared % 2 else SCARED
    else:
        colour = GHOST_COLOURS[index % len(GHOST_COLOURS)]
    pygame.draw.circle(surface, colour, (x, y - 1), radius)
    pygame.draw.rect(surface, colour, (x - radius, y - 1, 2 * radius + 1, radius))
    foot = (2 * radius + 1) / 3
    bottom = y + radius
    for k in range(3):
        left = x - radius + k * foot
        points = [(left, bottom - 1), (left + foot, bottom - 1), (left + foot / 2, bottom + 3)]
        pygame.draw.polygon(surface, colour, points)
    direction = state.ghost_directions[index]
    d_row, d_column = DELTAS[direction] if direction != STOP else (0, 0)
    for side in (-1, 1):
        eye = (x + side * radius // 2, y - 3)
        pygame.draw.circle(surface, (255, 255, 255), eye, 4)
        pupil_colour = (255, 40, 40) if scared else (30, 30, 160)
        pygame.draw.circle(surface, pupil_colour, (eye[0] + 2 * d_column, eye[1] + 2 * d_row), 2)


def draw_frame(state: PacmanState, status: str) -> np.ndarray:
    """An H x W x 3 uint8 colour frame of the state, with ``status`` written under the maze."""
    pygame = import_pygame()
    layout = state.layout
    surface = _maze_surface(layout).copy()
    for cell in state.pellets:
        pygame.draw.circle(surface, PELLET, _centre(layout, cell), 3)
    for cell in state.power_pellets:
        pygame.draw.circle(surface, PELLET, _centre(layout, cell), 7)
    _draw_pacman(pygame, surface, state)
    for index in range(len(state.ghosts)):
        _draw_ghost(pygame, surface, state, index)
    text = font(22).render(status, True, TEXT)
    surface.blit(text, (6, layout.height * CELL + (STATUS_HEIGHT - text.get_height()) // 2 + 1))
    return surface_to_rgb(surface)
