"""pacman_v1 as an env: agents, spaces, observations, every argument, bad input, seeds, frames."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pettingzoo
import pytest

from practice_bench.games import learner_env, learner_vector_env, pacman_v1
from practice_bench.games.pacman.constants import SCARED_MOVES
from practice_bench.games.pacman.observation import (
    PACMAN_GRAY,
    PELLET_GRAY,
    POWER_GRAY,
    WALL_GRAY,
    DirectionDrawer,
    ghost_grays,
    scared_grays,
)
from practice_bench.games.pacman.state import Outcome
from practice_bench.games.pacman.viewer import CELL, GHOST_COLOURS, PACMAN, SCARED
from practice_bench.games.render import save_png

from .pacman_helpers import LEFT, RIGHT, STOP, UP, path_actions, scenario, step_cycle


def test_agents_and_spaces_of_a_match_and_of_practice() -> None:
    match = pacman_v1.raw_env()
    assert match.possible_agents == ["pacman_0", "ghost_0", "ghost_1"]
    assert match.action_space("pacman_0").n == 5 and match.action_space("ghost_1").n == 4
    pixels = match.observation_space("ghost_0")
    assert pixels.shape == (42, 75, 1) and pixels.dtype == np.uint8  # channels last
    practice = pacman_v1.raw_env(variant="practice", obs_type="features")
    assert practice.possible_agents == ["pacman_0"]
    assert practice.observation_space("pacman_0").shape == (11, 20, 7)  # rows, columns, channels
    features_match = pacman_v1.raw_env(obs_type="features", num_ghosts=1)
    assert features_match.observation_space("pacman_0") == practice.observation_space("pacman_0")


def test_pixels_draw_the_maze_pellets_pacman_and_each_ghost_in_its_own_gray() -> None:
    env = pacman_v1.raw_env()
    env.reset(seed=0)
    image = env.observe("pacman_0")
    assert image.shape == (42, 75, 1) and image.dtype == np.uint8
    frame = image[..., 0]
    levels = set(np.unique(frame).tolist())
    assert {0, WALL_GRAY, PELLET_GRAY, POWER_GRAY, PACMAN_GRAY} <= levels
    assert set(ghost_grays(2)) <= levels
    assert len({*ghost_grays(12), *scared_grays(12), WALL_GRAY, PELLET_GRAY}) == 26  # all distinct
    assert (frame[0] == WALL_GRAY).all() and (frame[-1] == WALL_GRAY).all()  # border walls
    # Pacman's pixels sit in its cell's box: row 9 of 11, column 9 of 20.
    rows, columns = np.nonzero(frame == PACMAN_GRAY)
    assert 9 * 42 / 11 <= rows.mean() <= 10 * 42 / 11
    assert 9 * 75 / 20 <= columns.mean() <= 10 * 75 / 20
    for agent in env.agents:  # the same picture for everyone, and a fresh array each time
        np.testing.assert_array_equal(env.observe(agent), image)
    image[:] = 0
    assert env.observe("pacman_0").any()


def test_eating_erases_a_pellet_and_a_scared_ghost_changes_gray(tmp_path: Path) -> None:
    env = scenario(tmp_path, "%%%%%%%%%%\n%Po  G  .%\n%%%%%%%%%%", num_ghosts=1)
    before = env.observe("pacman_0")
    assert (before == POWER_GRAY).any()
    ghost_gray = ghost_grays(1)[0]
    assert (before == ghost_gray).any()
    step_cycle(env, RIGHT, LEFT)
    after = env.observe("pacman_0")
    assert not (after == POWER_GRAY).any()
    assert (after == scared_grays(1)[0]).any() and not (after == ghost_gray).any()
    assert (after == PELLET_GRAY).sum() == (before == PELLET_GRAY).sum()


def test_features_encode_every_channel() -> None:
    env = pacman_v1.raw_env(obs_type="features")
    env.reset(seed=0)
    layout = env.layout
    actions = path_actions(layout, layout.pacman_start, layout.power_pellets[1])
    ghost = pacman_v1.DirectionalGhost(prob_attack=0.0)
    ghost.reset(np.random.default_rng(0))
    for action in actions:
        env.step(action)
        env.step(ghost(env.game.state, "ghost_0"))
        env.step(ghost(env.game.state, "ghost_1"))
    state = env.game.state
    assert state.outcome == Outcome.PLAYING and state.power_pellets_eaten == 1
    observed = env.observe("ghost_1")
    assert observed.dtype == np.float32 and observed.shape == (11, 20, 7)
    grid = np.moveaxis(observed, -1, 0)  # grid[k] is channel k, observed[..., k]
    assert grid.min() >= 0.0 and grid.max() <= 1.0
    np.testing.assert_array_equal(grid[0], layout.walls)
    expected_pellets = np.zeros(layout.cells, dtype=np.float32)
    expected_pellets[list(state.pellets)] = 1.0
    np.testing.assert_array_equal(grid[1].ravel(), expected_pellets)
    assert grid[2].sum() == 1.0 and grid[2].flat[layout.power_pellets[0]] == 1.0
    assert grid[3].sum() == 1.0 and grid[3].flat[state.pacman] == 1.0
    for index in range(2):
        assert grid[4 + index].sum() == 1.0 and grid[4 + index].flat[state.ghosts[index]] == 1.0
    for index in range(2):
        expected = state.scared[index] / SCARED_MOVES
        assert expected > 0 and grid[6].flat[state.ghosts[index]] == pytest.approx(expected)


def test_directions_say_what_lies_each_way_pacman_can_move(tmp_path: Path) -> None:
    # Row 1: pacman between a power pellet (left) and a pellet two moves to the right, the ghost
    # beyond it; below pacman a dead end with a pellet.
    env = scenario(
        tmp_path, "%%%%%%%%%\n%oP .G  %\n%%.%%%%%%\n%%%%%%%%%", num_ghosts=1, obs_type="directions"
    )
    observed = env.observe("ghost_0")
    assert env.observation_space("pacman_0").contains(observed) and observed.shape == (22,)
    np.testing.assert_array_equal(observed, env.observe("pacman_0"))  # pacman's, for everyone
    up, right, down, left = (observed[5 * d : 5 * d + 5] for d in (UP, RIGHT, 2, LEFT))
    np.testing.assert_array_equal(up, np.zeros(5))  # a wall
    # Right reaches (1, 3): the pellet 1 further, the power pellet 2 back, the ghost 2 on.
    assert right.tolist() == pytest.approx([1.0, 1 / 2, 1 / 3, 1 / 3, 0.0])
    # Down reaches the dead end's pellet (distance 0); left the power pellet.
    assert down.tolist() == pytest.approx([1.0, 1.0, 1 / 3, 1 / 5, 0.0])
    assert left.tolist() == pytest.approx([1.0, 1 / 3, 1.0, 1 / 5, 0.0])
    assert observed[20] == 1.0 and observed[21] == 0.0  # everything left; no ghost scared
    step_cycle(env, LEFT, LEFT)  # the power pellet: the ghost (now 3 right of pacman) is scared
    observed = env.observe("pacman_0")
    right = observed[5 * RIGHT : 5 * RIGHT + 5]
    assert right[3] == 0.0 and right[4] == pytest.approx(1 / 3) and right[2] == 0.0
    assert observed[20] == pytest.approx(2 / 3)
    assert observed[21] == pytest.approx((SCARED_MOVES - 1) / SCARED_MOVES)
    practice = scenario(tmp_path, "%%%%%\n%P .%\n%%%%%", variant="practice", obs_type="directions")
    seen = practice.observe("pacman_0")
    assert seen[5 * RIGHT + 3] == 0.0 and seen[5 * RIGHT + 1] == pytest.approx(1 / 2)


def directions_by_definition(state: Any) -> np.ndarray:
    """The 22 direction features read straight from the layout's maze distances."""
    layout = state.layout
    unscared = [g for g, moves in zip(state.ghosts, state.scared, strict=True) if not moves]
    scared = [g for g, moves in zip(state.ghosts, state.scared, strict=True) if moves]
    values: list[float] = []
    for direction in (UP, RIGHT, 2, LEFT):
        to = layout.step[state.pacman][direction]
        if to == state.pacman:
            values += [0.0] * 5
            continue
        row = layout.distance[to]
        values.append(1.0)
        for cells in (state.pellets, state.power_pellets, unscared, scared):
            values.append(1.0 / (1.0 + min(row[c] for c in cells)) if cells else 0.0)
    left = len(state.pellets) + len(state.power_pellets)
    values.append(left / (len(layout.pellets) + len(layout.power_pellets)))
    values.append(max(state.scared, default=0) / SCARED_MOVES)
    return np.array(values, dtype=np.float32)


class ForgetfulDrawer(DirectionDrawer):
    """Keeps two cells' moves and orders, and scans for the nearest pellet down to one left."""

    ROWS_KEPT = 2
    ORDER_ENTRIES_KEPT = 1
    FEW_PELLETS = 0


@pytest.mark.parametrize("variant", ["match", "practice"])
def test_directions_from_kept_tables_are_the_maze_distances_over_whole_episodes(
    variant: str,
) -> None:
    # The drawer keeps moves, distance orders and pellet values between draws; over episodes of
    # legal random moves (pellets eaten, power pellets, resets) every draw must still be what
    # the maze distances say, with its tables kept long or evicted at once.
    env = pacman_v1.raw_env(variant=variant, obs_type="directions", max_cycles=400)
    forgetful = ForgetfulDrawer(env.layout)
    rng = np.random.default_rng(0)
    eaten = draws = 0
    for episode in range(5):
        env.reset(seed=episode)
        while env.agents:
            state = env.game.state
            expected = directions_by_definition(state)
            np.testing.assert_array_equal(env.observe(env.agent_selection), expected)
            np.testing.assert_array_equal(forgetful.draw(state, "pacman_0"), expected)
            draws += 1
            agent = env.agent_selection
            if env.terminations[agent] or env.truncations[agent]:
                env.step(None)  # the episode is over: each agent is told in turn
                continue
            env.step(int(rng.choice(np.flatnonzero(env.infos[agent]["action_mask"]))))
        eaten += state.pellets_eaten
    assert eaten > 30 and draws > 500  # the episodes ate pellets and changed the kept values


def test_infos_give_fresh_action_masks_of_the_legal_moves() -> None:
    env = pacman_v1.raw_env()
    env.reset(seed=0)
    # Pacman's start (9, 9): left, right and stop; up and down are walls.
    np.testing.assert_array_equal(env.infos["pacman_0"]["action_mask"], [0, 1, 0, 1, 1])
    # A ghost in its house corner at the start may only go towards the door.
    np.testing.assert_array_equal(env.infos["ghost_0"]["action_mask"], [0, 1, 0, 0])
    np.testing.assert_array_equal(env.infos["ghost_1"]["action_mask"], [0, 0, 0, 1])
    mask = env.infos["pacman_0"]["action_mask"]
    mask[:] = 0
    step_cycle(env, LEFT, RIGHT, LEFT)
    assert env.infos["pacman_0"]["action_mask"].any()
    assert env.infos["pacman_0"]["action_mask"] is not env.infos["ghost_0"]["action_mask"]


def test_a_ghost_eaten_by_pacmans_move_gets_its_home_mask_before_it_acts(tmp_path: Path) -> None:
    env = scenario(tmp_path, "%%%%%%%%%%\n%Po  G  .%\n%%%%%%%%%%", num_ghosts=1)
    step_cycle(env, RIGHT, LEFT)  # pacman eats the power pellet
    step_cycle(env, STOP, LEFT)  # the scared ghost comes next to pacman, heading left
    np.testing.assert_array_equal(env.infos["ghost_0"]["action_mask"], [0, 0, 0, 1])
    env.step(RIGHT)  # pacman eats it: it is home, where left and right are open
    assert env.game.state.ghosts_eaten == 1
    np.testing.assert_array_equal(env.last()[4]["action_mask"], [0, 1, 0, 1])


def test_each_argument_changes_behaviour(tmp_path: Path) -> None:
    def rewards_along(env, actions):
        env.reset(seed=0)
        got = []
        for action in actions:
            env.step(action)
            got.append(env.rewards["pacman_0"])
        return got

    walk = [LEFT, LEFT, LEFT]
    # variant: the same walk earns pellets in a match, nothing in practice.
    assert rewards_along(pacman_v1.raw_env(num_ghosts=0), walk) == [9.0, 9.0, 9.0]
    assert rewards_along(pacman_v1.raw_env(variant="practice"), walk) == [0.0, 0.0, 0.0]
    # layout: another maze, another picture and another feature grid.
    small = pacman_v1.raw_env(layout="small", obs_type="features")
    assert small.observation_space("pacman_0").shape == (7, 13, 7)
    medium, other = pacman_v1.raw_env(), pacman_v1.raw_env(layout="small")
    medium.reset(seed=0)
    other.reset(seed=0)
    assert not np.array_equal(medium.observe("pacman_0"), other.observe("pacman_0"))
    # num_ghosts: which agents play.
    assert pacman_v1.raw_env(num_ghosts=1).possible_agents == ["pacman_0", "ghost_0"]
    assert pacman_v1.raw_env(num_ghosts=0).possible_agents == ["pacman_0"]
    # obs_type: pixels or features.
    assert pacman_v1.raw_env(obs_type="features").observation_space("pacman_0").dtype == np.float32
    # max_cycles: truncation after exactly that many cycles.
    env = pacman_v1.raw_env(num_ghosts=0, max_cycles=7)
    env.reset(seed=0)
    for _ in range(6):
        env.step(STOP)
    assert not env.truncations["pacman_0"]
    env.step(STOP)
    assert env.truncations["pacman_0"]
    # render_mode: a colour frame, a window, or nothing.
    colour = pacman_v1.raw_env(render_mode="rgb_array")
    colour.reset(seed=0)
    assert colour.render().shape == (11 * CELL + 22, 20 * CELL, 3)
    human = pacman_v1.raw_env(render_mode="human")
    human.reset(seed=0)
    assert human.render() is None and human._window is not None
    human.close()
    plain = pacman_v1.raw_env()
    plain.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert plain.render() is None


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"variant": "cup"}, r"variant='cup' is not allowed; choose one of \['match'"),
        ({"obs_type": "rgb"}, r"obs_type='rgb' is not allowed; choose one of \['pixels'"),
        ({"num_ghosts": 3}, r"num_ghosts=3 is not allowed: layout 'medium' has 2 ghost starts"),
        ({"num_ghosts": -1}, r"num_ghosts=-1 is not allowed; it must be an integer >= 0"),
        ({"num_ghosts": 1.5}, r"num_ghosts=1.5 is not allowed"),
        ({"variant": "practice", "num_ghosts": 2}, r"num_ghosts=2 is not allowed with variant="),
        ({"max_cycles": 0}, r"max_cycles=0 is not allowed"),
        ({"render_mode": "ansi"}, r"render_mode='ansi' is not allowed"),
        ({"layout": "nowhere/maze.txt"}, r"layout='nowhere/maze.txt' is neither a registered"),
    ],
)
def test_bad_arguments_get_clear_errors(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        pacman_v1.raw_env(**kwargs)


@pytest.mark.parametrize(
    ("agent_actions", "message"),
    [
        ([5], r"action 5 for agent 'pacman_0' is out of range; allowed actions: 0 \(up\), "
         r"1 \(right\), 2 \(down\), 3 \(left\), 4 \(stop\)$"),
        ([-1], r"action -1 for agent 'pacman_0'"),
        ([0.5], r"action 0.5 for agent 'pacman_0'"),
        ([STOP, 4], r"action 4 for agent 'ghost_0' is out of range; allowed actions: 0 \(up\), "
         r"1 \(right\), 2 \(down\), 3 \(left\)$"),
    ],
)  # fmt: skip
def test_out_of_range_actions_name_the_value_and_the_allowed_ones(agent_actions, message) -> None:
    for env in (pacman_v1.raw_env(), pacman_v1.env()):
        env.reset(seed=0)
        for action in agent_actions[:-1]:
            env.step(action)
        with pytest.raises(ValueError, match=message):
            env.step(agent_actions[-1])


def test_a_seed_replays_a_learner_episode_and_another_seed_differs() -> None:
    def episode(seed: int) -> tuple[list[float], np.ndarray, list[int]]:
        env = learner_env("pacman", obs_type="features")
        env.reset(seed=seed)
        rng = np.random.default_rng(0)
        rewards, ghost_cells = [], []
        done = False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(int(rng.integers(5)))
            rewards.append(reward)
            ghost_cells.extend(env.aec.game.state.ghosts)
            done = terminated or truncated
        return rewards, obs, ghost_cells

    first, again, other = episode(11), episode(11), episode(12)
    assert first[0] == again[0] and first[2] == again[2]
    np.testing.assert_array_equal(first[1], again[1])
    assert first[2] != other[2]


def test_the_raw_env_is_deterministic_given_the_actions() -> None:
    def trace() -> list[tuple]:
        env = pacman_v1.raw_env(obs_type="features")
        env.reset(seed=None)
        rng = np.random.default_rng(5)
        out = []
        while env.agents:
            agent = env.agent_selection
            done = env.terminations[agent] or env.truncations[agent]
            n = env.action_space(agent).n
            env.step(None if done else int(rng.integers(n)))
            out.append((agent, env.rewards.get(agent), tuple(env.game.state.ghosts)))
        return out

    assert trace() == trace()


def test_pettingzoo_make_and_the_parallel_api_play_a_match() -> None:
    import practice_bench.games  # noqa: F401  (registers the envs with PettingZoo)

    par = pettingzoo.make("parallel", "practice_bench/pacman-v1", obs_type="features")
    observations, _ = par.reset(seed=0)
    assert set(observations) == {"pacman_0", "ghost_0", "ghost_1"}
    _, rewards, *_ = par.step({"pacman_0": LEFT, "ghost_0": RIGHT, "ghost_1": LEFT})
    assert rewards == {"pacman_0": 9.0, "ghost_0": -9.0, "ghost_1": -9.0}
    aec = pettingzoo.make("aec", "practice_bench/pacman-v1", variant="practice")
    aec.reset(seed=0)
    assert aec.agents == ["pacman_0"]


def test_the_vector_learner_env_batches_pacman() -> None:
    vec = learner_vector_env("pacman", num_envs=3, obs_type="features")
    obs, _ = vec.reset(seed=0)
    assert obs.shape == (3, 11, 20, 7)
    finished = 0
    for _ in range(200):
        obs, _, terminations, truncations, _ = vec.step(np.full(3, UP))
        finished += int((terminations | truncations).sum())
    assert finished > 0  # pacman standing against a wall is caught: episodes end and restart


def test_colour_frames_show_the_maze_pacman_and_ghosts(tmp_path: Path) -> None:
    env = pacman_v1.raw_env(render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(4):
        step_cycle(env, LEFT, RIGHT, LEFT)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (11 * CELL + 22, 20 * CELL, 3)
    state = env.game.state
    layout = state.layout

    def centre(cell: int, dy: int = 0) -> tuple:
        row, column = layout.position(cell)
        return tuple(frame[row * CELL + CELL // 2 + dy, column * CELL + CELL // 2 - 6])

    assert centre(state.pacman) == PACMAN
    assert centre(state.ghosts[0], dy=6) == GHOST_COLOURS[0]
    assert centre(state.ghosts[1], dy=6) == GHOST_COLOURS[1]
    assert frame[: 11 * CELL, :, 2].mean() > frame[: 11 * CELL, :, 0].mean()  # blue walls
    save_png(frame, tmp_path / "match.png")
    assert (tmp_path / "match.png").stat().st_size > 1000


def test_a_practice_frame_has_no_ghosts_and_scared_ghosts_turn_blue(tmp_path: Path) -> None:
    practice = pacman_v1.raw_env(variant="practice", render_mode="rgb_array")
    practice.reset(seed=0)
    frame = practice.render()
    for colour in GHOST_COLOURS[:2]:
        assert not (frame == colour).all(axis=-1).any()
    env = scenario(
        tmp_path, "%%%%%%%%%%\n%Po  G  .%\n%%%%%%%%%%", num_ghosts=1, render_mode="rgb_array"
    )
    step_cycle(env, RIGHT, LEFT)
    frame = env.render()
    row, column = env.layout.position(env.game.state.ghosts[0])
    assert tuple(frame[row * CELL + CELL // 2 + 6, column * CELL + CELL // 2 - 6]) == SCARED
