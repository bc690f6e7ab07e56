"""What the methods that practise on a reward of their own share: the practice-update
diagnostics, and (for random_reward and meta_gradient) a reward network r_η(s_{t+1}).

:class:`MonitoredPractice` measures the learner's practice updates (diagnostics.UpdateMonitor)
and reports them per block; :class:`RewardNetworkPractice` adds the network the practice reward
is read from, ``scale · tanh(f_η(s_{t+1}))`` with the practice flag, and counts its saturation.
Neither is registered: they are bases for methods, not methods.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import torch

from ..rollout import Rollout
from .base import PracticeMethod, PracticeUpdate
from .diagnostics import BlockDiagnostics, UpdateMonitor, saturated


class MonitoredPractice(PracticeMethod):
    """Practice with the practice-update diagnostics; ``Options`` must hold
    ``diagnostics_every``, the updates between the costly ones (None: never)."""

    DIAGNOSTICS: tuple[str, ...] = UpdateMonitor.NAMES
    DIAGNOSTIC_TOTALS: tuple[str, ...] = ()  # the names a block sums rather than averages

    def __init__(self, learner: Any, options: Any = None) -> None:
        super().__init__(learner, options)
        self.options: Any
        self.measured = BlockDiagnostics(type(self).DIAGNOSTICS, type(self).DIAGNOSTIC_TOTALS)
        self.monitor = UpdateMonitor(self.options.diagnostics_every)

    def learn_from_practice(self, practice: Rollout, update: PracticeUpdate) -> None:
        self.monitor.observe(update, self.measured)

    def diagnostics(self) -> Mapping[str, float]:
        return self.measured.report()


class RewardNetworkPractice(MonitoredPractice):
    """Practice on a reward network of the learner's architecture with one tanh output
    (``reward_network``), scaled by ``Options.reward_scale``; ``reward_saturated`` per block is
    the fraction of its outputs beyond ±0.99."""

    DIAGNOSTICS: tuple[str, ...] = ("reward_saturated", *UpdateMonitor.NAMES)

    def __init__(self, learner: Any, options: Any = None) -> None:
        super().__init__(learner, options)
        self.reward_network = learner.new_network(1, squash="tanh")

    def _scaled(self, squashed: torch.Tensor) -> torch.Tensor:
        """The [T] rewards from the network's [T, 1] tanh outputs; their saturation counted."""
        self.measured.add("reward_saturated", *saturated(squashed))
        return squashed.squeeze(1) * self.options.reward_scale
