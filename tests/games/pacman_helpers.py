"""Helpers for the PacMan tests: tiny layouts written to files, and a path-following pacman."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from practice_bench.games import pacman_v1
from practice_bench.games.pacman.constants import DIRECTIONS
from practice_bench.games.pacman.layout import Layout

UP, RIGHT, DOWN, LEFT, STOP = 0, 1, 2, 3, 4


def write_layout(folder: Path, text: str, name: str = "maze.txt") -> Path:
    """Write a layout given as an indented triple-quoted block; returns its path."""
    lines = [line.strip() for line in text.strip().splitlines()]
    path = folder / name
    path.write_text("\n".join(lines) + "\n")
    return path


def scenario(folder: Path, text: str, **kwargs: Any) -> pacman_v1.raw_env:
    """A raw env on a hand-drawn layout, reset."""
    env = pacman_v1.raw_env(layout=write_layout(folder, text), **kwargs)
    env.reset(seed=0)
    return env


def step_cycle(env: Any, *actions: int) -> None:
    """One full cycle: pacman's action, then each ghost's, in AEC order."""
    assert len(actions) == len(env.agents)
    for agent, action in zip(list(env.agents), actions, strict=True):
        assert env.agent_selection == agent
        env.step(action)


def path_actions(layout: Layout, start: int, target: int) -> list[int]:
    """Pacman's actions along a shortest maze path from ``start`` to ``target``."""
    actions = []
    cell = start
    while cell != target:
        action = min(DIRECTIONS, key=lambda d: layout.distance[target][layout.step[cell][d]])
        actions.append(action)
        cell = layout.step[cell][action]
    return actions


def cell_of(layout: Layout, row: int, column: int) -> int:
    return row * layout.width + column
