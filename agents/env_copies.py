"""Copies of one learner env stepped together, each under a budget of its own (A2C's batch).

A2C plays ``num_envs`` copies of the match (or practice) env at once. The schedule gives every copy
its own budget (one match; n practice steps or episodes), and a copy whose budget is spent must sit
out while the others finish theirs. Gymnasium's vector envs, and ``learner_vector_env``, step every
copy every time and reset it as its episode ends, which would begin (and waste) episodes past the
budget; :class:`EnvCopies` steps the copies it is told to, with the same same-step reset.

Pixel observations are stacked here (the games give single frames, channels last as Gymnasium's
image spaces are: (84, 84, 1)): the last ``frame_stack`` frames, oldest first, as Mnih et al.
(2015) pre-process Atari and the paper follows, into [frame_stack, H, W] for the conv trunk; a
fresh episode starts from zeros with its first frame last, as OpenAI baselines' frame stack does.
A feature grid (PacMan's (rows, columns, channels)) is handed on channels first, (channels, rows,
columns), the layout the learners were built and measured on; flat features pass as they are.
With ``grid_stack`` k > 1 the last k grids are handed as one of k * channels channels, the newest
grid's channels first (so a channel index, e.g. A2C's ``grid_centre``, still names the present
cell) and each older grid's after it: a single grid shows where each ghost is, two show where it
is heading. A fresh episode fills the older grids with its first, so nothing seems to move.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated, Any

import gymnasium
import numpy as np
from annotated_types import Ge

from practice_bench.games import learner_env

from .settings import check_value


class EnvCopies:
    """``copies`` learner envs of one game; see the module docstring.

    Args:
        game: a registered game ("pong", "pong_v1").
        kwargs: the env's keyword arguments (variant, obs_type, ...).
        copies: how many copies, >= 1.
        frame_stack: frames per pixel observation (uint8 frames of one channel, H x W x 1);
            feature observations are not stacked by it.
        grid_stack: feature grids per observation (grids only; 1 hands the present grid alone).
    """

    def __init__(
        self,
        game: str,
        kwargs: Mapping[str, Any],
        copies: int,
        frame_stack: int = 4,
        grid_stack: int = 1,
    ) -> None:
        check_value("copies", copies, Annotated[int, Ge(1)])
        check_value("grid_stack", grid_stack, Annotated[int, Ge(1)])
        self.envs = [learner_env(game, **kwargs) for _ in range(copies)]
        self.copies = copies
        space = self.envs[0].observation_space
        if not isinstance(space, gymnasium.spaces.Box):
            raise ValueError(f"{game}: A2C needs Box observations, got {space}")
        # A grey image (H, W, 1) is stacked; a feature grid (H, W, C) is moved to (C, H, W).
        self.stacks = space.dtype == np.uint8 and len(space.shape) == 3 and space.shape[2] == 1
        self.channels_first = not self.stacks and len(space.shape) == 3
        if grid_stack > 1 and not self.channels_first:
            raise ValueError(
                f"grid_stack={grid_stack} stacks feature grids (rows, columns, channels); "
                f"{game} with {dict(kwargs)} observes {space.shape} {space.dtype}: use grid_stack=1"
            )
        self.grid_stack = grid_stack
        if self.stacks:
            self.observation_space: gymnasium.spaces.Box[Any] = gymnasium.spaces.Box(
                0, 255, (frame_stack, *space.shape[:2]), np.uint8
            )
        elif self.channels_first:
            low, high = (
                np.tile(np.moveaxis(b, -1, 0), (grid_stack, 1, 1)) for b in (space.low, space.high)
            )
            self.observation_space = gymnasium.spaces.Box(low, high, dtype=space.dtype)
        else:
            self.observation_space = space
        self.action_space = self.envs[0].action_space
        self._obs = np.zeros((copies, *self.observation_space.shape), self.observation_space.dtype)
        # Each copy's info at the end of its last finished episode (the game's counters: pellets
        # eaten, outcome, ...); None before one has finished. Analysis reads it, learners do not.
        self.final_infos: list[dict[str, Any] | None] = [None] * copies

    def start(self, copies: int, seed: int | None = None) -> np.ndarray:
        """Fresh episodes in copies 0 .. copies-1 (copy i seeded ``seed + i`` when given)."""
        for i in range(copies):
            first, _ = self.envs[i].reset(seed=None if seed is None else seed + i)
            self._begin(i, first)
        return self._obs[:copies].copy()

    def step(
        self, which: np.ndarray, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Step copies ``which`` (indices) with ``actions``; a copy whose episode ends is reset.

        Returns, for those copies: the next observations (a fresh episode's first where one
        ended), rewards, terminated, truncated, and the final observations (zeros where no episode
        ended).
        """
        count = len(which)
        rewards = np.zeros(count, dtype=np.float64)
        terminated = np.zeros(count, dtype=np.bool_)
        truncated = np.zeros(count, dtype=np.bool_)
        final = np.zeros((count, *self._obs.shape[1:]), self._obs.dtype)
        for row, (i, action) in enumerate(zip(which.tolist(), actions.tolist(), strict=True)):
            obs, reward, term, trunc, info = self.envs[i].step(action)
            rewards[row] = reward
            self._push(i, obs)
            if term or trunc:
                self.final_infos[i] = info
                terminated[row], truncated[row] = term, trunc
                final[row] = self._obs[i]
                first, _ = self.envs[i].reset()
                self._begin(i, first)
        return self._obs[which], rewards, terminated, truncated, final

    def _begin(self, i: int, frame: np.ndarray) -> None:
        if self.stacks:
            self._obs[i] = 0
            self._obs[i, -1] = frame[..., 0]
        elif self.channels_first:
            self._obs[i] = np.tile(_channels_first(frame), (self.grid_stack, 1, 1))
        else:
            self._push(i, frame)

    def _push(self, i: int, frame: np.ndarray) -> None:
        if self.stacks:
            self._obs[i, :-1] = self._obs[i, 1:]
            self._obs[i, -1] = frame[..., 0]
        elif self.channels_first:
            if self.grid_stack > 1:
                depth = frame.shape[-1]
                self._obs[i, depth:] = self._obs[i, :-depth]  # the older grids move one back
                self._obs[i, :depth] = _channels_first(frame)
            else:
                self._obs[i] = _channels_first(frame)
        else:
            self._obs[i] = frame

    def close(self) -> None:
        for env in self.envs:
            env.close()


def _channels_first(frame: np.ndarray) -> np.ndarray:
    """``frame`` [..., C] as a view [C, ...]: np.moveaxis's view, without its checks of the axes,
    which were 7 % of a PacMan run on features."""
    return frame.transpose(frame.ndim - 1, *range(frame.ndim - 1))
