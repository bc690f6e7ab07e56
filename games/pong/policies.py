"""Pong's scripted policies: the CPU paddle, which tracks the ball late and slowly like Atari
Pong's computer, and the policies ``learner_env`` gives the agents it does not train."""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np

from .rules import DOWN, STAY, UP
from .state import OPPONENT, PLAYER, PongState


class ScriptedCPU:
    """A Pong paddle controller: a callable on :class:`PongState` returning stay/up/down.

    It moves its paddle towards the height where it saw the ball ``reaction_delay`` decisions
    ago, and stays put once that height is within half a paddle step of the paddle's centre. It
    may move in only a ``speed`` fraction of decisions, so its average speed is that fraction of
    a paddle's (resting banks at most one move). Serves and flat returns it nearly always meets;
    steep, fast returns off a paddle's edge outrun it, which is how a good player beats it.

    It plays the paddle of the ``agent`` it is called with ("player" on the right, "opponent" on
    the left); one instance controls one paddle. It is deterministic: ``reset(rng)`` only clears
    its memory of the ball for a new episode.
    """

    def __init__(self, reaction_delay: int = 1, speed: float = 0.9) -> None:
        if isinstance(reaction_delay, bool) or not isinstance(reaction_delay, int):
            raise ValueError(f"reaction_delay={reaction_delay!r} must be an integer >= 0")
        if reaction_delay < 0:
            raise ValueError(f"reaction_delay={reaction_delay!r} must be an integer >= 0")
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


def default_policies(aec: Any) -> dict[str, ScriptedCPU]:
    """A fresh ScriptedCPU for every agent: learner_env drives the agents it does not train."""
    return {agent: ScriptedCPU() for agent in aec.possible_agents}
