"""PacMan's reference player: it beats a random player by far, never walks into a wall, heads for
the pellet nearest by maze distance, eats a scared ghost beside it and flees an active one."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from practice_bench.anchors import episode_returns, player
from practice_bench.games import learner_env, pacman_v1
from practice_bench.games.pacman.constants import STOP
from practice_bench.games.pacman.state import PACMAN

from .pacman_helpers import LEFT, RIGHT, scenario

MATCH = {"variant": "match", "obs_type": "features"}


def test_it_beats_the_random_player_by_a_wide_margin() -> None:
    scores = {
        kind: np.mean(
            episode_returns(
                "pacman", MATCH, lambda env, kind=kind: player("pacman", kind, env), 7, 40
            )
        )
        for kind in ("random", "reference")
    }
    # Measured on these 40 seeded matches: random -473.8, reference 579.7 (it clears the maze in
    # about half of its matches; a random pacman is caught within some 16 moves).
    assert scores["random"] < -450
    assert scores["reference"] > scores["random"] + 800, scores


def test_it_never_walks_into_a_wall_nor_stops() -> None:
    env = learner_env("pacman", **MATCH)
    reference = pacman_v1.reference_policy()
    moves = 0
    for seed in range(10):
        env.reset(seed=seed)
        reference.reset(np.random.default_rng(seed))
        done = False
        while not done:
            state = env.aec.game_state
            action = reference(state, PACMAN)
            assert action in state.layout.open_directions[state.pacman], (seed, state.pacman)
            assert action != STOP
            _, _, terminated, truncated, _ = env.step(action)
            moves += 1
            done = terminated or truncated
    assert moves > 500


def test_it_heads_for_the_pellet_nearest_through_the_maze(tmp_path: Path) -> None:
    """The pellet on the left is 2 cells away as the crow flies but 4 moves round the wall; the
    one on the right is 3 moves away: it goes right."""
    env = scenario(
        tmp_path,
        """
        %%%%%%%%
        %.%P  .%
        %    % %
        %%%%%%%%
        """,
        num_ghosts=0,
    )
    assert pacman_v1.reference_policy()(env.game_state, PACMAN) == RIGHT


MAZE = """
    %%%%%%%%
    %..PG..%
    %%%%%%%%
    """


@pytest.mark.parametrize(("scared", "move"), [(10, RIGHT), (0, LEFT), (2, LEFT)])
def test_it_eats_a_scared_ghost_beside_it_and_flees_an_active_one(
    tmp_path: Path, scared: int, move: int
) -> None:
    """A ghost scared for 10 more moves is eaten; one not scared, or about to recover (2 moves
    left, the margin), is fled."""
    env = scenario(tmp_path, MAZE, num_ghosts=1, obs_type="features")
    env.game_state.scared[0] = scared
    action = pacman_v1.reference_policy()(env.game_state, PACMAN)
    assert action == move
    env.step(action)
    assert env.game_state.ghosts_eaten == (1 if move == RIGHT else 0)


def test_it_plays_only_pacman(tmp_path: Path) -> None:
    env = scenario(tmp_path, MAZE, num_ghosts=1)
    with pytest.raises(ValueError, match=f"GreedyPacman plays {PACMAN!r}"):
        pacman_v1.reference_policy()(env.game_state, "ghost_0")
