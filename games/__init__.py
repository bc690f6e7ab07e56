"""The games of practice-bench, each a PettingZoo AEC env, with the registry and the learner view.

``import practice_bench.games`` registers every built-in game (``registry.BUILT_IN_GAMES``, one
``GameSpec`` each; idempotently, so importing it again or from several places is harmless):

* in PettingZoo's registry: ``pettingzoo.make("aec", "practice_bench/pong-v1")`` and
  ``pettingzoo.make("parallel", ...)`` build the multi-agent env;
* in Gymnasium's registry, one id per game and variant for the single-agent learner view
  (``GameSpec.gymnasium_id``): ``gymnasium.make("practice_bench/PongMatch-v1", obs_type=...)``
  and ``gymnasium.make_vec(...)``; the id
  ``"practice_bench.games:practice_bench/PongMatch-v1"`` makes ``gymnasium.make`` import this
  package first, for scripts that take nothing but an id.

Retired versions (``pong_v0``) are refused with a message naming the current one: their
constructors raise PettingZoo's ``DeprecatedEnv``, as PettingZoo's own superseded modules do.
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.deprecated_module import DeprecatedEnv

from .aec_env import ScriptedPolicy
from .learner_view import LearnerEntryPoint, LearnerEnv, learner_env, learner_vector_env
from .registry import (
    BUILT_IN_GAMES,
    GAMES,
    GameModule,
    GameSpec,
    get_game,
    known_games,
    register_game,
    unregister_game,
)

__all__ = [
    "BUILT_IN_GAMES",
    "GAMES",
    "GameModule",
    "GameSpec",
    "LearnerEntryPoint",
    "LearnerEnv",
    "ScriptedPolicy",
    "get_game",
    "known_games",
    "learner_env",
    "learner_vector_env",
    "register_game",
    "unregister_game",
]


class RetiredModule:
    """What ``from practice_bench.games import pong_v0`` gives once pong_v1 replaced it: a module
    whose constructors raise ``DeprecatedEnv`` naming pong_v1 and what changed."""

    def __init__(self, message: str) -> None:
        self.message = message

    def _refuse(self, *args: Any, **kwargs: Any) -> Any:
        raise DeprecatedEnv(self.message)

    env = raw_env = parallel_env = default_policies = reference_policy = _refuse


def __getattr__(name: str) -> RetiredModule:
    for spec in GAMES.values():
        version = spec.retired_ids().get(name)
        if version is not None and "/" not in name:
            return RetiredModule(spec.retired_message(version))
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


for _spec in BUILT_IN_GAMES:
    register_game(_spec)
