"""A two-agent toy game that exercises the shared AEC adapter without any real game's rules.

"left_0" and "right_0" each pick 0 or 1 every cycle; after the cycle "left_0" gains
(a_left - a_right) and "right_0" the opposite. The game terminates when the left player's score
reaches ``target``. "right_0" is driven by :class:`CoinPolicy` unless told otherwise. ``agents``
renames the two (the compliance tests give them names PettingZoo warns about).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from practice_bench.games.base import CycleAECEnv, env_metadata, module_constructors
from practice_bench.games.registry import GameSpec


@dataclass
class ToyState:
    score: int  # left's score so far
    cycle: int  # cycles completed
    pending: dict[str, int]  # actions taken this cycle


class ToyGame:
    def __init__(self, target: int, rng: np.random.Generator, agents: tuple[str, str]) -> None:
        self.agents = agents
        self.target = target
        self.state = ToyState(score=int(rng.integers(0, 2)), cycle=0, pending={})
        self.terminated = False
        self.rewards = dict.fromkeys(agents, 0.0)

    def act(self, agent: str, action: int) -> None:
        self.state.pending[agent] = action

    def advance(self) -> None:
        left, right = self.agents
        gain = self.state.pending[left] - self.state.pending[right]
        self.state.score += gain
        self.state.cycle += 1
        self.rewards = {left: float(gain), right: float(-gain)}
        self.terminated = self.state.score >= self.target

    def observe(self, agent: str) -> np.ndarray:
        return np.array([self.state.score, self.state.cycle], dtype=np.float32)

    def info(self, agent: str) -> dict[str, Any]:
        return {"score": self.state.score}

    def render_rgb(self) -> np.ndarray:
        frame = np.zeros((4, 4, 3), dtype=np.uint8)
        frame[..., 0] = min(abs(self.state.score) * 10, 255)
        return frame


class raw_env(CycleAECEnv):
    metadata = env_metadata("toy_v0", render_fps=1000)
    action_meanings = ("zero", "one")

    def __init__(
        self,
        target: int = 3,
        max_cycles: int = 50,
        render_mode: str | None = None,
        agents: tuple[str, str] = ("left_0", "right_0"),
    ) -> None:
        super().__init__(max_cycles=max_cycles, render_mode=render_mode)
        self.target = target
        self.possible_agents = list(agents)
        box = spaces.Box(-1000, 1000, shape=(2,), dtype=np.float32)
        self.observation_spaces = dict.fromkeys(self.possible_agents, box)
        self.action_spaces = {agent: spaces.Discrete(2) for agent in self.possible_agents}

    def _new_game(self, rng: np.random.Generator) -> ToyGame:
        return ToyGame(self.target, rng, tuple(self.possible_agents))  # type: ignore[arg-type]


env, parallel_env = module_constructors(raw_env)


class CoinPolicy:
    """Plays 1 with probability p: random, so seeding is visible."""

    def __init__(self, p: float = 0.5) -> None:
        self.p = p
        self.rng = np.random.default_rng()

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def __call__(self, state: ToyState, agent: str) -> int:
        return int(self.rng.random() < self.p)


def default_policies(aec: raw_env) -> dict[str, CoinPolicy]:
    return {"right_0": CoinPolicy()}


class ToySpec(GameSpec):
    def load(self) -> Any:
        import sys

        return sys.modules[__name__]


SPEC = ToySpec(name="toy", version=0, learner_agent="left_0", summary="test-only toy game")
