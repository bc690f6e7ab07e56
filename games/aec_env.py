"""What every game shares: the AEC bookkeeping around a plain rules core, and the policy protocol.

A game's rules live in a :class:`Game` (state, moves, rewards, observations; no AEC bookkeeping).
:class:`CycleAECEnv` adapts it to PettingZoo's AEC API the same way for every game:

* every live agent acts once per *cycle*, in the fixed order of ``Game.agents``;
* ``Game.act`` is called as each agent acts (a game may apply the move at once, as PacMan does, or
  hold it until the cycle is complete, as Pong does);
* after the last agent of the cycle acts, ``Game.advance`` completes the cycle; only then are
  rewards assigned, terminations and truncations set and infos refreshed, so ``last()`` returns to
  each agent the reward accumulated since its previous action;
* the episode is truncated when ``max_cycles`` cycles have completed without termination;
* once an episode is over, every agent must take one dead step (``step(None)``) and is removed.

It also holds the argument values every game shares (``VARIANTS``, ``OBS_TYPES``) and their checks.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, ClassVar, Protocol, runtime_checkable

import gymnasium
import numpy as np
from gymnasium.utils import seeding
from pettingzoo import AECEnv
from pettingzoo.utils import wrappers
from pettingzoo.utils.conversions import parallel_wrapper_fn

RENDER_MODES = ("human", "rgb_array")
OBS_TYPES = ("pixels", "features")
VARIANTS = ("match", "practice")  # every game is played as a match or practised


class Game(Protocol):
    """The rules of one episode. Built fresh on every reset from the env's seeded generator."""

    agents: tuple[str, ...]  # the agents acting this episode, in their order within a cycle
    state: Any  # the typed state scripted policies read; documented by each game
    terminated: bool  # the episode reached a terminal state (set by act or advance)
    rewards: dict[str, float]  # each agent's reward for the cycle just completed

    def act(self, agent: str, action: int) -> None:
        """Take one agent's (already validated) action; ignored once terminated."""

    def advance(self) -> None:
        """Complete the cycle after every agent has acted: move the world, set rewards."""

    def observe(self, agent: str) -> np.ndarray:
        """The agent's observation of the current state."""

    def info(self, agent: str) -> dict[str, Any]:
        """Counters for analysis (hits, pellets eaten, ...)."""

    def render_rgb(self) -> np.ndarray:
        """A colour frame, H x W x 3 uint8 (pygame may be imported here and only here)."""


@runtime_checkable
class ScriptedPolicy(Protocol):
    """A policy shipped with a game (the Pong CPU, the PacMan ghosts): a callable on the game state.

    ``reset`` is called at the start of every episode with a generator derived from the episode's
    seed, so that a policy's randomness replays under ``reset(seed=...)``.
    """

    def reset(self, rng: np.random.Generator) -> None: ...

    def __call__(self, state: Any, agent: str) -> int: ...


class UniformRandomPlayer:
    """Every action with equal probability, drawn from the generator ``reset`` gives it: the
    uniformly random player, one end of each game's score range (a suite's ``random_score``).

    Args:
        n_actions: the size of the agent's ``Discrete`` action space.
    """

    def __init__(self, n_actions: int) -> None:
        self.n_actions = check_int("n_actions", n_actions, 1)
        self._rng: np.random.Generator | None = None

    def reset(self, rng: np.random.Generator) -> None:
        self._rng = rng

    def __call__(self, state: Any, agent: str) -> int:
        if self._rng is None:
            raise RuntimeError("UniformRandomPlayer.reset(rng) must be called before it acts")
        return int(self._rng.integers(self.n_actions))

    def __repr__(self) -> str:
        return f"UniformRandomPlayer(n_actions={self.n_actions})"


def env_metadata(name: str, render_fps: int) -> dict[str, Any]:
    """The PettingZoo metadata of a game's env."""
    return {**CycleAECEnv.metadata, "name": name, "render_fps": render_fps}


def check_choice(name: str, value: object, allowed: tuple[object, ...]) -> None:
    """Raise a ValueError naming the bad argument value and the allowed ones."""
    if value not in allowed:
        raise ValueError(f"{name}={value!r} is not allowed; choose one of {list(allowed)}")


# An episode past this many cycles is a typo, not a study (Pong's longest match: 27,000).
MAX_CYCLES = 10_000_000


def check_int(name: str, value: object, minimum: int, maximum: int | None = None) -> int:
    """Raise a ValueError unless ``value`` is an integer >= minimum (and <= maximum)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise ValueError(f"{name}={value!r} is not allowed; it must be an integer >= {minimum}")
    if maximum is not None and value > maximum:
        raise ValueError(
            f"{name}={value!r} is not allowed; it must be at most {maximum:,} (larger values are "
            "beyond any study's and would run for days)"
        )
    return int(value)


def check_fraction(name: str, value: object, meaning: str) -> float:
    """Raise a ValueError unless ``value`` is a real number in [0, 1]; ``meaning`` says what it
    is a fraction of, for the message."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating):
        raise ValueError(f"{name}={value!r} is not allowed; it must be in [0, 1], {meaning}")
    if not 0.0 <= value <= 1.0:
        raise ValueError(f"{name}={value!r} is not allowed; it must be in [0, 1], {meaning}")
    return float(value)


class CycleAECEnv(AECEnv[str, np.ndarray, int]):
    """AEC adapter shared by the games; a subclass builds its :class:`Game` in ``_new_game``.

    Subclasses set ``metadata`` (``env_metadata(name, fps)``), ``possible_agents``,
    ``observation_spaces``, ``action_spaces`` and ``action_meanings`` (one name per action, used in
    error messages) in ``__init__``. A game whose ``max_cycles`` defaults to None computes the
    default in ``default_max_cycles``, which its ``__init__`` and :meth:`resolve_max_cycles` share.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": list(RENDER_MODES),
        "render_fps": 30,
        "is_parallelizable": True,  # the world moves only once per cycle, after every agent acted
    }
    action_meanings: tuple[str, ...]
    observation_spaces: dict[str, gymnasium.spaces.Space[Any]]
    action_spaces: dict[str, gymnasium.spaces.Space[Any]]

    def __init__(self, max_cycles: int, render_mode: str | None) -> None:
        super().__init__()
        self.max_cycles = check_int("max_cycles", max_cycles, 1, MAX_CYCLES)
        if render_mode is not None:
            check_choice("render_mode", render_mode, (None, *RENDER_MODES))
        self.render_mode = render_mode
        self._window: Any = None
        self._np_random: np.random.Generator | None = None
        self.game: Any = None

    # -- to be provided by each game -------------------------------------------------------------

    def _new_game(self, rng: np.random.Generator) -> Game:
        raise NotImplementedError

    @staticmethod
    def default_max_cycles() -> int:
        """The episode's step limit when ``max_cycles`` is None; its parameters are the
        constructor arguments it depends on (e.g. ``variant``), by name."""
        raise NotImplementedError("this game has no default for max_cycles=None")

    @classmethod
    def data_files(cls, kwargs: Mapping[str, Any]) -> dict[str, Path]:
        """The files an env built with ``kwargs`` reads, by argument (none by default): results
        record their content, so that an edited file is never served as the same run."""
        return {}

    # -- the episode limit, without building an env ------------------------------------------------

    @classmethod
    def resolve_max_cycles(cls, kwargs: Mapping[str, Any]) -> int:
        """The ``max_cycles`` an env built with ``kwargs`` has, computed without building it.

        The constructor's own defaults fill in what ``kwargs`` leaves out (an unknown keyword is a
        TypeError, as it is for the constructor); the other arguments are not validated.
        """
        arguments = inspect.signature(cls).bind(**kwargs)
        arguments.apply_defaults()
        values = arguments.arguments
        max_cycles = values["max_cycles"]
        if max_cycles is None:
            depends_on = inspect.signature(cls.default_max_cycles).parameters
            max_cycles = cls.default_max_cycles(**{name: values[name] for name in depends_on})
        return check_int("max_cycles", max_cycles, 1, MAX_CYCLES)

    # -- what the learner view and scripted policies read ------------------------------------------

    @property
    def game_state(self) -> Any:
        """The current episode's typed state, the argument of every scripted policy.

        (Not ``state``: PettingZoo's ``AECEnv.state()`` is the global observation array.)
        """
        return self.game.state

    def cumulative_reward(self, agent: str) -> float:
        """The reward ``agent`` accumulated since its previous action: what ``last()`` returns."""
        return self._cumulative_rewards[agent]

    # -- PettingZoo API ----------------------------------------------------------------------------

    def observation_space(self, agent: str) -> gymnasium.spaces.Space[Any]:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Space[Any]:
        return self.action_spaces[agent]

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> None:
        if seed is not None or self._np_random is None:
            self._np_random, _ = seeding.np_random(seed)
        game = self._new_game(self._np_random)
        self.game = game
        self.agents = list(game.agents)
        self._cycle_order = tuple(game.agents)
        self._turn = 0
        self.num_cycles = 0
        self.rewards = dict.fromkeys(self.agents, 0.0)
        self._cumulative_rewards = dict.fromkeys(self.agents, 0.0)
        self.terminations = dict.fromkeys(self.agents, False)
        self.truncations = dict.fromkeys(self.agents, False)
        self.infos = {agent: game.info(agent) for agent in self.agents}
        self.agent_selection = self.agents[0]
        if self.render_mode == "human":
            self.render()

    def step(self, action: int | None) -> None:
        agent = self.agent_selection
        if self.terminations[agent] or self.truncations[agent]:
            self._was_dead_step(action)
            return
        self.game.act(agent, self._checked_action(agent, action))
        self._cumulative_rewards[agent] = 0.0
        self._turn += 1
        if self._turn == len(self._cycle_order):
            self._complete_cycle()
        else:
            for other in self.rewards:
                self.rewards[other] = 0.0
        self.agent_selection = self._cycle_order[self._turn]
        if self.render_mode == "human":
            self.render()

    def _complete_cycle(self) -> None:
        game = self.game
        game.advance()
        self._turn = 0
        self.num_cycles += 1
        terminated = game.terminated
        truncated = not terminated and self.num_cycles >= self.max_cycles
        for agent in self._cycle_order:
            reward = game.rewards[agent]
            self.rewards[agent] = reward
            self._cumulative_rewards[agent] += reward
            self.terminations[agent] = terminated
            self.truncations[agent] = truncated
            self.infos[agent] = game.info(agent)

    def _checked_action(self, agent: str, action: object) -> int:
        space = self.action_spaces[agent]
        n = space.n  # type: ignore[attr-defined]
        if isinstance(action, bool) or not isinstance(action, int | np.integer):
            if isinstance(action, np.ndarray) and action.shape == () and action.dtype.kind in "iu":
                action = int(action)
            else:
                raise ValueError(self._action_error(agent, action))
        if not 0 <= action < n:
            raise ValueError(self._action_error(agent, action))
        return int(action)

    def _action_error(self, agent: str, action: object) -> str:
        allowed = ", ".join(f"{i} ({name})" for i, name in enumerate(self.action_meanings))
        return f"action {action!r} for agent {agent!r} is out of range; allowed actions: {allowed}"

    def observe(self, agent: str) -> np.ndarray:
        return self.game.observe(agent)

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; pass render_mode=...")
            return None
        if self.game is None:
            raise RuntimeError("call reset() before render()")
        frame = self.game.render_rgb()
        if self.render_mode == "rgb_array":
            return frame
        if self._window is None:
            from .render import HumanWindow

            self._window = HumanWindow(type(self).__name__, self.metadata["render_fps"])
        self._window.show(frame)
        return None

    def close(self) -> None:
        if self._window is not None:
            self._window.close()
            self._window = None


class ClearOutOfBoundsWrapper(wrappers.AssertOutOfBoundsWrapper[str, np.ndarray, int]):
    """PettingZoo's out-of-bounds wrapper, raising a ValueError that names the action and the
    allowed ones instead of a bare assertion."""

    def step(self, action: int | None) -> None:
        agent = self.agent_selection
        if self.terminations[agent] or self.truncations[agent]:
            if action is not None:
                raise ValueError(f"agent {agent!r} is done; its only valid action is None")
        elif not self.action_space(agent).contains(action):
            raise ValueError(self.unwrapped._action_error(agent, action))  # type: ignore[attr-defined]
        self.env.step(action)


def module_constructors(
    raw_env: Callable[..., CycleAECEnv],
) -> tuple[Callable[..., AECEnv], Callable[..., Any]]:
    """PettingZoo's ``env`` (order-enforcing and out-of-bounds wrappers) and ``parallel_env``."""

    def env(**kwargs: Any) -> AECEnv:
        wrapped: AECEnv = ClearOutOfBoundsWrapper(raw_env(**kwargs))
        return wrappers.OrderEnforcingWrapper(wrapped)

    env.__doc__ = f"The wrapped AEC env; keyword arguments as ``{raw_env.__name__}``."
    return env, parallel_wrapper_fn(env)


def reset_policies(policies: Mapping[str, ScriptedPolicy], rng: np.random.Generator) -> None:
    """Reset scripted policies with independent generators derived from an episode's generator."""
    for policy, policy_rng in zip(policies.values(), rng.spawn(len(policies)), strict=True):
        policy.reset(policy_rng)
