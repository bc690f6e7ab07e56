"""PacMan mazes: the Berkeley text legend, a parser that validates it, and the tables moves use.

A layout is a text file, one line per maze row, in the legend of the Berkeley (CS188) PacMan:

=====  ============================================================================
char   cell
=====  ============================================================================
``%``  wall
``.``  pellet
``o``  power pellet
``P``  pacman's start (exactly one)
``G``  a ghost start (ghost_0 is the first in reading order, ghost_1 the next, ...)
space  empty floor
=====  ============================================================================

Every row has the same width; the grid's edge counts as wall, so no border is required. Every
pellet, power pellet and ghost start must be reachable from pacman's start. :func:`load_layout`
raises :class:`LayoutError` naming the file, the line and the column of the first problem.

Cells are flat indices ``row * width + column``; directions are ``UP, RIGHT, DOWN, LEFT`` (0..3,
clockwise) and ``STOP`` (4), as constants.py defines them. Everything a move needs is precomputed
here once per layout, so the rules and the ghost policies only look values up.
"""

from __future__ import annotations

import functools
import os
from collections import OrderedDict, deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .constants import DELTAS, DIRECTIONS, REVERSE, STOP

LEGEND = {
    "%": "wall",
    ".": "pellet",
    "o": "power pellet",
    "P": "pacman start",
    "G": "ghost start",
    " ": "empty floor",
}
LAYOUT_DIR = Path(__file__).with_name("layouts")
UNREACHABLE = 1 << 20  # the maze distance between cells that no path joins
# The largest layout: Berkeley's biggest is 40 x 20; past this, loading and play slow down for
# no study's sake. A row of maze distances costs cells x 8 bytes; this many are kept.
MAX_HEIGHT = MAX_WIDTH = 100
ROWS_KEPT = 2048
MAX_FILE_BYTES = 2 * (MAX_WIDTH + 2) * MAX_HEIGHT  # room for \r\n line ends


class LayoutError(ValueError):
    """A layout that cannot be played; the message names the problem, its line and column."""


def registered_layouts() -> dict[str, Path]:
    """The layouts shipped with the game, by name (the file name without ``.txt``)."""
    return {path.stem: path for path in sorted(LAYOUT_DIR.glob("*.txt"))}


@dataclass(frozen=True, eq=False)
class Layout:
    """A validated maze and the lookup tables derived from it (all read-only).

    Compared and hashed by identity: :func:`load_layout` caches one object per layout text.
    """

    name: str  # the registered name, or the path of the file it was read from
    height: int  # rows
    width: int  # columns
    walls: np.ndarray  # bool (height, width): True on walls
    pellets: tuple[int, ...]  # cells holding a pellet at the start, in reading order
    power_pellets: tuple[int, ...]  # cells holding a power pellet at the start
    pacman_start: int  # pacman's start cell
    ghost_starts: tuple[int, ...]  # ghost i's start cell, in reading order
    # step[cell][direction]: the cell a move in that direction reaches (the cell itself when a wall
    # is in the way, and for STOP)
    step: tuple[tuple[int, ...], ...]
    # open_directions[cell]: the directions out of cell that do not hit a wall
    open_directions: tuple[tuple[int, ...], ...]
    # ghost_moves[cell][last_direction]: a ghost's legal directions: open ones, never STOP, and not
    # the reverse of its last move unless that is the only way out (a dead end)
    ghost_moves: tuple[tuple[tuple[int, ...], ...], ...]
    # ghost_resolved[cell][last_direction][action]: the direction a ghost actually moves; an
    # illegal action turns clockwise (up, right, down, left) to the first legal direction
    ghost_resolved: tuple[tuple[tuple[int, ...], ...], ...]
    # distance[a][b]: the maze distance (fewest moves) between open cells a and b; UNREACHABLE
    # when no path joins them or either is a wall (MazeDistances: rows made as they are asked for)
    distance: MazeDistances
    row: tuple[int, ...]  # row[cell]
    column: tuple[int, ...]  # column[cell]

    @property
    def cells(self) -> int:
        return self.height * self.width

    def position(self, cell: int) -> tuple[int, int]:
        """(row, column) of a cell."""
        return divmod(cell, self.width)

    def is_dead_end(self, cell: int) -> bool:
        """Whether a single direction leads out of ``cell``."""
        return len(self.open_directions[cell]) == 1

    def manhattan(self, a: int, b: int) -> int:
        return abs(self.row[a] - self.row[b]) + abs(self.column[a] - self.column[b])


def load_layout(layout: str | os.PathLike[str]) -> Layout:
    """A registered layout by name ("medium", "small") or a layout file by path."""
    if not isinstance(layout, str | os.PathLike):
        raise TypeError(
            f"layout={layout!r} is not allowed; give a layout name "
            f"({', '.join(registered_layouts())}) or the path of a layout file"
        )
    known = registered_layouts()
    if isinstance(layout, str) and layout in known:
        return _parse_cached(known[layout].read_text(), layout)
    path = Path(layout)
    if not path.is_file():
        raise ValueError(
            f"layout={str(layout)!r} is neither a registered layout "
            f"({', '.join(known)}) nor an existing layout file"
        )
    if path.stat().st_size > MAX_FILE_BYTES:  # never read a huge file to find it is too large
        raise LayoutError(
            f"{path}: {path.stat().st_size:,} bytes; a layout of at most {MAX_WIDTH} x "
            f"{MAX_HEIGHT} cells is under {MAX_FILE_BYTES:,}"
        )
    try:
        text = path.read_text()
    except UnicodeDecodeError as error:
        raise LayoutError(f"{path}: not a text file ({error})") from None
    return _parse_cached(text, str(path))


@functools.lru_cache(maxsize=32)
def _parse_cached(text: str, source: str) -> Layout:
    return parse_layout(text, source)


def parse_layout(text: str, source: str = "<layout>") -> Layout:
    """Validate a layout text (see the module docstring) and build its tables."""
    lines = text.replace("\r\n", "\n").split("\n")
    while lines and lines[-1] == "":
        lines.pop()
    if not lines:
        raise LayoutError(f"{source}: the layout is empty")
    width = len(lines[0])
    if len(lines) > MAX_HEIGHT or width > MAX_WIDTH:  # before any per-cell work
        raise LayoutError(
            f"{source}: the layout is {width} wide and {len(lines)} high; at most {MAX_WIDTH} x "
            f"{MAX_HEIGHT} cells are allowed"
        )
    for number, line in enumerate(lines, start=1):
        if len(line) != width:
            raise LayoutError(
                f"{source}, line {number}: the row has {len(line)} characters but line 1 has "
                f"{width}; every row of a layout must have the same width"
            )
        for column, char in enumerate(line, start=1):
            if char not in LEGEND:
                legend = ", ".join(f"{key!r} {name}" for key, name in LEGEND.items())
                raise LayoutError(
                    f"{source}, line {number}, column {column}: unknown character {char!r}; "
                    f"the legend is {legend}"
                )
    height = len(lines)
    grid = "".join(lines)

    def where(cell: int) -> str:
        row, column = divmod(cell, width)
        return f"line {row + 1}, column {column + 1}"

    starts = [cell for cell, char in enumerate(grid) if char == "P"]
    if not starts:
        raise LayoutError(f"{source}: no pacman start 'P' in any of its {height} lines")
    if len(starts) > 1:
        raise LayoutError(
            f"{source}, {where(starts[1])}: a second pacman start 'P' (the first is at "
            f"{where(starts[0])}); a layout has exactly one"
        )
    pellets = tuple(cell for cell, char in enumerate(grid) if char == ".")
    if not pellets:
        raise LayoutError(f"{source}: no pellets '.'; a match is won by eating every pellet")

    walls = np.array([char == "%" for char in grid], dtype=bool).reshape(height, width)
    walls.setflags(write=False)
    step = _step_table(walls)
    reachable = _distances_from(starts[0], step)
    for cell, char in enumerate(grid):
        if char in ".oG" and reachable[cell] == UNREACHABLE:
            raise LayoutError(
                f"{source}, {where(cell)}: no path from pacman's start ({where(starts[0])}) "
                f"reaches this {LEGEND[char]}"
            )
    open_directions = tuple(
        tuple(d for d in DIRECTIONS if step[cell][d] != cell) for cell in range(len(grid))
    )
    ghost_moves = tuple(_ghost_moves(open_directions[cell]) for cell in range(len(grid)))
    ghost_resolved = tuple(
        tuple(_resolve(moves) for moves in ghost_moves[cell]) for cell in range(len(grid))
    )
    distance = MazeDistances(step, walls)
    return Layout(
        name=source,
        height=height,
        width=width,
        walls=walls,
        pellets=pellets,
        power_pellets=tuple(cell for cell, char in enumerate(grid) if char == "o"),
        pacman_start=starts[0],
        ghost_starts=tuple(cell for cell, char in enumerate(grid) if char == "G"),
        step=step,
        open_directions=open_directions,
        ghost_moves=ghost_moves,
        ghost_resolved=ghost_resolved,
        distance=distance,
        row=tuple(cell // width for cell in range(len(grid))),
        column=tuple(cell % width for cell in range(len(grid))),
    )


class MazeDistances:
    """``distances[a][b]``: maze distances, each row a breadth-first search from ``a`` made when
    first asked for, the latest ROWS_KEPT kept: a large maze costs memory for the rows its games
    use (scripted policies ask from pacman's cells), not for cells squared up front."""

    def __init__(self, step: tuple[tuple[int, ...], ...], walls: np.ndarray) -> None:
        self._step = step
        self._walls = walls.reshape(-1)
        self._rows: OrderedDict[int, tuple[int, ...]] = OrderedDict()

    def __len__(self) -> int:
        return len(self._step)

    def __getitem__(self, cell: int) -> tuple[int, ...]:
        row = self._rows.get(cell)
        if row is None:
            if not 0 <= cell < len(self._step):
                raise IndexError(f"cell {cell} is not in a maze of {len(self._step)} cells")
            row = (
                (UNREACHABLE,) * len(self._step)
                if self._walls[cell]
                else _distances_from(cell, self._step)
            )
            self._rows[cell] = row
            if len(self._rows) > ROWS_KEPT:
                self._rows.popitem(last=False)
        else:
            self._rows.move_to_end(cell)
        return row


def _step_table(walls: np.ndarray) -> tuple[tuple[int, ...], ...]:
    height, width = walls.shape
    table = []
    for cell in range(height * width):
        row, column = divmod(cell, width)
        targets = []
        for d_row, d_column in DELTAS:
            to_row, to_column = row + d_row, column + d_column
            inside = 0 <= to_row < height and 0 <= to_column < width
            blocked = walls[row, column] or not inside or walls[to_row, to_column]
            targets.append(cell if blocked else to_row * width + to_column)
        table.append((*targets, cell))  # STOP stays
    return tuple(table)


def _distances_from(source: int, step: tuple[tuple[int, ...], ...]) -> tuple[int, ...]:
    """Breadth-first maze distances from ``source`` to every cell."""
    distance = [UNREACHABLE] * len(step)
    distance[source] = 0
    frontier = deque([source])
    while frontier:
        cell = frontier.popleft()
        next_distance = distance[cell] + 1
        for target in step[cell][:4]:
            if distance[target] > next_distance:
                distance[target] = next_distance
                frontier.append(target)
    return tuple(distance)


def _ghost_moves(open_directions: tuple[int, ...]) -> tuple[tuple[int, ...], ...]:
    """A ghost's legal directions after each possible last direction (STOP included)."""
    moves = []
    for last in (*DIRECTIONS, STOP):
        forward = tuple(d for d in open_directions if d != REVERSE[last])
        moves.append(forward or open_directions)  # only at a dead end may a ghost reverse
    return tuple(moves)


def _resolve(legal: tuple[int, ...]) -> tuple[int, ...]:
    """For each action 0..3, the first legal direction turning clockwise from it."""
    if not legal:  # a wall cell or a sealed pocket: no ghost is ever there
        return (STOP,) * 4
    return tuple(
        next(d for d in ((action + turn) % 4 for turn in range(4)) if d in legal)
        for action in DIRECTIONS
    )
