"""The learners a run can use, by name: their settings, and how a run builds one and its envs.

::

    get_learner("a2c").config                        # A2CConfig, the dataclass of its settings
    get_learner("a2c").make_config({"num_envs": 4})  # A2CConfig(num_envs=4, ...), validated
    default_learner("pong")                          # "a2c" (the corridor's is "reinforce")

A learner plays an env of its own making (REINFORCE: one learner_env; A2C: ``num_envs`` copies
with stacked frames for pixels) through ``play(env, budget, practice, method, rng, seed,
copies)`` and offers methods what agents/learner_interface.py's ``Learner`` lists.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from practice_bench.games import get_game, learner_env

from .a2c import A2C, A2CConfig, a2c_from_env
from .env_copies import EnvCopies
from .reinforce import Reinforce, ReinforceConfig
from .settings import settings_from_mapping


@dataclass(frozen=True)
class LearnerSpec:
    """A registered learner."""

    name: str
    config: type  # a frozen dataclass of the settings, validated in __post_init__
    summary: str
    # make_env(game, env_kwargs, config) -> the env the learner plays (closed by the caller).
    make_env: Callable[[str, Mapping[str, Any], Any], Any]
    # build(env, config) -> the learner, for that env's observations and actions.
    build: Callable[[Any, Any], Any]

    def make_config(self, options: Mapping[str, Any] | None = None) -> Any:
        """The settings with ``options`` changed; unknown names and bad values raise ValueError."""
        return settings_from_mapping(
            self.config, options or {}, "learner options", f"learner {self.name!r}"
        )

    def config_to_dict(self, config: Any) -> dict[str, Any]:
        """Every setting, JSON-ready (tuples as lists)."""
        return {
            name: list(value) if isinstance(value, tuple) else value
            for name, value in dataclasses.asdict(config).items()
        }


def _reinforce_env(game: str, kwargs: Mapping[str, Any], config: ReinforceConfig) -> Any:
    return learner_env(game, **kwargs)


def _build_reinforce(env: Any, config: ReinforceConfig) -> Reinforce:
    space = env.observation_space
    return Reinforce(
        int(np.prod(space.shape)), int(env.action_space.n), config, (space.low, space.high)
    )


def _a2c_env(game: str, kwargs: Mapping[str, Any], config: A2CConfig) -> EnvCopies:
    return EnvCopies(game, kwargs, config.num_envs, config.frame_stack, config.grid_stack)


def _build_a2c(env: EnvCopies, config: A2CConfig) -> A2C:
    return a2c_from_env(env, config)


LEARNERS: dict[str, LearnerSpec] = {
    spec.name: spec
    for spec in (
        LearnerSpec(
            "reinforce",
            ReinforceConfig,
            "REINFORCE with a value baseline, one env (the paper's corridor agent)",
            _reinforce_env,
            _build_reinforce,
        ),
        LearnerSpec(
            "a2c",
            A2CConfig,
            "A2C over env copies, OpenAI baselines' defaults (the paper's Atari agent)",
            _a2c_env,
            _build_a2c,
        ),
    )
}

# Every game not named here runs A2C by default.
_DEFAULT_LEARNERS = {"corridor_v1": "reinforce"}


def known_learners() -> str:
    return ", ".join(LEARNERS)


def get_learner(name: str) -> LearnerSpec:
    """The learner registered as ``name``; a ValueError listing the known ones otherwise."""
    if not isinstance(name, str) or name not in LEARNERS:
        raise ValueError(f"unknown learner {name!r}; known learners: {known_learners()}")
    return LEARNERS[name]


def default_learner(game: str) -> str:
    """The learner a game runs when a run names none: REINFORCE on the corridor, A2C elsewhere."""
    return _DEFAULT_LEARNERS.get(get_game(game).env_id, "a2c")
