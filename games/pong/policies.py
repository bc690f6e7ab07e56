"""Pong's scripted policies: the CPU paddle, which tracks the ball late and slowly like Atari
Pong's computer; the aiming player, the game's reference player; and the policies
``learner_env`` gives the agents it does not train."""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np

from ..aec_env import check_fraction, check_int
from .constants import (
    BALL_RADIUS,
    COURT_HEIGHT,
    DOWN,
    PADDLE_HALF_WIDTH,
    PADDLE_REACH,
    PLAYER_X,
    STAY,
    UP,
)
from .state import OPPONENT, PLAYER, PongState


class ScriptedCPU:
    """A Pong paddle controller: a callable on :class:`PongState` returning stay/up/down.

    It moves its paddle towards the height where it saw the ball ``reaction_delay`` decisions
    ago, and stays put once that height is within half a paddle step of the paddle's centre. It
    may move in only a ``speed`` fraction of decisions, so its average speed is that fraction of
    a paddle's (resting banks at most one move). Serves and flat returns it nearly always meets;
    steep, fast returns off a paddle's edge outrun it, which is how a good player beats it.

    It plays the paddle of the ``agent`` it is called with (player_0 on the right, player_1 on
    the left); one instance controls one paddle. It is deterministic: ``reset(rng)`` only clears
    its memory of the ball for a new episode.
    """

    def __init__(self, reaction_delay: int = 1, speed: float = 0.9) -> None:
        check_int("reaction_delay", reaction_delay, 0)
        if not 0.0 < speed <= 1.0:
            raise ValueError(f"speed={speed!r} must be in (0, 1], a fraction of decisions")
        self.reaction_delay = reaction_delay  # decisions between seeing the ball and acting on it
        self.speed = speed  # the fraction of decisions in which the paddle may move
        self._seen: deque[float] = deque(maxlen=reaction_delay + 1)  # the ball's recent heights
        self._budget = 1.0  # moves available now; it grows by `speed` each decision

    def reset(self, rng: np.random.Generator) -> None:
        self._seen.clear()
        self._budget = 1.0

    def __call__(self, state: PongState, agent: str) -> int:
        if agent == OPPONENT:
            paddle_y = state.opponent_y
        elif agent == PLAYER:
            paddle_y = state.player_y
        else:
            raise ValueError(f"agent={agent!r}: ScriptedCPU plays {PLAYER!r} or {OPPONENT!r}")
        seen = self._seen
        seen.append(state.ball_y)
        gap = seen[0] - paddle_y
        if abs(gap) <= 0.5 * state.paddle_step:
            self._budget = min(1.0, self._budget + self.speed)
            return STAY
        budget = self._budget + self.speed
        if budget < 1.0:
            self._budget = budget
            return STAY
        self._budget = budget - 1.0
        return DOWN if gap > 0.0 else UP


def intercept_y(state: PongState) -> float | None:
    """The height at which the ball will meet the player's paddle face, its bounces off the top
    and bottom walls folded in; None while it travels away from the player."""
    if state.ball_vx <= 0.0:
        return None
    face = PLAYER_X - PADDLE_HALF_WIDTH - BALL_RADIUS
    low, high = BALL_RADIUS, COURT_HEIGHT - BALL_RADIUS
    span = high - low
    y = (state.ball_y + state.ball_vy * (face - state.ball_x) / state.ball_vx - low) % (2 * span)
    return low + (2 * span - y if y > span else y)


class AimingPlayer:
    """The reference player of player_0 (the right paddle): it aims every return.

    It moves its paddle so that the ball will meet it ``edge`` of the way from the paddle's centre
    to its end (in units of PADDLE_REACH), on the end farther from the CPU, so the return leaves
    steep and fast towards the half of the court the CPU is not in; between returns it waits at the
    court's centre. That is what a learner has to discover: where on the paddle to meet the ball,
    given where the opponent is. With ``edge=0.5`` it beats the CPU 21 to 3.2 on average
    (tests/games/test_pong_cpu.py); ``edge=0`` returns off the centre, flat, and wins far fewer
    points. It is deterministic.
    """

    def __init__(self, edge: float = 0.5) -> None:
        self.edge = check_fraction("edge", edge, "a fraction of the paddle's reach")

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def __call__(self, state: PongState, agent: str) -> int:
        if agent != PLAYER:
            raise ValueError(f"agent={agent!r}: AimingPlayer plays {PLAYER!r}, the right paddle")
        y = intercept_y(state)
        if y is None:
            target = COURT_HEIGHT / 2
        else:
            away = 1.0 if state.opponent_y < COURT_HEIGHT / 2 else -1.0
            target = y - away * self.edge * PADDLE_REACH
        gap = target - state.player_y
        if abs(gap) <= state.paddle_step / 2:
            return STAY
        return DOWN if gap > 0 else UP

    def __repr__(self) -> str:
        return f"AimingPlayer(edge={self.edge})"


def reference_policy() -> AimingPlayer:
    """The game's reference player for the learner agent: :class:`AimingPlayer` (edge 0.5)."""
    return AimingPlayer()


def default_policies(aec: Any) -> dict[str, ScriptedCPU]:
    """A fresh ScriptedCPU for every agent: learner_env drives the agents it does not train."""
    return {agent: ScriptedCPU() for agent in aec.possible_agents}
