"""REINFORCE with a value baseline: the paper's corridor learner, practising through a method.

Read top to bottom: the settings; the networks; acting; ``play`` (what happens in a match or a
practice period); the match update; the practice update, and the object it hands the method so
that the method can differentiate the match loss through it (maths/reinforce_meta_gradient.py).

Every network sees the observation with the practice/match flag appended (networks/mlp.py):
policy π_θ(a | s, flag), the match value V(s, flag) trained on extrinsic returns, and a practice
value V^in(s, flag) trained on practice returns, the baseline of practice updates. Practice returns
change whenever the practice reward does, and are on another scale than match returns; a separate
network keeps them from disturbing the match baseline.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated, Any, Literal

import numpy as np
import torch
from annotated_types import Ge, Gt, Interval, MinLen
from torch.func import functional_call

from .budget import Budget
from .errors import check_finite
from .learner_interface import LearnerBase, sample_actions
from .maths import optimizers
from .maths import reinforce_meta_gradient as rmg
from .maths.autodiff import Params, through_rewards
from .maths.losses import policy_gradient_loss
from .maths.returns import discounted_returns
from .maths.samples import MatchSamples, PracticeSamples
from .networks import FlaggedMLP, NumpyMLP
from .rollout import Played, Rollout, play_episodes
from .settings import check_fields

if TYPE_CHECKING:
    from .methods.base import PracticeMethod

Beta = Annotated[float, Interval(ge=0, lt=1)]


@dataclass(frozen=True)
class ReinforceConfig:
    """The learner's settings; defaults are the paper's corridor agent where the paper says."""

    # Adam's step size in matches (Appendix: "learning rate 0.01").
    learning_rate: Annotated[float, Gt(0)] = 0.01
    discount: Annotated[float, Interval(ge=0, le=1)] = 0.99  # γ (the paper does not give it)
    # Every network (Appendix).
    hidden_sizes: Annotated[tuple[Annotated[int, Ge(1)], ...], MinLen(1)] = (64, 64)
    # Not in the paper; tuned for match_only on seeds 100-109 (0.01 let 2 of 10 runs collapse).
    entropy_coefficient: Annotated[float, Ge(0)] = 0.02
    # Observations rescaled to [-1, 1] from the observation space's bounds (X in 0..7 otherwise).
    scale_observations: bool = True
    # α^p, the practice step size, and the practice optimiser: "sgd" is the paper's practice
    # update (θ'' = θ' + α^p Σ_t G^in_t ∇ log π); "adam" (moments of its own) and "shared_adam"
    # (the match updates' moments) take steps of the same size whatever the practice reward's
    # scale, so practice keeps moving a near-optimal policy. SGD at 0.01 with β 0.01 was the best
    # meta_gradient setting on tuning seeds 100-109 (README, "The corridor: what we measured").
    practice_learning_rate: Annotated[float, Gt(0)] = 0.01
    practice_optimizer: Literal["adam", "shared_adam", "sgd"] = "sgd"
    # One update per practice period, or one per episode.
    practice_updates: Literal["per_period", "per_episode"] = "per_period"
    # The baseline of practice returns: a network of its own, the match value net, or none.
    practice_baseline: Literal["practice_value", "match_value", "none"] = "practice_value"
    adam_betas: tuple[Beta, Beta] = (0.9, 0.999)
    adam_eps: Annotated[float, Gt(0)] = 1e-8

    def __post_init__(self) -> None:
        check_fields(self)


class Reinforce(LearnerBase):
    """The learner: acts, plays matches and practice periods, and owns every policy update.

    One env copy: a run's blocks hold one match each.

    Args:
        obs_size: observation length (without the flag).
        n_actions: number of discrete actions.
        config: settings.
        obs_bounds: (low, high) arrays of the observation space, used with scale_observations.
    """

    name = "reinforce"

    def __init__(
        self,
        obs_size: int,
        n_actions: int,
        config: ReinforceConfig,
        obs_bounds: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> None:
        super().__init__()
        self.obs_bounds = obs_bounds if config.scale_observations else None
        self.config = config
        self.discount = config.discount
        self.obs_size = obs_size
        self.n_actions = n_actions
        self.copies = 1
        self._updating = "match"
        self.policy = self.new_network(n_actions)
        self.value = self.new_network(1)
        self.practice_value = self.new_network(1)
        self._acting_policy: NumpyMLP | None = None
        # True: policy updates are computed (and handed to methods) but not applied; the value
        # networks still learn (the reward-map procedure pauses the policy, as the paper does).
        self.paused = False
        # Adam's moments per network (Adam is elementwise, so this equals one joint optimiser).
        self._adam = {
            name: optimizers.AdamState.zeros_like(dict(net.named_parameters()))
            for name, net in (
                ("policy", self.policy),
                ("value", self.value),
                ("practice_value", self.practice_value),
            )
        }
        self._adam["practice_policy"] = self._adam["policy"]

    def policy_parameters(self) -> list[torch.Tensor]:
        networks = (self.policy, self.value, self.practice_value)
        return [p for network in networks for p in network.parameters()]

    def new_network(self, out_size: int, squash: str | None = None) -> FlaggedMLP:
        """A network of this learner's architecture (for methods' rewards and predictors too)."""
        low, high = self.obs_bounds or (None, None)
        return FlaggedMLP(self.obs_size, out_size, self.config.hidden_sizes, squash, low, high)

    # -- acting ----------------------------------------------------------------------------------

    def act(self, obs: np.ndarray, practice: bool, rng: np.random.Generator) -> tuple[int, float]:
        """Sample a ~ π(·|obs, flag); return it with its log-probability.

        The policy is evaluated in numpy on a copy of its weights, refreshed after each update:
        one small forward per env step costs far less there than through torch's dispatcher.
        """
        if self._acting_policy is None:
            self._acting_policy = NumpyMLP(self.policy)
        logits = self._acting_policy(obs, practice)
        logits = logits - logits.max()
        log_probs = logits - np.log(np.exp(logits).sum())
        action = int(sample_actions(log_probs[None], rng)[0])
        return action, float(log_probs[action])

    def log_prob(
        self, params: Params, obs: torch.Tensor, actions: torch.Tensor, practice: bool
    ) -> torch.Tensor:
        """log π_params(a_t | s_t, flag) for a batch, with the policy's parameters replaced."""
        logits = functional_call(self.policy, dict(params), (obs, practice))
        return torch.log_softmax(logits, dim=1).gather(1, actions[:, None]).squeeze(1)

    # -- a match or a practice period ------------------------------------------------------------

    def play(
        self,
        env: Any,
        budget: Budget,
        practice: bool,
        method: PracticeMethod,
        rng: np.random.Generator,
        seed: int | None = None,
        copies: int = 1,
    ) -> Played:
        """Play ``budget`` in ``env`` and learn from it.

        In a match (``practice=False``) the policy is updated after every episode, on the env's
        reward, after the method has seen the episode. In practice the method rewards the steps,
        the learner updates on those rewards (once per period, or per episode), and the method
        learns from the update.
        """
        if copies != 1:
            raise ValueError(f"copies={copies!r}: REINFORCE plays one env copy")
        self.method_name = method.name
        episodes: list[Rollout] = []
        practice_rewards: list[torch.Tensor] = []

        def act(obs: np.ndarray, practice: bool) -> tuple[int, float]:
            return self.act(obs, practice, rng)

        if not practice:
            for episode in play_episodes(env, act, budget, False, seed):
                self.call_hook(method, "learn_from_match", episode)
                self.match_update(episode)
                episodes.append(episode)
        else:
            per_episode = self.config.practice_updates == "per_episode"
            for episode in play_episodes(env, act, budget, True, seed):
                episodes.append(episode)
                if per_episode:
                    practice_rewards.append(self.practise(episode, method))
            if not per_episode and episodes:
                period = Rollout.concatenate(episodes)
                practice_rewards.append(self.practise(period, method))
        return Played(
            (tuple(e.episode_returns[0] for e in episodes),),
            (tuple(e.steps for e in episodes),),
            tuple(practice_rewards),
        )

    # -- the match update ------------------------------------------------------------------------

    def _returns(
        self, rollout: Rollout, rewards: torch.Tensor, value: FlaggedMLP
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Returns and bootstrap values; an episode cut short bootstraps from ``value``."""
        discount_t = self.discount * (~rollout.terminals).float()
        continues_t = (~rollout.episode_ends).float()
        with torch.no_grad():
            bootstrap_t = value(rollout.next_obs, rollout.practice).squeeze(1)
        returns = discounted_returns(rewards.detach(), discount_t, continues_t, bootstrap_t)
        return returns, bootstrap_t

    def match_update(self, rollout: Rollout) -> None:
        """One REINFORCE step with the value baseline on a match episode, and a value step."""
        self.updates["match"] += 1
        self._updating = "match"
        returns, _ = self._returns(rollout, rollout.rewards, self.value)
        values = self.value(rollout.obs, False).squeeze(1)
        log_pi = self.log_prob(
            dict(self.policy.named_parameters()), rollout.obs, rollout.actions, False
        )
        loss = policy_gradient_loss(log_pi, returns - values.detach())
        if self.config.entropy_coefficient:
            logits = self.policy(rollout.obs, False)
            entropy = -(torch.softmax(logits, 1) * torch.log_softmax(logits, 1)).sum(1).mean()
            loss = loss - self.config.entropy_coefficient * entropy
        self._step("policy", loss)
        self._step("value", 0.5 * ((returns - values) ** 2).mean())

    def _step(
        self,
        network: str,
        loss: torch.Tensor,
        learning_rate: float | None = None,
        adam_key: str | None = None,
        sgd: bool = False,
    ) -> tuple[dict, dict, dict]:
        """A step of one network on ``loss``, applied unless it is the paused policy: Adam with
        the moments stored under ``adam_key`` (default: the network's own), or plain SGD.

        Returns θ before (detached copies), θ after and the step's Jacobian diagonal ∂θ_new/∂g.
        """
        kind = self._updating
        update_name = f"{kind} update {self.updates[kind]} of the reinforce learner"
        check_finite(loss.detach(), self.method_name, update_name, f"{network} loss")
        params = dict(getattr(self, network).named_parameters())
        before = {name: p.detach().clone() for name, p in params.items()}
        grads = dict(zip(params, torch.autograd.grad(loss, list(params.values())), strict=True))
        learning_rate = learning_rate or self.config.learning_rate
        key = None if sgd else adam_key or network
        if key is None:
            after, jacobian = optimizers.sgd_update(before, grads, learning_rate)
        else:
            after, state, jacobian = optimizers.adam_update(
                before,
                grads,
                self._adam[key],
                learning_rate,
                self.config.adam_betas,
                self.config.adam_eps,
            )
        if not (self.paused and network == "policy"):
            with torch.no_grad():
                for name, param in params.items():
                    param.copy_(after[name])
            if key is not None:
                self._adam[key] = state
            self._acting_policy = None
        return before, after, jacobian

    # -- the practice update ---------------------------------------------------------------------

    def practice_update(self, rollout: Rollout, rewards: torch.Tensor) -> ReinforcePracticeUpdate:
        """θ' -> θ'' on practice rewards; returns what a method needs to differentiate through it.

        The advantage is G^in_t - V^in(s_t) (or the configured baseline); the step is
        ``practice_optimizer``'s with step size α^p: plain SGD by default, the paper's practice
        update.
        """
        config = self.config
        self.updates["practice"] += 1
        self._updating = "practice"
        baseline_net = {
            "practice_value": self.practice_value,
            "match_value": self.value,
            "none": None,
        }[config.practice_baseline]
        returns, bootstrap = self._returns(rollout, rewards, baseline_net or self.practice_value)
        if baseline_net is None:
            baseline = torch.zeros_like(returns)
        else:
            baseline = baseline_net(rollout.obs, True).squeeze(1)
        log_pi = self.log_prob(
            dict(self.policy.named_parameters()), rollout.obs, rollout.actions, True
        )
        loss = policy_gradient_loss(log_pi, returns - baseline.detach())
        # Practice steps keep Adam moments of their own unless told to share the match updates'.
        adam_key = "policy" if config.practice_optimizer == "shared_adam" else "practice_policy"
        before, after, jacobian = self._step(
            "policy",
            loss,
            config.practice_learning_rate,
            adam_key,
            sgd=config.practice_optimizer == "sgd",
        )
        if baseline_net is not None:
            value_name = "practice_value" if baseline_net is self.practice_value else "value"
            self._step(value_name, 0.5 * ((returns - baseline) ** 2).mean())
        samples = PracticeSamples(
            obs=rollout.obs,
            actions=rollout.actions,
            r_t=rewards,
            discount_t=self.discount * (~rollout.terminals).float(),
            continues_t=(~rollout.episode_ends).float(),
            bootstrap_t=bootstrap,
            baseline_t=baseline.detach(),
        )
        return ReinforcePracticeUpdate(self, before, after, jacobian, samples)


@dataclass(frozen=True)
class ReinforcePracticeUpdate:
    """One practice update θ' -> θ'', kept so that a method can differentiate through it."""

    learner: Reinforce
    params_before: dict[str, torch.Tensor]  # θ'
    params_after: dict[str, torch.Tensor]  # θ''
    step_jacobian: dict[str, torch.Tensor]  # ∂θ''/∂g, diagonal, per parameter
    samples: PracticeSamples

    def reward_gradient(self, match: Rollout, how: Any = None) -> torch.Tensor:
        """[T] ∂L^ex(θ'')/∂r_t on ``match`` for each practice reward r_t the update learned
        from: G^ex minus the current match value as the advantage. REINFORCE has one outer
        loss, so ``how`` must be None (PracticeUpdate's signature, which A2C's fills)."""
        if how is not None:
            raise ValueError(
                f"how={how!r} is not allowed: REINFORCE's practice update has one outer loss "
                "(the policy-gradient loss); leave how out"
            )
        if match.practice:
            raise ValueError("the meta-gradient needs a match rollout, got a practice rollout")
        learner = self.learner
        returns, _ = learner._returns(match, match.rewards, learner.value)
        with torch.no_grad():
            baseline = learner.value(match.obs, False).squeeze(1)
        samples = MatchSamples(
            match.obs, match.actions, match.behaviour_log_probs, returns, baseline
        )
        return rmg.reward_gradient(
            learner.log_prob,
            self.params_before,
            self.params_after,
            self.step_jacobian,
            self.samples,
            samples,
        )

    def meta_gradient(
        self, match: Rollout, wrt: Sequence[torch.Tensor]
    ) -> tuple[torch.Tensor, ...]:
        """∇_wrt L^ex(θ'') on ``match``: :meth:`reward_gradient` carried back through the
        practice rewards' autograd graph to ``wrt``."""
        return through_rewards(self.reward_gradient(match), self.samples.r_t, wrt)
