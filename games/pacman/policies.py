"""PacMan's scripted policies: ghosts that are callables on the game state, as the Berkeley (CS188)
ghosts, the policies ``learner_env`` gives the ghosts by default, and :class:`GreedyPacman`, the
game's reference player (``reference_policy``).

Both ghosts follow :class:`practice_bench.games.aec_env.ScriptedPolicy`: ``reset(rng)`` at the start
of every episode, then ``policy(state, "ghost_i") -> action``. They draw randomness only from the
generator given to ``reset``, so a seeded episode replays exactly. They only ever choose legal
directions (never stop, never reverse except at a dead end).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..aec_env import check_choice, check_fraction, check_int
from .constants import STOP
from .layout import UNREACHABLE
from .state import PACMAN, PacmanState, ghost_index

DISTANCES = ("maze", "manhattan")
_UNIFORM_BATCH = 256  # uniforms drawn from the generator at a time; the stream is the same


def _check_probability(name: str, value: object) -> float:
    return check_fraction(name, value, "a probability")


class _SeededPolicy:
    """Uniform draws in [0, 1) from the generator of the current episode."""

    def __init__(self) -> None:
        self._rng: np.random.Generator | None = None
        self._uniforms: list[float] = []
        self._next = 0
        self._indices: dict[str, int] = {}

    def reset(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self._uniforms = []
        self._next = 0

    def _uniform(self) -> float:
        if self._next == len(self._uniforms):
            if self._rng is None:
                raise RuntimeError(
                    f"{type(self).__name__}.reset(rng) must be called before the policy acts"
                )
            self._uniforms = self._rng.random(_UNIFORM_BATCH).tolist()
            self._next = 0
        value = self._uniforms[self._next]
        self._next += 1
        return value

    def _index(self, agent: str) -> int:
        index = self._indices.get(agent)
        if index is None:
            index = self._indices[agent] = ghost_index(agent)
        return index


class RandomGhost(_SeededPolicy):
    """Uniform over the ghost's legal directions (Berkeley's RandomGhost)."""

    def __call__(self, state: PacmanState, agent: str) -> int:
        index = self._index(agent)
        moves = state.layout.ghost_moves[state.ghosts[index]][state.ghost_directions[index]]
        return moves[min(int(self._uniform() * len(moves)), len(moves) - 1)]

    def __repr__(self) -> str:
        return "RandomGhost()"


class DirectionalGhost(_SeededPolicy):
    """Towards pacman with probability ``prob_attack``; away from it while scared.

    Among the legal directions, the *best* are those whose next cell is nearest pacman (farthest
    while the ghost is scared). With probability ``prob_attack`` (``prob_scared_flee`` while
    scared) the ghost takes a best direction, uniformly among ties; otherwise a legal direction
    uniformly at random, best ones included (Berkeley's DirectionalGhost distribution).

    Args:
        prob_attack: probability of a best move while not scared, in [0, 1].
        prob_scared_flee: probability of a best move while scared, in [0, 1].
        distance: "maze" (default: fewest moves through the maze, precomputed per layout) or
            "manhattan" (row plus column difference, through walls, as Berkeley's ghosts).
    """

    def __init__(
        self, prob_attack: float = 0.8, prob_scared_flee: float = 0.8, distance: str = "maze"
    ) -> None:
        super().__init__()
        self.prob_attack = _check_probability("prob_attack", prob_attack)
        self.prob_scared_flee = _check_probability("prob_scared_flee", prob_scared_flee)
        check_choice("distance", distance, DISTANCES)
        self.distance = distance

    def __call__(self, state: PacmanState, agent: str) -> int:
        index = self._index(agent)
        layout = state.layout
        cell = state.ghosts[index]
        moves = layout.ghost_moves[cell][state.ghost_directions[index]]
        if len(moves) == 1:
            return moves[0]
        targets = layout.step[cell]
        pacman = state.pacman
        if self.distance == "maze":
            to_pacman = layout.distance[pacman]
            distances = [to_pacman[targets[move]] for move in moves]
        else:
            row, column = layout.row, layout.column
            distances = [
                abs(row[targets[move]] - row[pacman]) + abs(column[targets[move]] - column[pacman])
                for move in moves
            ]
        if state.scared[index]:
            best_distance = max(distances)
            prob_best = self.prob_scared_flee
        else:
            best_distance = min(distances)
            prob_best = self.prob_attack
        draw = self._uniform()
        if draw < prob_best:
            best = [move for move, d in zip(moves, distances, strict=True) if d == best_distance]
            return best[min(int(draw / prob_best * len(best)), len(best) - 1)]
        spread = (draw - prob_best) / (1.0 - prob_best)
        return moves[min(int(spread * len(moves)), len(moves) - 1)]

    def __repr__(self) -> str:
        return (
            f"DirectionalGhost(prob_attack={self.prob_attack}, "
            f"prob_scared_flee={self.prob_scared_flee}, distance={self.distance!r})"
        )


class GreedyPacman:
    """Pacman heading for the nearest pellet by maze distance, clear of the ghosts it must fear.

    Each move it looks at the cells its open directions lead to (never into a wall) and takes
    the best by, in order:

    1. *safe*: every threatening ghost is more than ``keep_away`` moves (maze distance) from the
       cell. A ghost threatens unless it stays scared for more than ``scared_margin`` further
       moves: a ghost turns dangerous again the move its scared count runs out;
    2. the distance to its goal from the cell, the nearer the better. The goal is a scared ghost
       within ``chase`` moves (its scared moves left beyond the margin covering the chase), to be
       eaten for +200; else the nearest pellet or power pellet. Ties go to the first direction
       in the order up, right, down, left.

    When no open direction is safe, it takes the one farthest from the nearest threat. It never
    stops while a move exists, and is deterministic (the ghosts are the game's chance).

    Args:
        keep_away: moves a threatening ghost must stay beyond (2: one move of slack past the move
            after pacman's).
        chase: the farthest scared ghost it goes after, in moves.
        scared_margin: scared moves left at or below which a ghost is a threat.
    """

    def __init__(self, keep_away: int = 2, chase: int = 2, scared_margin: int = 2) -> None:
        self.keep_away = check_int("keep_away", keep_away, 0)
        self.chase = check_int("chase", chase, 0)
        self.scared_margin = check_int("scared_margin", scared_margin, 0)

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def __call__(self, state: PacmanState, agent: str) -> int:
        if agent != PACMAN:
            raise ValueError(f"agent={agent!r}: GreedyPacman plays {PACMAN!r}")
        layout = state.layout
        distance = layout.distance
        cell = state.pacman
        margin = self.scared_margin
        threats = [
            g for g, scared in zip(state.ghosts, state.scared, strict=True) if scared <= margin
        ]
        prey = [
            g
            for g, scared in zip(state.ghosts, state.scared, strict=True)
            if scared > margin and distance[cell][g] <= min(self.chase, scared - margin)
        ]
        goals = prey or [*state.pellets, *state.power_pellets]
        best, best_key = STOP, None
        for move in layout.open_directions[cell]:
            to = distance[layout.step[cell][move]]
            nearest_threat = min((to[g] for g in threats), default=UNREACHABLE)
            safe = nearest_threat > self.keep_away
            to_goal = min((to[g] for g in goals), default=0)
            # Safe first; among unsafe moves the farthest from a threat; then the nearest goal.
            key = (safe, nearest_threat if not safe else 0, -to_goal)
            if best_key is None or key > best_key:
                best, best_key = move, key
        return best

    def __repr__(self) -> str:
        return (
            f"GreedyPacman(keep_away={self.keep_away}, chase={self.chase}, "
            f"scared_margin={self.scared_margin})"
        )


def reference_policy() -> GreedyPacman:
    """The game's reference player for the learner agent: :class:`GreedyPacman`'s defaults."""
    return GreedyPacman()


def default_policies(aec: Any) -> dict[str, DirectionalGhost]:
    """A DirectionalGhost (default arguments) for each ghost agent of ``aec``."""
    return {
        agent: DirectionalGhost() for agent in aec.possible_agents if agent.startswith("ghost_")
    }
