"""duel_v0: the game author's template, a whole practice-bench game in one file.

    python examples/new_game.py

Two players, ``left_0`` and ``right_0``, each show 0 or 1 at once every cycle. After the cycle
``left_0`` gains the difference, ``left - right``, and ``right_0`` loses it. The match ends when
the left player's score reaches ``target``. In practice the rules are the same and every reward is
0. ``right_0`` is scripted (:class:`CoinPolicy`) unless a learner takes it; showing 1 always is the
reference player (it never loses a point).

This docstring is the game's manual, as every game module's is (``help(duel_v0)``): its agents,
spaces, reward timing, arguments and version history.

============================  ===========================================================
Agents                        ``["left_0", "right_0"]``; ``default_policies`` drives right_0
Actions                       ``Discrete(2)``: 0 "zero", 1 "one"
Observation                   ``features``: ``[score, cycle]``, float32 (bounded by
                              ``MAX_CYCLES + 1``); ``pixels``: ``Box(0, 255, (8, 16, 1),
                              uint8)``, a bar as long as the score
Reward                        ``left - right`` for left_0 and its negative for right_0, when the
                              cycle completes; 0 in practice
Termination                   left_0's score reaches ``target``; truncation at ``max_cycles``
============================  ===========================================================

Arguments:
    variant: "match" or "practice" (the same rules, reward 0).
    target: the left score that ends the match (10).
    obs_type: "features" or "pixels".
    max_cycles: truncate after this many cycles (50).
    render_mode: None, "rgb_array" (a 4 x 4 frame, redder as the score grows) or "human".

Version history:
    v0: first version.

**How this file maps to a game folder.** A real game splits the sections below into one file per
role, the same names in every folder (games/pong/, games/pacman/, games/corridor/): constants.py,
state.py, rules.py, observation.py, viewer.py, policies.py and env.py, with the folder's
``__init__.py`` listing them; the versioned module (games/pong_v1.py) is the manual and the
module-level names the registry checks (:class:`~practice_bench.games.registry.GameModule`).
Adding a built-in game then touches its folder, its versioned module and one ``GameSpec`` in
``BUILT_IN_GAMES`` (games/registry.py); a game in another package calls
:func:`~practice_bench.games.registry.register_game` with its spec instead, as :func:`main` does.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from gymnasium import spaces

from practice_bench.games.aec_env import (
    MAX_CYCLES,
    OBS_TYPES,
    VARIANTS,
    CycleAECEnv,
    check_choice,
    check_int,
    env_metadata,
    module_constructors,
)
from practice_bench.games.registry import GameSpec

# --- constants.py: every fixed number, so that rules, drawers and env agree on one value ----------

ZERO, ONE = 0, 1  # the actions
ACTION_MEANINGS = ("zero", "one")  # CycleAECEnv names them in its out-of-range errors
# The feature space's bound: a score moves by at most 1 a cycle from 0 or 1, a cycle count by 1.
SCORE_LIMIT = MAX_CYCLES + 1
PIXEL_SHAPE = (8, 16, 1)  # height, width, channels last as Gymnasium's image spaces are
DEFAULT_TARGET = 10  # longer than PettingZoo's max_cycles_test, which truncates after 4 cycles
DEFAULT_MAX_CYCLES = 50

# --- state.py: the typed state and the agents' names, documented once -----------------------------

# PettingZoo's <descriptor>_<number> names: its api_test warns about any others.
LEFT, RIGHT = "left_0", "right_0"
AGENTS = (LEFT, RIGHT)


@dataclass(slots=True)
class DuelState:
    """What scripted policies and drawers read; one object per episode, updated in place."""

    score: int  # left_0's score so far
    cycle: int = 0  # cycles completed
    shown: dict[str, int] = field(default_factory=dict)  # the actions of the current cycle


# --- rules.py: pure rule functions, and the rules core (base.Game) that plays one episode ---------


def gain(left: int, right: int) -> int:
    """left_0's gain from one cycle: the difference of what the two showed."""
    return left - right


class DuelGame:
    """One episode: the :class:`~practice_bench.games.aec_env.Game` of duel_v0.

    ``act`` only records an action, so both players act on the same state; ``advance`` applies
    the cycle once every agent has acted, which is when CycleAECEnv assigns rewards.
    """

    def __init__(
        self,
        agents: tuple[str, str],
        practice: bool,
        target: int,
        drawer: Any,
        rng: np.random.Generator,
    ) -> None:
        self.agents = agents  # the env's names: the game and the env's spaces never disagree
        self.practice = practice
        self.target = target
        self._drawer = drawer
        # A random start, drawn from the env's seeded generator, so that reset(seed=...) matters.
        self.state = DuelState(score=int(rng.integers(0, 2)))
        self.terminated = False
        self.rewards = dict.fromkeys(self.agents, 0.0)

    def act(self, agent: str, action: int) -> None:
        self.state.shown[agent] = action

    def advance(self) -> None:
        state = self.state
        left, right = self.agents
        change = gain(state.shown[left], state.shown[right])
        state.score += change
        state.cycle += 1
        reward = 0.0 if self.practice else float(change)
        self.rewards = {left: reward, right: -reward}
        self.terminated = state.score >= self.target

    def observe(self, agent: str) -> np.ndarray:
        return self._drawer.draw(self.state, agent)

    def info(self, agent: str) -> dict[str, Any]:
        # Numbers only: TorchRL turns infos into tensors, and a string breaks it.
        return {"score": self.state.score}

    def render_rgb(self) -> np.ndarray:
        return draw_frame(self.state)


# --- observation.py: what agents see, with numpy: the space and one drawer per obs_type -----------


def observation_space(obs_type: str) -> spaces.Box:
    if obs_type == "pixels":
        return spaces.Box(0, 255, PIXEL_SHAPE, dtype=np.uint8)
    return spaces.Box(-SCORE_LIMIT, SCORE_LIMIT, shape=(2,), dtype=np.float32)


class FeatureDrawer:
    """``[score, cycle]`` as float32; both players see the same numbers."""

    def draw(self, state: DuelState, agent: str) -> np.ndarray:
        return np.array([state.score, state.cycle], dtype=np.float32)


class PixelDrawer:
    """A grey bar as long as the score (clipped to the frame), centred at score 0."""

    def draw(self, state: DuelState, agent: str) -> np.ndarray:
        frame = np.zeros(PIXEL_SHAPE, dtype=np.uint8)
        middle = PIXEL_SHAPE[1] // 2
        end = min(max(middle + state.score, 0), PIXEL_SHAPE[1])
        frame[:, min(middle, end) : max(middle, end)] = 255
        return frame


# --- viewer.py: what people see; a real game imports pygame here, and only when drawing -----------


def draw_frame(state: DuelState) -> np.ndarray:
    """A 4 x 4 colour frame, redder as the score moves away from 0."""
    frame = np.zeros((4, 4, 3), dtype=np.uint8)
    frame[..., 0] = min(abs(state.score) * 10, 255)
    return frame


# --- policies.py: the scripted players, each a base.ScriptedPolicy on the game state --------------


class CoinPolicy:
    """Shows 1 with probability ``p``, drawn from the generator ``reset`` gives it, so that an
    episode replays under ``reset(seed=...)``."""

    def __init__(self, p: float = 0.5) -> None:
        self.p = p
        self.rng = np.random.default_rng()

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def __call__(self, state: DuelState, agent: str) -> int:
        return int(self.rng.random() < self.p)

    def __repr__(self) -> str:
        return f"CoinPolicy(p={self.p})"


def default_policies(aec: Any) -> dict[str, CoinPolicy]:
    """The opponent every learner of left_0 meets: a fair coin."""
    return {RIGHT: CoinPolicy()}


def reference_policy() -> CoinPolicy:
    """Always 1: it never loses a point, so no policy scores more against any opponent."""
    return CoinPolicy(p=1.0)


# --- env.py: the AEC adapter; CycleAECEnv does the AEC bookkeeping, the env checks arguments ------


class DuelEnv(CycleAECEnv):
    """duel_v0 as an AEC env; the module docstring is its manual."""

    metadata = env_metadata("duel_v0", render_fps=4)
    action_meanings = ACTION_MEANINGS

    def __init__(
        self,
        variant: str = "match",
        target: int = DEFAULT_TARGET,
        obs_type: str = "features",
        max_cycles: int = DEFAULT_MAX_CYCLES,
        render_mode: str | None = None,
    ) -> None:
        # Bad arguments fail here, naming the value and the allowed ones (GameSpec.check_kwargs).
        check_choice("variant", variant, VARIANTS)
        check_choice("obs_type", obs_type, OBS_TYPES)
        self.target = check_int("target", target, 1)
        super().__init__(max_cycles=max_cycles, render_mode=render_mode)
        self.practice = variant == "practice"
        self._drawer = PixelDrawer() if obs_type == "pixels" else FeatureDrawer()
        self.possible_agents = list(AGENTS)
        # One space object per agent, so that seeding one agent's space leaves the others alone.
        self.observation_spaces = {agent: observation_space(obs_type) for agent in AGENTS}
        self.action_spaces = {agent: spaces.Discrete(len(ACTION_MEANINGS)) for agent in AGENTS}

    def _new_game(self, rng: np.random.Generator) -> DuelGame:
        agents = (self.possible_agents[0], self.possible_agents[1])
        return DuelGame(agents, self.practice, self.target, self._drawer, rng)


# --- the versioned module (games/<name>_v<N>.py): the names registry.GameModule asks for ----------

raw_env = DuelEnv
env, parallel_env = module_constructors(raw_env)

# --- the registry entry: the one place the game's names, ids and tested arguments come from -------

SPEC = GameSpec(
    name="duel",
    version=0,
    learner_agent=LEFT,
    summary="the game author's template: two players show 0 or 1, left gains the difference",
    # The argument combinations the compliance tests run PettingZoo's api_test on.
    configurations=(
        {"variant": "match", "obs_type": "features"},
        {"variant": "match", "obs_type": "pixels"},
        {"variant": "practice"},
    ),
    module=__name__,  # where the registry imports this module from, as it does a built-in game's
)


def main(episodes: int = 3, seed: int = 0) -> dict[str, Any]:
    """Register the game as another package would, then play it through both registries: one
    PettingZoo AEC match of the reference player against the default policies, and the reference
    player's matches in the Gymnasium learner view."""
    import gymnasium
    import pettingzoo

    from practice_bench.games import LearnerEnv, register_game
    from practice_bench.games.aec_env import reset_policies

    register_game(SPEC)
    aec = pettingzoo.make("aec", SPEC.pettingzoo_id)
    aec.reset(seed=seed)
    players = {LEFT: reference_policy(), **default_policies(aec)}
    reset_policies(players, np.random.default_rng(seed))
    for agent in aec.agent_iter():
        _, _, terminated, truncated, _ = aec.last()
        done = terminated or truncated
        aec.step(None if done else players[agent](aec.unwrapped.game_state, agent))
    learner = gymnasium.make(SPEC.gymnasium_id("match"))
    view = learner.unwrapped
    assert isinstance(view, LearnerEnv)  # what every game's Gymnasium id builds
    player = reference_policy()
    returns = []
    for episode in range(episodes):
        learner.reset(seed=seed + episode)
        player.reset(np.random.default_rng(seed + episode))
        total, done = 0.0, False
        while not done:
            action = player(view.aec.game_state, LEFT)
            _, reward, terminated, truncated, _ = learner.step(action)
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
    return {
        "pettingzoo_cycles": aec.unwrapped.num_cycles,
        "pettingzoo_score": aec.unwrapped.game_state.score,
        "reference_returns": returns,
    }


if __name__ == "__main__":
    print(main())
