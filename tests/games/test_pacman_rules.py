"""PacMan rules on hand-set scenarios: scores, collisions after every move, ends of episodes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from practice_bench.games import pacman_v1
from practice_bench.games.pacman.constants import REVERSE, SCARED_MOVES
from practice_bench.games.pacman.layout import load_layout
from practice_bench.games.pacman.rules import move_ghost, move_pacman
from practice_bench.games.pacman.state import Outcome, initial_state

from .pacman_helpers import DOWN, LEFT, RIGHT, STOP, UP, cell_of, path_actions, scenario, step_cycle

CORRIDOR_WITH_POWER = """
    %%%%%%%%%%
    %Po  G  .%
    %%%%%%%%%%
"""


def test_power_pellet_then_ghost_scores_200_and_sends_the_ghost_home(tmp_path: Path) -> None:
    env = scenario(tmp_path, CORRIDOR_WITH_POWER, num_ghosts=1)
    state = env.game.state
    home = state.ghosts[0]
    env.step(RIGHT)  # pacman eats the power pellet: every ghost scared at once, no points
    assert state.scared == [SCARED_MOVES] and state.power_pellets == set()
    env.step(LEFT)  # the ghost walks towards pacman; its scared count drops with its move
    assert state.scared == [SCARED_MOVES - 1]
    assert env.rewards == {"pacman_0": -1.0, "ghost_0": 1.0}
    env.step(RIGHT)  # pacman at column 3, the ghost at column 4
    assert env.rewards == {"pacman_0": 0.0, "ghost_0": 0.0}, "rewards wait for the cycle's end"
    env.step(LEFT)  # the ghost steps onto pacman: eaten
    assert env.rewards == {"pacman_0": 199.0, "ghost_0": -199.0}  # -1 for the move, +200
    assert state.ghosts == [home] and state.scared == [0] and state.ghost_directions == [STOP]
    assert not any(env.terminations.values()) and env.infos["pacman_0"]["ghosts_eaten"] == 1
    assert env.last()[1] == 199.0  # pacman's turn: the reward accumulated since it acted


def test_caught_by_an_unscared_ghost_is_minus_500_and_terminates(tmp_path: Path) -> None:
    env = scenario(tmp_path, "%%%%%%%%\n%P  G .%\n%%%%%%%%", num_ghosts=1)
    step_cycle(env, RIGHT, LEFT)  # pacman at column 2, the ghost at column 3: adjacent
    ghost_before = env.game.state.ghosts[0]
    env.step(RIGHT)  # pacman walks into the ghost: caught at once, before the ghost moves
    assert env.game.state.outcome == Outcome.CAUGHT and env.game.terminated
    env.step(RIGHT)  # the ghost still acts this cycle; its action changes nothing
    assert env.game.state.ghosts[0] == ghost_before
    assert env.rewards == {"pacman_0": -501.0, "ghost_0": 501.0}
    assert all(env.terminations.values()) and not any(env.truncations.values())
    assert env.infos["pacman_0"]["outcome"] == Outcome.CAUGHT
    env.step(None)
    env.step(None)
    assert env.agents == []


def test_a_ghost_walking_onto_a_standing_pacman_catches_it(tmp_path: Path) -> None:
    env = scenario(tmp_path, "%%%%%%%\n%P G .%\n%%%%%%%", num_ghosts=1)
    step_cycle(env, STOP, LEFT)  # the ghost moves next to pacman
    assert env.game.state.outcome == Outcome.PLAYING
    step_cycle(env, STOP, LEFT)
    assert env.game.state.outcome == Outcome.CAUGHT
    assert env.rewards["pacman_0"] == -501.0


def test_pacman_and_a_ghost_cannot_pass_through_each_other(tmp_path: Path) -> None:
    # Adjacent and moving towards each other: without a check after pacman's move they would swap.
    env = scenario(tmp_path, "%%%%%%%%\n%.P G .%\n%%%%%%%%", num_ghosts=1)
    step_cycle(env, STOP, LEFT)
    state = env.game.state
    assert state.ghosts[0] == state.pacman + 1
    step_cycle(env, RIGHT, LEFT)
    assert state.outcome == Outcome.CAUGHT


def test_clearing_the_last_pellet_is_plus_500_and_terminates(tmp_path: Path) -> None:
    # Power pellets need not be eaten: the maze is cleared when no '.' is left.
    env = scenario(tmp_path, "%%%%%%%%%%\n%P.  o  G%\n%%%%%%%%%%", num_ghosts=1)
    ghost_before = env.game.state.ghosts[0]
    step_cycle(env, RIGHT, LEFT)
    assert env.rewards == {"pacman_0": 509.0, "ghost_0": -509.0}  # -1 + 10 + 500
    assert all(env.terminations.values())
    assert env.game.state.ghosts[0] == ghost_before, "moves after the win change nothing"
    assert env.infos["pacman_0"]["outcome"] == Outcome.CLEARED
    assert env.infos["pacman_0"]["score"] == 509


def test_a_pellet_is_ten_and_a_stop_or_a_wall_still_costs_the_time_penalty(tmp_path: Path) -> None:
    env = scenario(tmp_path, "%%%%%%\n%P..G%\n%%%%%%", num_ghosts=0)
    start = env.game.state.pacman
    env.step(UP)  # into a wall: pacman stays, like STOP
    assert env.game.state.pacman == start and env.rewards["pacman_0"] == -1.0
    env.step(STOP)
    assert env.rewards["pacman_0"] == -1.0
    env.step(RIGHT)
    assert env.rewards["pacman_0"] == 9.0 and env.infos["pacman_0"]["pellets_eaten"] == 1


def test_a_match_is_truncated_at_200_cycles(tmp_path: Path) -> None:
    env = pacman_v1.raw_env(num_ghosts=0)
    env.reset(seed=0)
    for _ in range(199):
        env.step(STOP)
    assert not any(env.truncations.values()) and env.agents == ["pacman_0"]
    env.step(STOP)
    assert env.truncations == {"pacman_0": True} and env.terminations == {"pacman_0": False}
    assert env.infos["pacman_0"]["score"] == -200


def test_a_match_with_ghosts_is_truncated_at_200_cycles_too(tmp_path: Path) -> None:
    # A ring with a pellet in a side pocket: pacman runs clockwise three cells ahead of the ghost,
    # which follows at the same speed, so they never meet and the maze is never cleared.
    ring = """
        %%%%%%%%%%%%
        %P.........%
        %.%%%.%%%%.%
        %.%%%%%%%%.%
        %G.........%
        %%%%%%%%%%%%
    """
    env = scenario(tmp_path, ring, num_ghosts=1)
    layout = env.layout
    facing = RIGHT
    cycles = 0
    while not any(env.truncations.values()):
        assert not any(env.terminations.values())
        cell = env.game.state.pacman
        # Straight on where open, else turn clockwise: around the ring, past the pocket.
        facing = next(
            d for d in ((facing + turn) % 4 for turn in range(4)) if layout.step[cell][d] != cell
        )
        step_cycle(env, facing, UP)  # "up" turns clockwise where illegal: the ghost follows
        cycles += 1
    assert cycles == 200 and env.game.state.outcome == Outcome.PLAYING
    assert env.rewards["pacman_0"] == -1.0 and env.infos["pacman_0"]["pellets_left"] == 1


def test_practice_has_no_ghosts_no_reward_and_lasts_100_steps() -> None:
    env = pacman_v1.raw_env(variant="practice")
    env.reset(seed=0)
    assert env.possible_agents == ["pacman_0"] and env.agents == ["pacman_0"]
    layout = env.layout
    actions = path_actions(layout, layout.pacman_start, layout.power_pellets[0])
    visited = set()
    cell = layout.pacman_start
    for action in actions:
        env.step(action)
        cell = layout.step[cell][action]
        visited.add(cell)
        assert env.rewards == {"pacman_0": 0.0}
    info = env.infos["pacman_0"]
    assert info["pellets_eaten"] == len(visited & set(layout.pellets)) > 0
    assert info["power_pellets_eaten"] == 1
    assert env.game.state.scared == []  # nothing to scare
    for _ in range(100 - len(actions) - 1):
        env.step(STOP)
    assert not any(env.truncations.values())
    env.step(STOP)
    assert env.truncations == {"pacman_0": True} and env.num_cycles == 100
    assert "score" not in info and "ghosts_eaten" not in info


def test_practice_ends_early_when_the_maze_is_cleared(tmp_path: Path) -> None:
    env = scenario(tmp_path, "%%%%%\n%P..%\n%%%%%", variant="practice")
    env.step(RIGHT)
    env.step(RIGHT)
    assert env.terminations == {"pacman_0": True} and env.rewards == {"pacman_0": 0.0}
    assert env.infos["pacman_0"]["outcome"] == Outcome.CLEARED and env.num_cycles == 2


def test_scared_lasts_exactly_40_ghost_moves() -> None:
    layout = load_layout("small")
    state = initial_state(layout, 1)
    state.pacman = cell_of(layout, 0, 0)  # parked in the outer wall, so that nothing collides
    state.scared[0] = SCARED_MOVES
    for move in range(SCARED_MOVES):
        assert state.scared[0] == SCARED_MOVES - move
        move_ghost(state, 0, RIGHT)
    assert state.scared[0] == 0 and state.ghosts_eaten == 0


def test_a_power_pellet_rescares_every_ghost_and_an_eaten_one_comes_back_unscared() -> None:
    layout = load_layout("small")
    state = initial_state(layout, 2)
    state.scared[:] = [5, 0]
    state.pacman = layout.power_pellets[0] + layout.width  # just below the left power pellet
    assert move_pacman(state, UP) == -1  # a power pellet scores nothing
    assert state.scared == [SCARED_MOVES, SCARED_MOVES]
    state.ghosts[1] = layout.step[state.pacman][RIGHT]
    change = move_ghost(state, 1, LEFT)
    assert change == 200 and state.ghosts[1] == layout.ghost_starts[1] and state.scared[1] == 0


@pytest.mark.parametrize("name", ["medium", "small"])
def test_ghosts_never_stop_and_never_reverse_except_at_dead_ends(name: str) -> None:
    env = pacman_v1.raw_env(layout=name, obs_type="features")
    rng = np.random.default_rng(7)
    layout = env.layout
    reversals = moves = episode = 0
    while moves < 3000:
        env.reset(seed=episode)
        episode += 1
        while env.agents:
            agent = env.agent_selection
            if env.terminations[agent] or env.truncations[agent]:
                env.step(None)
                continue
            if agent == "pacman_0":
                env.step(int(rng.integers(5)))
                continue
            state = env.game.state
            index = int(agent[6:])
            cell, last = state.ghosts[index], state.ghost_directions[index]
            eaten = state.ghosts_eaten
            playing = state.outcome == Outcome.PLAYING
            env.step(int(rng.integers(4)))  # any action, legal or not
            if not playing or state.ghosts_eaten != eaten:
                continue  # the game had already ended, or the ghost was eaten and sent home
            moved = state.ghost_directions[index]
            assert state.ghosts[index] == layout.step[cell][moved] != cell, "a ghost always moves"
            moves += 1
            if last != STOP and moved == REVERSE[last]:
                reversals += 1
                assert layout.is_dead_end(cell), f"reversed at {layout.position(cell)}"
    assert name != "medium" or reversals > 0, "the ghost-house corners make ghosts reverse"


def test_an_illegal_ghost_action_turns_clockwise(tmp_path: Path) -> None:
    env = scenario(tmp_path, "%%%%%%%%\n%P.   G%\n%%%%%.%%\n%%%%%.%%", num_ghosts=1)
    state = env.game.state
    step_cycle(env, STOP, LEFT)  # the ghost heads left, to the junction above the side passage
    step_cycle(env, STOP, RIGHT)  # reversing is illegal here; clockwise from right: down
    assert state.ghost_directions == [DOWN]
    step_cycle(env, STOP, LEFT)  # a wall; clockwise: up (a reversal), right (a wall), down
    assert state.ghost_directions == [DOWN]
    step_cycle(env, STOP, DOWN)  # the bottom of a dead end: down is a wall, so it reverses
    assert state.ghost_directions == [UP]
    assert state.ghosts[0] == cell_of(env.layout, 2, 5)
