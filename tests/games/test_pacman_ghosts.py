"""PacMan's scripted ghosts: legal moves only, seeded, and every argument changes what they do."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from practice_bench.games import learner_env, pacman_v1
from practice_bench.games.pacman.constants import STOP
from practice_bench.games.pacman.layout import load_layout
from practice_bench.games.pacman.state import Outcome, ghost_index, initial_state

from .pacman_helpers import cell_of


def seeded(policy, seed: int = 0):
    policy.reset(np.random.default_rng(seed))
    return policy


def test_a_ghost_that_always_attacks_catches_a_standing_pacman_by_the_shortest_path() -> None:
    env = pacman_v1.raw_env(num_ghosts=1, obs_type="features")
    env.reset(seed=0)
    ghost = seeded(pacman_v1.DirectionalGhost(prob_attack=1.0))
    layout = env.layout
    distance = layout.distance[layout.pacman_start][layout.ghost_starts[0]]
    cycles = 0
    while not env.terminations["pacman_0"]:
        env.step(STOP)
        env.step(ghost(env.game.state, "ghost_0"))
        cycles += 1
    assert cycles == distance == 15
    assert env.game.state.outcome == Outcome.CAUGHT


def test_a_scared_ghost_that_always_flees_moves_away() -> None:
    layout = load_layout("medium")
    state = initial_state(layout, 1)
    state.ghosts[0] = cell_of(layout, 3, 9)  # on the open row above the ghost house
    state.ghost_directions[0] = STOP
    state.pacman = cell_of(layout, 3, 5)  # four cells to its left
    state.scared[0] = 10
    flee = seeded(pacman_v1.DirectionalGhost(prob_scared_flee=1.0))
    for seed in range(20):
        flee.reset(np.random.default_rng(seed))
        action = flee(state, "ghost_0")
        target = layout.step[state.ghosts[0]][action]
        assert layout.distance[state.pacman][target] == 5  # right, or down into the house
    state.scared[0] = 0
    attack = seeded(pacman_v1.DirectionalGhost(prob_attack=1.0))
    assert attack(state, "ghost_0") == 3  # unscared, the same ghost goes left towards pacman


def frequencies(policy, state, draws: int = 3000) -> Counter:
    policy.reset(np.random.default_rng(1))
    return Counter(policy(state, "ghost_0") for _ in range(draws))


def junction_state():
    layout = load_layout("medium")
    state = initial_state(layout, 1)
    state.ghosts[0] = cell_of(layout, 3, 6)  # a junction: left, right and down are open
    state.ghost_directions[0] = STOP
    state.pacman = cell_of(layout, 9, 9)
    return state


def test_prob_attack_sets_how_often_the_best_direction_is_taken() -> None:
    state = junction_state()
    layout = state.layout
    moves = layout.ghost_moves[state.ghosts[0]][STOP]
    assert len(moves) == 3
    greedy = frequencies(pacman_v1.DirectionalGhost(prob_attack=1.0), state)
    assert len(greedy) == 1  # the one direction nearest pacman by the maze
    (best,) = greedy
    uniform = frequencies(pacman_v1.DirectionalGhost(prob_attack=0.0), state)
    assert set(uniform) == set(moves)
    assert all(850 < count < 1150 for count in uniform.values())  # about 3000 / 3 each
    default = frequencies(pacman_v1.DirectionalGhost(), state)
    assert 0.8 + 0.2 / 3 - 0.03 < default[best] / 3000 < 0.8 + 0.2 / 3 + 0.03


def test_prob_scared_flee_only_matters_while_scared() -> None:
    state = junction_state()
    calm = frequencies(pacman_v1.DirectionalGhost(prob_scared_flee=0.0, prob_attack=1.0), state)
    assert len(calm) == 1
    state.scared[0] = 5
    scared = frequencies(pacman_v1.DirectionalGhost(prob_scared_flee=0.0, prob_attack=1.0), state)
    assert len(scared) == 3  # scared and never fleeing on purpose: uniform


def test_maze_and_manhattan_distances_choose_differently_somewhere() -> None:
    layout = load_layout("medium")
    state = initial_state(layout, 1)
    maze = seeded(pacman_v1.DirectionalGhost(prob_attack=1.0, distance="maze"))
    manhattan = seeded(pacman_v1.DirectionalGhost(prob_attack=1.0, distance="manhattan"))
    floor = [cell for cell in range(layout.cells) if not layout.walls.flat[cell]]
    differing = 0
    for ghost_cell in floor:
        for pacman_cell in floor[::7]:
            if ghost_cell == pacman_cell:
                continue
            state.ghosts[0], state.pacman = ghost_cell, pacman_cell
            state.ghost_directions[0] = STOP
            moves = layout.ghost_moves[ghost_cell][STOP]
            maze_best = {
                m for m in moves
                if layout.distance[pacman_cell][layout.step[ghost_cell][m]]
                == min(layout.distance[pacman_cell][layout.step[ghost_cell][k]] for k in moves)
            }  # fmt: skip
            assert maze(state, "ghost_0") in maze_best
            differing += manhattan(state, "ghost_0") not in maze_best
    assert differing > 20, "walls make the straight-line choice wrong in many places"


@pytest.mark.parametrize(
    "policy", [pacman_v1.RandomGhost(), pacman_v1.DirectionalGhost(0.5, 0.5, "manhattan")]
)
def test_policies_choose_only_legal_moves_and_replay_under_a_seed(policy) -> None:
    def play(seed: int) -> list[int]:
        env = pacman_v1.raw_env(obs_type="features")
        env.reset(seed=0)
        policy.reset(np.random.default_rng(seed))
        rng = np.random.default_rng(0)
        chosen = []
        for _ in range(600):
            agent = env.agent_selection
            if not env.agents:
                env.reset(seed=0)
                continue
            if env.terminations[agent] or env.truncations[agent]:
                env.step(None)
                continue
            if agent == "pacman_0":
                env.step(int(rng.integers(5)))
                continue
            action = policy(env.game.state, agent)
            assert env.infos[agent]["action_mask"][action] == 1
            chosen.append(action)
            env.step(action)
        return chosen

    assert play(3) == play(3)
    assert play(3) != play(4)


def test_random_ghost_is_uniform_over_legal_moves() -> None:
    counts = frequencies(pacman_v1.RandomGhost(), junction_state(), draws=4000)
    assert len(counts) == 3 and all(1150 < count < 1520 for count in counts.values())


def test_learner_env_drives_ghosts_with_directional_ghosts_unless_told_otherwise() -> None:
    env = learner_env("pacman")
    assert set(env.policies) == {"ghost_0", "ghost_1"}
    assert all(type(p) is pacman_v1.DirectionalGhost for p in env.policies.values())
    custom = learner_env("pacman", policies={"ghost_1": pacman_v1.RandomGhost()})
    assert type(custom.policies["ghost_1"]) is pacman_v1.RandomGhost
    assert type(custom.policies["ghost_0"]) is pacman_v1.DirectionalGhost
    assert learner_env("pacman", variant="practice").policies == {}


def test_ghost_policies_reject_bad_arguments_and_use_before_reset() -> None:
    with pytest.raises(ValueError, match=r"prob_attack=1.5 is not allowed; .* \[0, 1\]"):
        pacman_v1.DirectionalGhost(prob_attack=1.5)
    with pytest.raises(ValueError, match=r"prob_scared_flee='high' is not allowed"):
        pacman_v1.DirectionalGhost(prob_scared_flee="high")
    with pytest.raises(ValueError, match=r"distance='euclid' is not allowed; choose one of"):
        pacman_v1.DirectionalGhost(distance="euclid")
    state = junction_state()
    with pytest.raises(RuntimeError, match=r"RandomGhost.reset\(rng\) must be called"):
        pacman_v1.RandomGhost()(state, "ghost_0")
    with pytest.raises(ValueError, match="agent 'pacman_0' is not a ghost"):
        ghost_index("pacman_0")
