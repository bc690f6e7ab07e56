"""The games of practice-bench, each a PettingZoo AEC env, with the registry and the learner view.

``import practice_bench.games`` registers every game (idempotently, so importing it again or
from several places is harmless):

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

import gymnasium
import pettingzoo
from pettingzoo.utils.deprecated_module import DeprecatedEnv

from .base import VARIANTS, ScriptedPolicy
from .learner import LearnerEntryPoint, LearnerEnv, learner_env, learner_vector_env
from .registry import GAMES, GameSpec, get_game, known_games

__all__ = [
    "GAMES",
    "GameSpec",
    "LearnerEntryPoint",
    "LearnerEnv",
    "ScriptedPolicy",
    "get_game",
    "known_games",
    "learner_env",
    "learner_vector_env",
]


class RetiredModule:
    """What ``from practice_bench.games import pong_v0`` gives once pong_v1 replaced it: a module
    whose constructors raise ``DeprecatedEnv`` naming pong_v1 and what changed."""

    def __init__(self, message: str) -> None:
        self.message = message

    def _refuse(self, *args: Any, **kwargs: Any) -> Any:
        raise DeprecatedEnv(self.message)

    env = raw_env = parallel_env = default_policies = _refuse


def __getattr__(name: str) -> RetiredModule:
    for spec in GAMES.values():
        version = spec.retired_ids().get(name)
        if version is not None and "/" not in name:
            return RetiredModule(spec.retired_message(version))
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _register_with_pettingzoo() -> None:
    for spec in GAMES.values():
        if spec.pettingzoo_id not in pettingzoo.aec_registry:
            pettingzoo.register("aec", spec.pettingzoo_id, entry_point=f"{spec.module_name}:env")
        if spec.pettingzoo_id not in pettingzoo.parallel_registry:
            pettingzoo.register(
                "parallel", spec.pettingzoo_id, entry_point=f"{spec.module_name}:parallel_env"
            )


def _register_with_gymnasium() -> None:
    for spec in GAMES.values():
        for variant in VARIANTS:
            env_id = spec.gymnasium_id(variant)
            if env_id not in gymnasium.registry:
                gymnasium.register(env_id, entry_point=LearnerEntryPoint(spec.name, variant))


_register_with_pettingzoo()
_register_with_gymnasium()
