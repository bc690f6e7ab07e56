"""The single-agent learner view of a game: one agent learns, scripted policies drive the rest.

``learner_env("pong_v0", obs_type="features")`` is a Gymnasium env; ``learner_vector_env(...)`` a
batch of them with same-step autoreset, for A2C. Both step the game's raw AEC env, so what a
learner sees is exactly what the PettingZoo env gives that agent: the reward it reads is the reward
accumulated since its previous action, and the episode ends when the AEC env ends it.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from types import ModuleType
from typing import Any

import gymnasium
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .base import ScriptedPolicy, reset_policies
from .registry import GameSpec, get_game


class LearnerEnv(gymnasium.Env[np.ndarray, int]):
    """One agent of a game as a Gymnasium env.

    Args:
        game: a game module, its registered name ("pong", "pong_v0") or GameSpec.
        agent: the learning agent; default the game's learner agent ("player", "pacman").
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
        aec = self.aec
        agent = self.agent
        if aec.terminations[agent] or aec.truncations[agent]:
            raise RuntimeError("the episode is over; call reset() before step()")
        aec.step(action)
        self._play_others()
        reward = float(aec._cumulative_rewards[agent])
        self.episode_return += reward
        self.episode_length += 1
        return (
            aec.observe(agent),
            reward,
            aec.terminations[agent],
            aec.truncations[agent],
            aec.infos[agent],
        )

    def _play_others(self) -> None:
        """Step every other agent with its policy until it is the learner's turn again."""
        aec = self.aec
        learner = self.agent
        while aec.agent_selection != learner:
            other = aec.agent_selection
            if aec.terminations[other] or aec.truncations[other]:
                return
            aec.step(self.policies[other](aec.game.state, other))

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


class LearnerVectorEnv(VectorEnv[np.ndarray, np.ndarray, np.ndarray]):
    """``num_envs`` learner envs stepped in lock-step, with same-step autoreset.

    When an env's episode ends, ``step`` returns the first observation of its next episode and puts
    the last one in ``infos["final_obs"][i]`` (under the mask ``infos["_final_obs"]``), so that A2C
    can bootstrap from truncated episodes; ``infos["episode_return"]`` and
    ``infos["episode_length"]`` hold the finished episode's totals under the mask
    ``infos["_episode"]``.
    """

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.SAME_STEP}  # noqa: RUF012

    def __init__(
        self,
        game: str | ModuleType | GameSpec,
        num_envs: int = 16,
        agent: str | None = None,
        policies: Mapping[str, ScriptedPolicy] | None = None,
        **env_kwargs: Any,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs={num_envs!r} is not allowed; it must be an integer >= 1")
        self.envs = [
            LearnerEnv(game, agent, copy.deepcopy(policies), **env_kwargs) for _ in range(num_envs)
        ]
        self.num_envs = num_envs
        first = self.envs[0]
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.render_mode = first.render_mode
        self._obs = np.zeros(
            (num_envs, *self.single_observation_space.shape),  # type: ignore[misc]
            dtype=self.single_observation_space.dtype,
        )

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if seed is None or isinstance(seed, int | np.integer):
            seeds = [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"{len(seeds)} seeds given for {self.num_envs} envs")
        for i, (env, env_seed) in enumerate(zip(self.envs, seeds, strict=True)):
            self._obs[i], _ = env.reset(seed=env_seed)
        return self._obs.copy(), {}

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        n = self.num_envs
        rewards = np.zeros(n, dtype=np.float64)
        terminations = np.zeros(n, dtype=np.bool_)
        truncations = np.zeros(n, dtype=np.bool_)
        infos: dict[str, Any] = {}
        for i, env in enumerate(self.envs):
            obs, reward, terminated, truncated, _ = env.step(int(actions[i]))
            rewards[i] = reward
            if terminated or truncated:
                terminations[i] = terminated
                truncations[i] = truncated
                if not infos:
                    infos = self._empty_final_infos()
                infos["final_obs"][i] = obs
                infos["_final_obs"][i] = True
                infos["episode_return"][i] = env.episode_return
                infos["episode_length"][i] = env.episode_length
                infos["_episode"][i] = True
                obs, _ = env.reset()
            self._obs[i] = obs
        return self._obs.copy(), rewards, terminations, truncations, infos

    def _empty_final_infos(self) -> dict[str, Any]:
        n = self.num_envs
        return {
            "final_obs": np.zeros_like(self._obs),
            "_final_obs": np.zeros(n, dtype=np.bool_),
            "episode_return": np.zeros(n, dtype=np.float64),
            "episode_length": np.zeros(n, dtype=np.int64),
            "_episode": np.zeros(n, dtype=np.bool_),
        }

    def close_extras(self, **kwargs: Any) -> None:
        for env in self.envs:
            env.close()


def learner_vector_env(
    game: str | ModuleType | GameSpec,
    num_envs: int = 16,
    agent: str | None = None,
    policies: Mapping[str, ScriptedPolicy] | None = None,
    **env_kwargs: Any,
) -> LearnerVectorEnv:
    """A batch of ``num_envs`` learner envs; see :class:`LearnerVectorEnv`."""
    return LearnerVectorEnv(game, num_envs, agent, policies, **env_kwargs)
