"""The single-agent learner view of a game: one agent learns, scripted policies drive the rest.

``learner_env("pong_v1", obs_type="features")`` is a Gymnasium env, and after ``import
practice_bench.games`` so is ``gymnasium.make("practice_bench/PongMatch-v1", obs_type="features")``
(one id per game and variant, :class:`LearnerEntryPoint`). ``learner_vector_env(...)`` is
Gymnasium's own ``SyncVectorEnv`` of them, with same-step autoreset, for users' own trainers and
Gymnasium's vector wrappers (practice-bench's A2C steps its copies with
``practice_bench.agents.env_copies.EnvCopies`` instead, which budgets each copy). Both step the
game's raw AEC env, so what a learner sees is exactly what the PettingZoo env gives that agent: the
reward it reads is the reward accumulated since its previous action, and the episode ends when the
AEC env ends it.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import gymnasium
import numpy as np
from gymnasium.vector import AutoresetMode, SyncVectorEnv

from .aec_env import VARIANTS, ScriptedPolicy, check_int, reset_policies
from .registry import GameSpec, get_game


class LearnerEnv(gymnasium.Env[np.ndarray, int]):
    """One agent of a game as a Gymnasium env.

    Args:
        game: a game module, its registered name ("pong", "pong_v1") or GameSpec.
        agent: the learning agent; default the game's learner agent ("player_0", "pacman_0").
        policies: scripted policies for other agents, by agent name; agents not named here are
            driven by the game's ``default_policies``.
        **env_kwargs: passed to the game's ``raw_env`` (variant, obs_type, render_mode, ...).
    """

    def __init__(
        self,
        game: str | ModuleType | GameSpec,
        agent: str | None = None,
        policies: Mapping[str, ScriptedPolicy] | None = None,
        **env_kwargs: Any,
    ) -> None:
        self.spec_game = get_game(game)
        module = self.spec_game.load()
        self.game_kwargs = dict(env_kwargs)
        self.aec = module.raw_env(**env_kwargs)
        self.agent = self.spec_game.learner_agent if agent is None else agent
        possible = list(self.aec.possible_agents)
        if self.agent not in possible:
            raise ValueError(f"agent {self.agent!r} is not in this env; its agents are {possible}")
        others = [name for name in possible if name != self.agent]
        chosen = dict(module.default_policies(self.aec))
        for name, policy in (policies or {}).items():
            if name not in others:
                raise ValueError(
                    f"a policy was given for {name!r}, which is not another agent of this env; "
                    f"other agents: {others}"
                )
            chosen[name] = policy
        missing = [name for name in others if name not in chosen]
        if missing:
            raise ValueError(f"no policy for agents {missing}; pass policies={{name: policy}}")
        self.policies = {name: chosen[name] for name in others}
        self.observation_space = self.aec.observation_space(self.agent)
        self.action_space = self.aec.action_space(self.agent)
        self.render_mode = env_kwargs.get("render_mode")
        self.metadata = {
            "render_modes": list(self.aec.metadata["render_modes"]),
            "render_fps": self.aec.metadata.get("render_fps", 30),
        }
        self.episode_return = 0.0
        self.episode_length = 0

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.aec.reset(seed=seed)
        reset_policies(self.policies, self.np_random)
        self.episode_return = 0.0
        self.episode_length = 0
        self._play_others()
        return self.aec.observe(self.agent), self.aec.infos[self.agent]

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        reward, terminated, truncated = self.advance(action)
        return (
            self.aec.observe(self.agent),
            reward,
            terminated,
            truncated,
            self.aec.infos[self.agent],
        )

    def advance(self, action: int) -> tuple[float, bool, bool]:
        """:meth:`step` without building the next observation: (reward, terminated, truncated).

        The game moves exactly as it does in ``step`` (observations are drawn only when asked
        for), so a replay of recorded actions, which needs the rewards and the ends alone, runs
        at the speed of the rules (practice_bench/match_replay.py).
        """
        aec = self.aec
        agent = self.agent
        if aec.terminations[agent] or aec.truncations[agent]:
            raise RuntimeError("the episode is over; call reset() before step()")
        aec.step(action)
        self._play_others()
        reward = float(aec.cumulative_reward(agent))
        self.episode_return += reward
        self.episode_length += 1
        return reward, aec.terminations[agent], aec.truncations[agent]

    def _play_others(self) -> None:
        """Step every other agent with its policy until it is the learner's turn again."""
        aec = self.aec
        learner = self.agent
        while aec.agent_selection != learner:
            other = aec.agent_selection
            if aec.terminations[other] or aec.truncations[other]:
                return
            aec.step(self.policies[other](aec.game_state, other))

    @property
    def max_cycles(self) -> int:
        """The episode's step limit, the AEC env's ``max_cycles`` (one learner step a cycle)."""
        return int(self.aec.max_cycles)

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        return self.aec.render()

    def close(self) -> None:
        self.aec.close()


def learner_env(
    game: str | ModuleType | GameSpec,
    agent: str | None = None,
    policies: Mapping[str, ScriptedPolicy] | None = None,
    **env_kwargs: Any,
) -> LearnerEnv:
    """One agent of ``game`` as a Gymnasium env; see :class:`LearnerEnv`."""
    return LearnerEnv(game, agent, policies, **env_kwargs)


@dataclass(frozen=True)
class LearnerEntryPoint:
    """What Gymnasium's registry calls to build the learner view of one game and variant.

    ``gymnasium.make(GAMES["pong"].gymnasium_id("match"), **kwargs)`` calls it with ``kwargs``,
    :class:`LearnerEnv`'s (``agent``, ``policies``) and the game's (``obs_type``, ...). The id fixes
    the variant, so ``variant=`` is refused rather than letting "PongMatch" build a practice env.
    """

    game: str  # a registered game's short name
    variant: str  # "match" or "practice"

    @property
    def metadata(self) -> dict[str, Any]:
        """The game's render modes and speed, which ``gymnasium.make`` checks ``render_mode`` by."""
        metadata = get_game(self.game).load().raw_env.metadata
        return {
            "render_modes": list(metadata["render_modes"]),
            "render_fps": metadata["render_fps"],
        }

    def __call__(self, **kwargs: Any) -> LearnerEnv:
        if "variant" in kwargs:
            spec = get_game(self.game)
            ids = ", ".join(spec.gymnasium_id(variant) for variant in VARIANTS)
            raise ValueError(
                f"variant={kwargs['variant']!r} is not allowed with "
                f"{spec.gymnasium_id(self.variant)}: its id fixes the variant; the ids are {ids}"
            )
        return LearnerEnv(self.game, variant=self.variant, **kwargs)


def learner_vector_env(
    game: str | ModuleType | GameSpec,
    num_envs: int = 16,
    agent: str | None = None,
    policies: Mapping[str, ScriptedPolicy] | None = None,
    **env_kwargs: Any,
) -> SyncVectorEnv:
    """``num_envs`` learner envs as Gymnasium's ``SyncVectorEnv`` with same-step autoreset.

    When a copy's episode ends, ``step`` returns the first observation of its next episode and
    puts the last one in ``infos["final_obs"]`` (and its info in ``infos["final_info"]``) under the
    mask ``infos["_final_obs"]``, as Gymnasium's vector wrappers expect (``RecordEpisodeStatistics``
    adds ``infos["episode"]``). Each copy gets its own deep copy of ``policies``; ``reset(seed=s)``
    seeds copy i with ``s + i``. The other arguments are :class:`LearnerEnv`'s.
    """
    check_int("num_envs", num_envs, 1)

    def make_copy() -> LearnerEnv:
        return LearnerEnv(game, agent, copy.deepcopy(policies), **env_kwargs)

    return SyncVectorEnv([make_copy] * num_envs, autoreset_mode=AutoresetMode.SAME_STEP)
