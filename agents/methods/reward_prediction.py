"""reward_prediction: practise on a network trained in matches to predict the extrinsic reward."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Annotated, Any, Literal

import torch
from annotated_types import Gt

from ..errors import check_finite
from ..rollout import Rollout
from .base import MethodOptions, PracticeMethod, register_method
from .diagnostics import BlockDiagnostics, PracticeOracle

TARGETS = ("clipped", "standardised")
# A reward spread below this counts as none: the standardised targets are then all 0.
MIN_SPREAD = 1e-6


class RunningMoments:
    """The mean and variance of every value seen so far, merged a batch at a time (Chan et al.'s
    parallel update), in float64 so that millions of rewards do not drift."""

    def __init__(self) -> None:
        self.count = 0
        self.mean = 0.0
        self.squares = 0.0  # the sum of squared deviations from the mean

    def add(self, values: torch.Tensor) -> None:
        values = values.detach().double().flatten()
        n = int(values.numel())
        if n == 0:
            return
        mean, squares = float(values.mean()), float(((values - values.mean()) ** 2).sum())
        total = self.count + n
        delta = mean - self.mean
        self.squares += squares + delta * delta * self.count * n / total
        self.mean += delta * n / total
        self.count = total

    @property
    def std(self) -> float:
        return math.sqrt(self.squares / self.count) if self.count else 0.0


def correlation(a: torch.Tensor, b: torch.Tensor) -> float:
    """Pearson's correlation of two equally long vectors; NaN where either does not vary."""
    a, b = a.detach().double().flatten(), b.detach().double().flatten()
    a, b = a - a.mean(), b - b.mean()
    norm = float(a.norm() * b.norm())
    return float((a * b).sum()) / norm if norm > 0 else math.nan


@register_method
class RewardPrediction(PracticeMethod):
    """Practice reward r̂(s_t, a_t): a network trained in matches to predict the match reward.

    The paper's baseline for Question 3. The network (the learner's architecture, one output per
    action) is trained on every match rollout, by Adam on the squared error of r̂(s_t, a_t)
    against the extrinsic reward r_t the learner learns from, clipped to [-1, 1] (A2C's rollouts
    carry their rewards scaled by its ``reward_scale`` and clipped already; the corridor's
    rewards are 0 or 1). In practice it rewards each step with its prediction for the step
    taken. It reads the state and the action because a reward is earned by a move (PacMan's
    pellet, Pong's point) and is not always visible in the state it leads to. The network is
    evaluated with the *match* flag in practice too: it only ever learned what a step would earn
    in a match, which is what it is asked for.

    ``targets`` says what the network is fitted to:

    * ``"clipped"`` (the first version): the clipped reward itself, through a tanh output. Under
      PacMan's ×0.01 scaling its rewards are mostly −0.01 a step, and the network learned their
      mean (about −0.12 a practice step, repro v1), not which steps eat a pellet.
    * ``"standardised"``: (r_t − μ) / σ, μ and σ the mean and spread of every match reward seen
      so far (this window's included), through a linear output; the practice reward is
      σ · r̂, the predicted departure from the mean in the match rewards' units, clipped to
      [-1, 1]. A step that eats a pellet or meets a ghost is then what the loss is about, and the
      practice reward says how much better or worse than an average step a step is.

    Diagnostics per block: ``prediction_correlation``, the correlation of the network's
    predictions (before its update) with its targets on the match windows, and
    ``practice_oracle_correlation``, that of the practice rewards it gives with the game's oracle
    reward on the same practice samples (NaN without an oracle: pixels). The harness records the
    practice rewards' mean and spread itself.
    """

    name = "reward_prediction"
    DIAGNOSTICS = ("prediction_correlation", "practice_oracle_correlation")

    @dataclass(frozen=True)
    class Options(MethodOptions):
        learning_rate: Annotated[float, Gt(0)] = 1e-3  # Adam's step size for the predictor
        targets: Literal["clipped", "standardised"] = "clipped"  # what it fits (the class doc)

    def __init__(self, learner: Any, options: Any = None) -> None:
        super().__init__(learner, options)
        self.options: RewardPrediction.Options
        self.standardised = self.options.targets == "standardised"
        squash = None if self.standardised else "tanh"
        self.predictor = learner.new_network(learner.n_actions, squash=squash)
        self.optimizer = torch.optim.Adam(
            self.predictor.parameters(), lr=self.options.learning_rate
        )
        self.updates = 0
        self.moments = RunningMoments()
        self.measured = BlockDiagnostics(self.DIAGNOSTICS)
        self.oracle = PracticeOracle(getattr(learner, "game", None), learner.name == "a2c")

    def _predict(self, rollout: Rollout) -> torch.Tensor:
        predictions = self.predictor(rollout.obs, practice=False)
        return predictions.gather(1, rollout.actions[:, None]).squeeze(1)

    def _spread(self) -> float:
        return max(self.moments.std, MIN_SPREAD)

    def practice_reward(self, practice: Rollout) -> torch.Tensor:
        with torch.no_grad():
            rewards = self._predict(practice)
            if self.standardised:
                rewards = (rewards * self._spread()).clamp(-1.0, 1.0)
        oracle = self.oracle(practice)
        if oracle is not None:
            alike = correlation(rewards, oracle)
            if not math.isnan(alike):
                self.measured.add("practice_oracle_correlation", alike)
        return rewards

    def _targets(self, match: Rollout) -> torch.Tensor:
        rewards = match.rewards.clamp(-1, 1)
        if not self.standardised:
            return rewards
        self.moments.add(rewards)
        return ((rewards - self.moments.mean) / self._spread()).to(rewards.dtype)

    def learn_from_match(self, match: Rollout) -> None:
        self.updates += 1
        targets = self._targets(match)
        predictions = self._predict(match)
        alike = correlation(predictions, targets)
        if not math.isnan(alike):
            self.measured.add("prediction_correlation", alike)
        loss = ((predictions - targets) ** 2).mean()
        check_finite(loss.detach(), self.name, f"predictor update {self.updates}", "squared error")
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()

    def diagnostics(self) -> Mapping[str, float]:
        return self.measured.report()
