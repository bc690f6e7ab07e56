"""PacMan layouts: the shipped mazes, the move tables, and clear errors for malformed files."""

from __future__ import annotations

from collections import deque
from pathlib import Path

import numpy as np
import pytest

from practice_bench.games import pacman_v1
from practice_bench.games.pacman.constants import DIRECTIONS, REVERSE, STOP
from practice_bench.games.pacman.layout import (
    UNREACHABLE,
    LayoutError,
    load_layout,
    parse_layout,
    registered_layouts,
)

from .pacman_helpers import DOWN, LEFT, RIGHT, UP, cell_of


def test_the_medium_maze_is_classic_sized_with_two_ghosts_and_two_power_pellets() -> None:
    layout = load_layout("medium")
    assert (layout.width, layout.height) == (20, 11)
    assert len(layout.ghost_starts) == 2
    assert len(layout.power_pellets) == 2
    assert len(layout.pellets) == 99
    assert layout.position(layout.pacman_start) == (9, 9)


def test_the_small_maze_and_every_registered_layout_load() -> None:
    assert set(registered_layouts()) >= {"medium", "small"}
    small = load_layout("small")
    assert (small.width, small.height) == (13, 7)
    assert len(small.ghost_starts) == 2 and len(small.power_pellets) == 2
    for name in registered_layouts():
        assert load_layout(name).name == name
    assert load_layout("medium") is load_layout("medium"), "parsed once, then cached"


@pytest.mark.parametrize("name", ["medium", "small"])
def test_ghosts_start_far_enough_that_four_cycles_cannot_end_a_match(name: str) -> None:
    layout = load_layout(name)
    # Pacman and a ghost close in by at most 2 cells a cycle; PettingZoo's max_cycles_test plays 4.
    assert min(layout.distance[layout.pacman_start][g] for g in layout.ghost_starts) >= 9


def bfs(layout, source: int) -> list[int]:
    distance = [UNREACHABLE] * layout.cells
    distance[source] = 0
    queue = deque([source])
    while queue:
        cell = queue.popleft()
        row, column = layout.position(cell)
        for d_row, d_column in ((-1, 0), (1, 0), (0, -1), (0, 1)):
            r, c = row + d_row, column + d_column
            if 0 <= r < layout.height and 0 <= c < layout.width and not layout.walls[r, c]:
                target = r * layout.width + c
                if distance[target] == UNREACHABLE:
                    distance[target] = distance[cell] + 1
                    queue.append(target)
    return distance


@pytest.mark.parametrize("name", ["medium", "small"])
def test_maze_distances_are_shortest_paths_and_never_beat_manhattan(name: str) -> None:
    layout = load_layout(name)
    floor = [cell for cell in range(layout.cells) if not layout.walls.flat[cell]]
    for source in floor:
        assert list(layout.distance[source]) == bfs(layout, source)
        for target in floor:
            assert layout.distance[source][target] >= layout.manhattan(source, target)
    # By hand on "medium": from pacman's start up the left-centre column into the ghost house.
    medium = load_layout("medium")
    assert medium.distance[medium.pacman_start][medium.ghost_starts[0]] == 15


@pytest.mark.parametrize("name", ["medium", "small"])
def test_ghost_moves_never_stop_and_reverse_only_at_dead_ends(name: str) -> None:
    layout = load_layout(name)
    dead_ends = 0
    for cell in range(layout.cells):
        if layout.walls.flat[cell]:
            continue
        open_directions = layout.open_directions[cell]
        dead_ends += len(open_directions) == 1
        assert layout.ghost_moves[cell][STOP] == open_directions  # at a start: any open way
        for last in DIRECTIONS:
            moves = layout.ghost_moves[cell][last]
            assert moves and STOP not in moves
            assert set(moves) <= set(open_directions)
            if REVERSE[last] in moves:
                assert len(open_directions) == 1, "reversing is for dead ends only"
            resolved = layout.ghost_resolved[cell][last]
            for action in DIRECTIONS:
                expected = next(
                    (action + turn) % 4 for turn in range(4) if (action + turn) % 4 in moves
                )
                assert resolved[action] == expected
    assert name != "medium" or dead_ends == 2  # the two ghost-house corners


def test_the_grid_edge_is_a_wall_and_illegal_ghost_actions_turn_clockwise() -> None:
    layout = parse_layout("P.  \n%%% ")  # no border at all
    start = layout.pacman_start
    assert layout.step[start][UP] == start and layout.step[start][LEFT] == start
    assert layout.step[start][RIGHT] == start + 1
    corridor = cell_of(layout, 0, 2)
    # Moving right along the top row at (0, 2): up is the edge, left a reversal, so "up" turns
    # clockwise to right, and "left" turns on to up (edge), then right.
    assert layout.ghost_moves[corridor][RIGHT] == (RIGHT,)
    assert layout.ghost_resolved[corridor][RIGHT] == (RIGHT, RIGHT, RIGHT, RIGHT)
    corner = cell_of(layout, 0, 3)
    assert layout.ghost_moves[corner][RIGHT] == (DOWN,)


def test_windows_line_endings_and_trailing_blank_lines_are_accepted() -> None:
    layout = parse_layout("%%%%\r\n%P.%\r\n%%%%\r\n\r\n")
    assert (layout.height, layout.width) == (3, 4)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("%%%%\n%P.x\n%%%%", r"line 2, column 4: unknown character 'x'; the legend is '%' wall"),
        ("%%%%\n%P\t%\n%%%%", r"line 2, column 3: unknown character '\\t'"),
        ("%%%%\n%P.%\n%%%", r"line 3: the row has 3 characters but line 1 has 4"),
        ("%%%%\n%..%\n%%%%", r"no pacman start 'P' in any of its 3 lines"),
        ("%%%%%\n%P.P%\n%%%%%", r"line 2, column 4: a second pacman start 'P' \(the first is at "),
        ("%%%%\n%P %\n%%%%", r"no pellets '\.'"),
        ("%%%%%%\n%P.%.%\n%%%%%%", r"line 2, column 5: no path from pacman's start \(line 2, "),
        ("%%%%%%\n%P.%o%\n%%%%%%", r"line 2, column 5: .* reaches this power pellet"),
        ("%%%%%%\n%P.%G%\n%%%%%%", r"line 2, column 5: .* reaches this ghost start"),
        ("\n\n", r"the layout is empty"),
    ],
)
def test_malformed_layout_files_name_the_problem_line_and_column(
    tmp_path: Path, text: str, message: str
) -> None:
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(LayoutError, match=message) as error:
        load_layout(path)
    assert str(error.value).startswith(str(path))
    with pytest.raises(LayoutError, match=message):  # and through the env's argument
        pacman_v1.raw_env(layout=str(path))


def test_unknown_layout_names_list_the_registered_ones() -> None:
    with pytest.raises(ValueError, match=r"layout='huge' is neither a registered layout") as error:
        pacman_v1.raw_env(layout="huge")
    assert "medium" in str(error.value) and "small" in str(error.value)
    with pytest.raises(TypeError, match="layout=3 is not allowed"):
        pacman_v1.raw_env(layout=3)


def test_a_binary_file_is_a_layout_error(tmp_path: Path) -> None:
    path = tmp_path / "maze.bin"
    path.write_bytes(bytes([0xFF, 0xFE, 0x00, 0x80]))
    with pytest.raises(LayoutError, match="not a text file"):
        load_layout(path)


def test_walls_are_read_only() -> None:
    walls = load_layout("medium").walls
    assert walls.dtype == np.bool_ and walls.shape == (11, 20)
    with pytest.raises(ValueError, match="read-only"):
        walls[0, 0] = False
