"""The games of practice-bench, each a PettingZoo AEC env, with the registry and the learner view.

After ``import practice_bench.games`` every game is also in PettingZoo's own registry:
``pettingzoo.make("aec", "practice_bench/pong-v0", variant="practice")`` and
``pettingzoo.make("parallel", ...)`` build it.
"""

from __future__ import annotations

import pettingzoo

from .base import ScriptedPolicy
from .learner import LearnerEnv, learner_env, learner_vector_env
from .registry import GAMES, GameSpec, get_game, known_games

__all__ = [
    "GAMES",
    "GameSpec",
    "LearnerEnv",
    "ScriptedPolicy",
    "get_game",
    "known_games",
    "learner_env",
    "learner_vector_env",
]


def _register_with_pettingzoo() -> None:
    for spec in GAMES.values():
        if spec.pettingzoo_id not in pettingzoo.aec_registry:
            pettingzoo.register("aec", spec.pettingzoo_id, entry_point=f"{spec.module_name}:env")
        if spec.pettingzoo_id not in pettingzoo.parallel_registry:
            pettingzoo.register(
                "parallel", spec.pettingzoo_id, entry_point=f"{spec.module_name}:parallel_env"
            )


_register_with_pettingzoo()
