"""reward_prediction: practise on a network trained in matches to predict the extrinsic reward."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

import torch
from annotated_types import Gt

from ..errors import check_finite
from ..rollout import Rollout
from .base import MethodOptions, PracticeMethod, register_method


@register_method
class RewardPrediction(PracticeMethod):
    """Practice reward r̂(s_t, a_t): a network trained in matches to predict the match reward.

    The paper's baseline for Question 3. The network (the learner's architecture, one tanh output
    per action) is trained on every match rollout, by Adam on the squared error of r̂(s_t, a_t)
    against the extrinsic reward r_t the learner learns from, clipped to [-1, 1] (A2C's rollouts
    carry their rewards scaled by its ``reward_scale`` and clipped already; the corridor's
    rewards are 0 or 1). In practice it rewards each step with its prediction for the step
    taken. It reads the state and the action because a reward is earned by a move (PacMan's
    pellet, Pong's point) and is not always visible in the state it leads to. The network is
    evaluated with the *match* flag in practice too: it only ever learned what a step would earn
    in a match, which is what it is asked for.
    """

    name = "reward_prediction"

    @dataclass(frozen=True)
    class Options(MethodOptions):
        learning_rate: Annotated[float, Gt(0)] = 1e-3  # Adam's step size for the predictor

    def __init__(self, learner, options=None) -> None:  # type: ignore[no-untyped-def]
        super().__init__(learner, options)
        self.options: RewardPrediction.Options
        self.predictor = learner.new_network(learner.n_actions, squash="tanh")
        self.optimizer = torch.optim.Adam(
            self.predictor.parameters(), lr=self.options.learning_rate
        )
        self.updates = 0

    def _predict(self, rollout: Rollout) -> torch.Tensor:
        predictions = self.predictor(rollout.obs, practice=False)
        return predictions.gather(1, rollout.actions[:, None]).squeeze(1)

    def practice_reward(self, practice: Rollout) -> torch.Tensor:
        with torch.no_grad():
            return self._predict(practice)

    def learn_from_match(self, match: Rollout) -> None:
        self.updates += 1
        loss = ((self._predict(match) - match.rewards.clamp(-1, 1)) ** 2).mean()
        check_finite(loss.detach(), self.name, f"predictor update {self.updates}", "squared error")
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
