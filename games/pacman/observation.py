"""Observations drawn from the state with numpy (no pygame, no display): pixels and features.

Pixels: a 42 x 75 (height x width) uint8 grayscale image, the paper's size, with one channel last:
shape (42, 75, 1), the layout of Gymnasium's image spaces. The maze is stretched over the image, so
each cell is a box of about (42 / rows) x (75 / columns) pixels. In each box:

==============  ======================================  =====================
thing           shape in its cell box                   gray level
==============  ======================================  =====================
floor           (everything else)                       0
wall            the whole box                           60
pellet          the centre pixel (or 2 x 2 centre)      200
power pellet    a disc of radius 0.42 cell              230
pacman          a disc of radius 0.45 cell              255
ghost i         a dome: round top, square bottom        176, 164, 152, ... (128..176)
scared ghost i  the same dome                           112, 104, 96, ... (80..112)
==============  ======================================  =====================

Features: a float32 grid of shape (rows, columns, 5 + G), channels last as image wrappers expect
(SuperSuit's frame_stack and agent_indicator work on the last axis), G the layout's number of ghost
starts (so that a match and its practice share one space): channel 0 walls, 1 pellets, 2 power
pellets, 3 pacman, 4 .. 3+G ghost i (1 at its cell, scared or not; 0 everywhere for a ghost not in
play), 4+G the scared ghosts (their scared moves left / 40 at their cells, the larger where two
meet). Every value is in [0, 1]. (pacman_v0 put the channels first: (5 + G, rows, columns).)

Directions (``obs_type="directions"``): a float32 vector of 22 values in [0, 1], what lies each
way pacman can move, as the feature extractors of Berkeley's approximate Q-learning read a maze
(nearest food, nearby ghosts). For each direction d in (up, right, down, left), at 5 d + k:

=====  ===================================================================================
k      contents
=====  ===================================================================================
0      1 if the move leaves pacman's cell (no wall in the way), else 0
1      1 / (1 + the maze distance from the cell the move reaches to the nearest pellet)
2      the same for the nearest power pellet
3      the same for the nearest ghost that is not scared
4      the same for the nearest scared ghost
=====  ===================================================================================

Each is 0 where the move is blocked or nothing of its kind is left (every ghost value in
practice). Then 20: the pellets and power pellets left, as a fraction of the maze's; 21: the most
scared moves any ghost has left / 40. Every agent sees pacman's vector.

The two grid drawers keep a per-episode layer of the walls and the pellets not yet eaten, erased as
``state.eaten`` grows, so a frame costs one copy and a few assignments.
"""

from __future__ import annotations

import functools

import numpy as np
from gymnasium import spaces

from .constants import DIRECTIONS, SCARED_MOVES
from .layout import Layout
from .state import PacmanState

PIXEL_SHAPE = (42, 75, 1)  # (height, width, channels)
PACMAN_CHANNEL = 3  # the feature channel with pacman's cell (A2C's grid_centre may centre on it)
FLOOR_GRAY, WALL_GRAY, PELLET_GRAY, POWER_GRAY, PACMAN_GRAY = 0, 60, 200, 230, 255


def _levels(count: int, top: int, step: int, bottom: int) -> tuple[int, ...]:
    if top - step * (count - 1) >= bottom:
        return tuple(top - step * i for i in range(count))
    return tuple(round(level) for level in np.linspace(top, bottom, count))


def ghost_grays(count: int) -> tuple[int, ...]:
    """Ghost i's gray level when not scared: one level per ghost start, 176 down to 128."""
    return _levels(count, 176, 12, 128)


def scared_grays(count: int) -> tuple[int, ...]:
    """Ghost i's gray level while scared, between the walls' and the unscared ghosts'."""
    return _levels(count, 112, 8, 80)


def feature_shape(layout: Layout) -> tuple[int, int, int]:
    """(rows, columns, channels) of the feature grid."""
    return (layout.height, layout.width, 5 + len(layout.ghost_starts))


DIRECTION_FEATURES = 5  # open, pellet, power pellet, ghost, scared ghost: per direction
DIRECTIONS_SHAPE = (len(DIRECTIONS) * DIRECTION_FEATURES + 2,)


def observation_space(obs_type: str, layout: Layout) -> spaces.Box:
    """An agent's space: the (42, 75, 1) uint8 image, the layout's feature grid in [0, 1], or the
    22 direction features in [0, 1]."""
    if obs_type == "pixels":
        return spaces.Box(0, 255, PIXEL_SHAPE, dtype=np.uint8)
    if obs_type == "directions":
        return spaces.Box(0.0, 1.0, DIRECTIONS_SHAPE, dtype=np.float32)
    return spaces.Box(0.0, 1.0, feature_shape(layout), dtype=np.float32)


class _Shapes:
    """Flat pixel indices of each shape in each cell's box of the 42 x 75 image."""

    def __init__(self, layout: Layout) -> None:
        height, width, _ = PIXEL_SHAPE
        row_edges = np.round(np.linspace(0, height, layout.height + 1)).astype(int)
        column_edges = np.round(np.linspace(0, width, layout.width + 1)).astype(int)
        self.wall: list[np.ndarray] = []
        self.pellet: list[np.ndarray] = []
        self.power_pellet: list[np.ndarray] = []
        self.pacman: list[np.ndarray] = []
        self.ghost: list[np.ndarray] = []
        for cell in range(layout.cells):
            row, column = layout.position(cell)
            top, bottom = row_edges[row], row_edges[row + 1]
            left, right = column_edges[column], column_edges[column + 1]
            ys, xs = np.mgrid[top:bottom, left:right]
            # Pixel centres in the box's own coordinates, 0..1 across, centred on 0.
            u = (ys + 0.5 - top) / (bottom - top) - 0.5
            v = (xs + 0.5 - left) / (right - left) - 0.5
            flat = (ys * width + xs).ravel()
            radius = np.hypot(u, v).ravel()
            self.wall.append(flat)
            self.pellet.append(flat[((np.abs(u) <= 0.17) & (np.abs(v) <= 0.17)).ravel()])
            self.power_pellet.append(flat[radius <= 0.42])
            self.pacman.append(flat[radius <= 0.45])
            self.ghost.append(flat[(radius <= 0.45) | (u >= 0).ravel()])


@functools.lru_cache(maxsize=32)
def _pixel_tables(layout: Layout) -> tuple[_Shapes, np.ndarray]:
    """The shapes, and the first frame of an episode without its agents (walls and pellets)."""
    shapes = _Shapes(layout)
    start = np.full(PIXEL_SHAPE[0] * PIXEL_SHAPE[1], FLOOR_GRAY, dtype=np.uint8)
    for wall in np.flatnonzero(layout.walls).tolist():
        start[shapes.wall[wall]] = WALL_GRAY
    for cell in layout.pellets:
        start[shapes.pellet[cell]] = PELLET_GRAY
    for cell in layout.power_pellets:
        start[shapes.power_pellet[cell]] = POWER_GRAY
    start.setflags(write=False)
    return shapes, start


class _EatenLayer:
    """The maze as drawn at the start with every eaten pellet erased, kept up to date per state.

    A state's ``eaten`` list only grows within an episode, so each draw erases just the cells
    eaten since the last one; a new state (a reset) starts again from the start image.
    """

    def __init__(self, start: np.ndarray) -> None:
        self._start = start
        self._state: PacmanState | None = None
        self._layer = start.copy()
        self._erased = 0

    def _erase(self, layer: np.ndarray, cell: int) -> None:
        raise NotImplementedError

    def _current_layer(self, state: PacmanState) -> np.ndarray:
        """A copy of the layer for ``state``, to draw the moving agents on."""
        if state is not self._state or len(state.eaten) < self._erased:
            self._state = state
            self._layer = self._start.copy()
            self._erased = 0
        layer = self._layer
        for cell in state.eaten[self._erased :]:
            self._erase(layer, cell)
        self._erased = len(state.eaten)
        return layer.copy()


class PixelDrawer(_EatenLayer):
    """Draws the 42 x 75 grayscale observation of a state."""

    def __init__(self, layout: Layout) -> None:
        self._shapes, start = _pixel_tables(layout)
        self._ghost_grays = ghost_grays(len(layout.ghost_starts))
        self._scared_grays = scared_grays(len(layout.ghost_starts))
        super().__init__(start)

    def _erase(self, layer: np.ndarray, cell: int) -> None:
        layer[self._shapes.wall[cell]] = FLOOR_GRAY

    def draw(self, state: PacmanState, agent: str) -> np.ndarray:
        """A new (42, 75, 1) uint8 array; every agent sees the same maze, so ``agent`` is not read
        (and PacmanGame draws once per state)."""
        shapes = self._shapes
        frame = self._current_layer(state)
        ghost_shapes = shapes.ghost
        for index, cell in enumerate(state.ghosts):
            gray = self._scared_grays[index] if state.scared[index] else self._ghost_grays[index]
            frame[ghost_shapes[cell]] = gray
        frame[shapes.pacman[state.pacman]] = PACMAN_GRAY
        return frame.reshape(PIXEL_SHAPE)


class FeatureDrawer(_EatenLayer):
    """Encodes a state as the (rows, columns, 5 + G) float32 feature grid.

    The layer is kept flat: channel k of cell c is entry ``c * channels + k``.
    """

    def __init__(self, layout: Layout) -> None:
        self.shape = feature_shape(layout)
        self._channels = channels = self.shape[2]
        start = np.zeros(self.shape, dtype=np.float32)
        start[..., 0] = layout.walls
        by_cell = start.reshape(layout.cells, channels)
        by_cell[list(layout.pellets), 1] = 1.0
        by_cell[list(layout.power_pellets), 2] = 1.0
        self._scared_channel = 4 + len(layout.ghost_starts)
        super().__init__(start.ravel())

    def _erase(self, layer: np.ndarray, cell: int) -> None:
        at = cell * self._channels
        layer[at + 1] = 0.0  # a pellet
        layer[at + 2] = 0.0  # or a power pellet

    def draw(self, state: PacmanState, agent: str) -> np.ndarray:
        """A new float32 array of ``self.shape``; every agent sees the same grid, so ``agent`` is
        not read."""
        channels = self._channels
        frame = self._current_layer(state)
        frame[state.pacman * channels + PACMAN_CHANNEL] = 1.0
        scared_channel = self._scared_channel
        for index, cell in enumerate(state.ghosts):
            frame[cell * channels + 4 + index] = 1.0
            scared = state.scared[index]
            if scared:
                at = cell * channels + scared_channel
                frame[at] = max(frame[at], scared / SCARED_MOVES)
        return frame.reshape(self.shape)


class DirectionDrawer:
    """Encodes a state as the 22 direction features (the module docstring).

    A draw is a few lookups in tables kept across draws, each the same numbers as the maze
    distances it stands for: per cell pacman stands on, where its four moves lead and the
    distance rows from there; per cell reached, every cell in order of maze distance, so that the
    nearest pellet is the first in that order still holding one (or, with few pellets left, the
    least of their distances); and per cell pacman stands on, the open, pellet and power-pellet
    values, kept until a pellet is eaten or the episode changes. Only the ghosts are read anew.
    """

    ROWS_KEPT = 1024  # cells pacman stood on, whose moves are kept
    ORDER_ENTRIES_KEPT = 2_000_000  # cells kept in distance orders, over every cell reached
    FEW_PELLETS = 16  # at most this many left: the least of their distances beats a scan

    def __init__(self, layout: Layout) -> None:
        self.layout = layout
        self.shape = DIRECTIONS_SHAPE
        self._total = max(1, len(layout.pellets) + len(layout.power_pellets))
        self._moves: dict[int, list[tuple[int, ...] | None]] = {}
        self._orders: dict[int, tuple[int, ...]] = {}
        self._orders_kept = max(16, self.ORDER_ENTRIES_KEPT // max(1, layout.cells))
        # The state, and its eaten count, that the kept pellet values were made for.
        self._state: PacmanState | None = None
        self._eaten = 0
        self._still: dict[int, list[tuple[list[float], tuple[int, ...]] | None]] = {}

    def _rows(self, cell: int) -> list[tuple[int, ...] | None]:
        """Per direction, the maze distances from the cell the move reaches (None: a wall)."""
        rows = self._moves.get(cell)
        if rows is None:
            if len(self._moves) >= self.ROWS_KEPT:
                self._moves.pop(next(iter(self._moves)))
            reached = [self.layout.step[cell][direction] for direction in DIRECTIONS]
            rows = [None if to == cell else self.layout.distance[to] for to in reached]
            self._moves[cell] = rows
        return rows

    def _nearest(self, cell: int, row: tuple[int, ...], pellets: set[int]) -> int:
        """The maze distance from ``cell`` (its distances ``row``) to the nearest of ``pellets``."""
        if len(pellets) <= self.FEW_PELLETS:
            return min(row[other] for other in pellets)
        order = self._orders.get(cell)
        if order is None:
            if len(self._orders) >= self._orders_kept:
                self._orders.pop(next(iter(self._orders)))
            order = self._orders[cell] = tuple(sorted(range(len(row)), key=row.__getitem__))
        for other in order:
            if other in pellets:
                return row[other]
        raise AssertionError("a pellet is left, so the order over every cell holds it")

    def _pellet_values(
        self, state: PacmanState
    ) -> list[tuple[list[float], tuple[int, ...]] | None]:
        """Per direction from pacman's cell: its open, pellet and power-pellet values and its
        distance row (None: a wall), for the pellets ``state`` holds now."""
        if state is not self._state or len(state.eaten) != self._eaten:
            self._state, self._eaten = state, len(state.eaten)
            self._still.clear()
        cell = state.pacman
        still = self._still.get(cell)
        if still is None:
            pellets, power = state.pellets, state.power_pellets
            still = []
            for direction, row in zip(DIRECTIONS, self._rows(cell), strict=True):
                if row is None:
                    still.append(None)
                    continue
                to = self.layout.step[cell][direction]
                pellet = 1.0 / (1.0 + self._nearest(to, row, pellets)) if pellets else 0.0
                nearest_power = 1.0 / (1.0 + min(row[c] for c in power)) if power else 0.0
                still.append(([1.0, pellet, nearest_power], row))
            self._still[cell] = still
        return still

    def draw(self, state: PacmanState, agent: str) -> np.ndarray:
        """A new float32 array of 22; every agent sees pacman's, so ``agent`` is not read."""
        ghosts: list[int] = []
        scared: list[int] = []
        for cell, moves in zip(state.ghosts, state.scared, strict=True):
            (scared if moves else ghosts).append(cell)
        values: list[float] = []
        for still in self._pellet_values(state):
            if still is None:
                values += (0.0,) * DIRECTION_FEATURES  # a wall: nothing lies this way
                continue
            fixed, row = still
            values += fixed
            values.append(1.0 / (1.0 + min([row[c] for c in ghosts])) if ghosts else 0.0)
            values.append(1.0 / (1.0 + min([row[c] for c in scared])) if scared else 0.0)
        values.append((len(state.pellets) + len(state.power_pellets)) / self._total)
        values.append(max(state.scared, default=0) / SCARED_MOVES)
        return np.array(values, dtype=np.float32)


def pellets_eaten(obs: np.ndarray, next_obs: np.ndarray) -> np.ndarray:
    """[T] the pellets and power pellets each step eats (feature grids ``obs`` -> ``next_obs``,
    [T, rows, columns, channels] each): the drop in the pellet channels' sums. PacMan's oracle
    practice reward: pellets are what a match scores, and the ghostless maze shows them."""
    if obs.ndim != 4 or obs.shape[-1] < 5:
        raise ValueError(
            f"PacMan's pellets are read from feature grids [T, rows, columns, channels], not "
            f"{list(obs.shape)}"
        )
    before = obs[..., 1:3].reshape(len(obs), -1).sum(1)
    after = next_obs[..., 1:3].reshape(len(next_obs), -1).sum(1)
    return (before - after).round().astype(np.float32)
