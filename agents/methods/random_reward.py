"""random_reward: practise on a fixed, randomly initialised practice-reward network."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Annotated, Any

import torch
from annotated_types import Ge, Gt

from ..rollout import Rollout
from ..settings import check_fields
from .base import PracticeMethod, PracticeUpdate, register_method
from .diagnostics import BlockDiagnostics, UpdateMonitor, saturated


@register_method
class RandomReward(PracticeMethod):
    """Practice reward r_η(s_{t+1}) = scale · tanh(f_η(s_{t+1})) of a network initialised as
    meta_gradient's, never updated.

    The reward of a practice step is the network's tanh output for the state the step leads to,
    with the practice flag (so a reward for arriving somewhere, like the games' own rewards), times
    ``reward_scale``. It carries no autograd graph (η never learns), so its updates give no
    ``meta_gradient``. Diagnostics per block: ``reward_saturated`` (the fraction of the tanh
    outputs beyond ±0.99) and the practice updates' (diagnostics.UpdateMonitor).
    """

    name = "random_reward"

    @dataclass(frozen=True)
    class Options:
        # The practice reward's scale: rewards in ±reward_scale, practice returns within
        # ±reward_scale / (1 - γ); 1 - γ (0.01) puts them on the clipped match rewards' scale.
        reward_scale: Annotated[float, Gt(0)] = 1.0
        # The practice-update diagnostics that cost backward passes are taken on one practice
        # update in this many; None: never (the free ones always are).
        diagnostics_every: Annotated[int, Ge(1)] | None = 10

        def __post_init__(self) -> None:
            check_fields(self)

    DIAGNOSTICS: tuple[str, ...] = ("reward_saturated", *UpdateMonitor.NAMES)
    DIAGNOSTIC_TOTALS: tuple[str, ...] = ()

    def __init__(self, learner: Any, options: Any = None) -> None:
        super().__init__(learner, options)
        self.options: Any
        self.reward_network = learner.new_network(1, squash="tanh")
        self.measured = BlockDiagnostics(type(self).DIAGNOSTICS, type(self).DIAGNOSTIC_TOTALS)
        self.monitor = UpdateMonitor(self.options.diagnostics_every)

    def _scaled(self, squashed: torch.Tensor) -> torch.Tensor:
        """The [T] rewards from the network's [T, 1] tanh outputs; their saturation counted."""
        self.measured.add("reward_saturated", *saturated(squashed))
        return squashed.squeeze(1) * self.options.reward_scale

    def practice_reward(self, practice: Rollout) -> torch.Tensor:
        with torch.no_grad():  # η is never updated: no graph to keep
            return self._scaled(self.reward_network(practice.next_obs, practice=True))

    def learn_from_practice(self, practice: Rollout, update: PracticeUpdate) -> None:
        self.monitor.observe(update, self.measured)

    def diagnostics(self) -> Mapping[str, float]:
        return self.measured.report()
