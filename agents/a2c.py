"""A2C, the paper's Atari learner (OpenAI baselines' A2C and defaults), practising through a method.

Read top to bottom: the settings; the learner's network and how it acts; ``play`` (a match or a
practice period played by every env copy at once); one n-step window of play; the match update;
the practice update, and the object it hands the method so that the method can differentiate the
match loss through it (agents/maths/a2c_meta_gradient.py holds the maths).

One network π_θ(a | s, flag), V_θ(s, flag) (agents/networks: the paper's conv trunk for pixels,
an MLP trunk for features, the practice/match flag embedded and added to the trunk's output) is
updated every ``n_steps`` steps of all copies, on the A2C loss of those samples (maths/losses.py)
with n-step returns (λ-returns with ``gae_lambda``) bootstrapped where a piece was cut, by
TensorFlow's RMSProp after clipping the gradient's global norm, as baselines does
(maths/optimizers.py); ``match_epochs`` adds PPO's clipped steps on each match window. In a
match the reward is the env's clipped to [-1, 1] (the paper's Appendix; ``reward_scale``
multiplies it first); in practice it is the method's practice reward, and the same loss with
the practice flag trains the same network (the flag's embedding lets its policy and value
differ between the two). An episode cut by truncation, by a budget or by the window bootstraps
from V of the observation that followed; only termination does not.

The schedule's budgets are per copy: in a block every copy plays the practice before, one match
and the practice after; a copy whose budget is spent sits out until the others finish theirs.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated, Any, Literal, NamedTuple

import gymnasium
import numpy as np
import torch
from annotated_types import Ge, Gt, Interval, MinLen

from .budget import Budget
from .env_copies import EnvCopies
from .errors import check_finite
from .learner_interface import LearnerBase, sample_actions
from .maths import a2c_meta_gradient as amg
from .maths import optimizers
from .maths.autodiff import FlatBuffer, Params, grad_or_zeros, through_rewards
from .maths.losses import A2CLoss, LossCoefficients, a2c_loss, standardised
from .maths.returns import discounted_returns
from .maths.samples import MatchSamples, PracticeSamples
from .networks import (
    ActorCritic,
    FlaggedNetwork,
    GridActing,
    GridTrunk,
    MLPTrunk,
    NumpyActorCritic,
    SavedPass,
)
from .numpy_updates import NumpyUpdates
from .rollout import Played, Rollout
from .settings import check_fields

if TYPE_CHECKING:
    from .methods.base import PracticeMethod

NUMPY_MAX_INPUTS = 512  # observation sizes acted on in numpy (Pong's 6 features, not PacMan's)


@dataclass(frozen=True)
class A2CConfig:
    """The learner's settings; defaults are OpenAI baselines' A2C, which the paper used."""

    num_envs: Annotated[int, Ge(1)] = 16  # env copies played at once
    n_steps: Annotated[int, Ge(1)] = 5  # steps of every copy between two updates (the horizon)
    learning_rate: Annotated[float, Gt(0)] = 7e-4  # RMSProp's step size at the start of the run
    # "linear": to 0 over the run's blocks (block b of B: 1 - b/B); "constant".
    lr_schedule: Literal["linear", "constant"] = "linear"
    rmsprop_alpha: Annotated[float, Interval(ge=0, le=1)] = 0.99  # decay of the squares' average
    rmsprop_eps: Annotated[float, Gt(0)] = 1e-5  # inside the square root, as TensorFlow's RMSProp
    entropy_coefficient: Annotated[float, Ge(0)] = 0.01  # c_e (at the start of the run)
    # c_e at the run's end, reached linearly from entropy_coefficient over the run's blocks (as
    # the linear learning rate is): explore early, commit late. None keeps c_e constant.
    entropy_final: Annotated[float, Ge(0)] | None = None
    value_coefficient: Annotated[float, Ge(0)] = 0.5  # c_v
    max_grad_norm: Annotated[float, Gt(0)] = 0.5  # the gradient's global norm is clipped to this
    discount: Annotated[float, Interval(ge=0, le=1)] = 0.99  # γ
    # λ of the λ-returns every update learns from (GAE, Schulman et al. 2016): 1 is the n-step
    # returns of baselines' A2C; below 1 each step blends in V(s_{t+1}) by 1 - λ (one more
    # forward pass a window), trading the n-step returns' variance for the value's bias.
    gae_lambda: Annotated[float, Interval(ge=0, le=1)] = 1.0
    # Passes over each match window: 1 is A2C's one step; more take PPO's clipped-surrogate
    # steps on the same samples (advantages fixed at the first pass's values). Practice updates
    # stay one step, the step a method's meta-gradient differentiates through.
    match_epochs: Annotated[int, Ge(1)] = 1
    # ε of the clipped surrogate that match_epochs > 1 steps on (PPO's 0.2); unread at 1 pass.
    clip_range: Annotated[float, Gt(0)] = 0.2
    # Match updates' advantages standardised over their window (mean 0, standard deviation 1),
    # as PPO's implementations do, so a window's policy step does not scale with its rewards;
    # practice updates keep raw advantages (the step a meta-gradient differentiates through).
    normalize_advantages: bool = False
    # The hidden layers of the trunk of feature observations (after its convs, if any).
    hidden_sizes: Annotated[tuple[Annotated[int, Ge(1)], ...], MinLen(1)] = (64, 64)
    # Channels of 3x3 same-size convs over a feature grid [C, H, W] (networks.GridTrunk)
    # before the hidden layers; () flattens the observation into an MLP (baselines' mlp).
    grid_conv: tuple[Annotated[int, Ge(1)], ...] = ()
    # A channel of a feature grid to centre the grid on (networks.centre_grid: PacMan's pacman,
    # 3), so that the trunk sees the maze from that cell; None leaves the grid as it is.
    grid_centre: Annotated[int, Ge(0)] | None = None
    # (rows, columns) either side of the centre that the centred grid keeps (a crop: fewer
    # inputs); None keeps all of it (2H - 1 x 2W - 1).
    grid_window: tuple[Annotated[int, Ge(0)], Annotated[int, Ge(0)]] | None = None
    # (rows, columns) of blocks the whole centred grid is averaged over, each channel, and read
    # beside the window's cells (networks.overview_inputs): where the pellets and ghosts beyond a
    # small window lie. None reads the window alone; needs grid_centre and no grid_conv.
    grid_overview: tuple[Annotated[int, Ge(1)], Annotated[int, Ge(1)]] | None = None
    # Match rewards are multiplied by this before they are clipped: 1 is the paper's Appendix;
    # below 1 it keeps large rewards apart once clipped (PacMan's caught -500 against a pellet's
    # +10 - 1 at 1/100).
    reward_scale: Annotated[float, Gt(0)] = 1.0
    clip_rewards: bool = True  # match rewards clipped to [-1, 1] (the paper's Appendix)
    frame_stack: Annotated[int, Ge(1)] = 4  # frames per pixel observation (Mnih et al.)
    # Feature grids per observation (EnvCopies: the newest first): 2 shows where PacMan's ghosts
    # head; 1, one grid, the games' observation as it is.
    grid_stack: Annotated[int, Ge(1)] = 1
    # A value head of its own for practice (on the shared trunk): practice updates fit it, not
    # the head match values come from. False: one value head for both, the paper's network.
    practice_value_head: bool = False
    # Match updates computed in numpy (agents/numpy_updates.py; MLP trunks on flat features):
    # the same loss and steps at about a quarter of torch's cost on small networks, equal to
    # float32 rounding, not bit for bit.
    numpy_match_updates: bool = False
    # Practice updates' gradients and forward passes in numpy, the same way; their steps stay
    # torch's, which a meta-gradient differentiates through.
    numpy_practice_updates: bool = False

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def rmsprop_settings(self) -> optimizers.RMSPropSettings:
        return optimizers.RMSPropSettings(self.rmsprop_alpha, self.rmsprop_eps, self.max_grad_norm)


class A2C(LearnerBase):
    """The learner: acts in every env copy, plays matches and practice, owns every update.

    Args:
        observation_space: what the learner sees (stacked frames for pixels; EnvCopies gives it).
        n_actions: number of discrete actions.
        config: settings.
    """

    name = "a2c"

    def __init__(
        self, observation_space: gymnasium.spaces.Box, n_actions: int, config: A2CConfig
    ) -> None:
        super().__init__()
        self.config = config
        self.discount = config.discount
        self.observation_space = observation_space
        self.n_actions = n_actions
        self.copies = config.num_envs
        self.network = ActorCritic(
            observation_space,
            n_actions,
            config.hidden_sizes,
            config.grid_conv,
            config.grid_centre,
            config.grid_window,
            config.practice_value_head,
            config.grid_overview,
        )
        self.params = dict(self.network.named_parameters())
        self.rmsprop = optimizers.RMSPropState.initial(self.params)
        self.rmsprop_settings = config.rmsprop_settings
        self.tangent_buffer = FlatBuffer(self.params)  # the meta-gradient's, reused
        # Small feature networks act through a numpy view of θ (updates are made in place).
        # Larger products go to torch (one thread): numpy's OpenBLAS spreads them over threads,
        # which on a shared machine made PacMan's 1,540 features 100 times slower.
        self._numpy: NumpyActorCritic | None = None
        self._grid: GridActing | None = None  # and grids through a lean view, bit for bit
        trunk = self.network.body.trunk
        if isinstance(trunk, MLPTrunk) and np.prod(trunk.obs_shape) <= NUMPY_MAX_INPUTS:
            self._numpy = NumpyActorCritic(self.network)
        elif isinstance(trunk, GridTrunk) and observation_space.dtype == np.float32:
            self._grid = GridActing(self.network)
        numpy_updates = config.numpy_match_updates or config.numpy_practice_updates
        self._numpy_update = NumpyUpdates(self.network, self.params) if numpy_updates else None

    def policy_parameters(self) -> list[torch.Tensor]:
        return list(self.params.values())

    def prepare_observations(self, obs: torch.Tensor) -> torch.Tensor:
        return self.network.prepare(obs)  # PacMan's centred grid, with grid_centre

    def new_network(self, out_size: int, squash: str | None = None) -> FlaggedNetwork:
        """A network of this learner's trunk and flag handling (for methods' rewards too)."""
        config = self.config
        return FlaggedNetwork(
            self.observation_space,
            out_size,
            config.hidden_sizes,
            squash,
            config.grid_conv,
            config.grid_centre,
            config.grid_window,
            config.grid_overview,
        )

    @property
    def coefficients(self) -> LossCoefficients:
        """The loss's weights now: c_e follows ``entropy_final``'s schedule where it is set."""
        config = self.config
        entropy = config.entropy_coefficient
        if config.entropy_final is not None:
            entropy += (config.entropy_final - entropy) * self.progress
        return LossCoefficients(config.value_coefficient, entropy)

    @property
    def learning_rate(self) -> float:
        if self.config.lr_schedule == "linear":
            return self.config.learning_rate * (1.0 - self.progress)
        return self.config.learning_rate

    def forward(
        self, params: Params, obs: torch.Tensor, practice: bool
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """(logits, values) of the network with its parameters replaced by ``params``."""
        return self.network.functional(params, obs, practice)

    # -- acting ----------------------------------------------------------------------------------

    def evaluate(self, obs: np.ndarray, practice: bool) -> tuple[np.ndarray, np.ndarray]:
        """(log π(·|obs, flag) [C, A], V(obs, flag) [C]) at the current θ, without gradients."""
        if self._numpy is not None:
            logit_array, value_array = self._numpy(obs, practice)
            shifted = logit_array - logit_array.max(1, keepdims=True)
            return shifted - np.log(np.exp(shifted).sum(1, keepdims=True)), value_array
        if self._grid is not None:
            logits, values = self._grid(obs, practice)
            return torch.log_softmax(logits, 1).numpy(), values.numpy()
        with torch.inference_mode():
            logits, values = self.network.functional(self.params, torch.from_numpy(obs), practice)
            return torch.log_softmax(logits, 1).numpy(), values.numpy()

    def act(
        self, obs: np.ndarray, practice: bool, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray]:
        """Sample a ~ π(·|obs, flag) for a batch [C, ...]; return the actions and log π(a)."""
        log_probs, _ = self.evaluate(obs, practice)
        actions = sample_actions(log_probs, rng)
        return actions, log_probs[np.arange(len(obs)), actions]

    # -- a match or a practice period ------------------------------------------------------------

    def play(
        self,
        env: EnvCopies,
        budget: Budget,
        practice: bool,
        method: PracticeMethod,
        rng: np.random.Generator,
        seed: int | None = None,
        copies: int | None = None,
    ) -> Played:
        """Play ``budget`` in each of the first ``copies`` env copies, learning every n steps.

        Every copy starts a fresh episode. In a match the method sees every window's samples (with
        their returns) before the learner's update; in practice the method rewards the window, the
        learner updates on those rewards, and the method learns from the update.
        """
        copies = self.copies if copies is None else copies
        if not 1 <= copies <= env.copies:
            raise ValueError(f"copies={copies!r}: this learner has {env.copies} env copies")
        self.method_name = method.name
        if budget.amount == 0:
            return Played.nothing(copies)
        obs = env.start(copies, seed)
        ledger = _Ledger(copies, budget)
        active = np.arange(copies)
        practice_rewards = []
        while active.size:
            window, active = self._play_window(env, obs, active, ledger, practice, rng)
            if practice:
                practice_rewards.append(self.practise(window, method))
            else:
                self.match_update(window, method)
        return Played(ledger.closed_returns(), ledger.closed_lengths(), tuple(practice_rewards))

    def _play_window(
        self,
        env: EnvCopies,
        obs: np.ndarray,
        active: np.ndarray,
        ledger: _Ledger,
        practice: bool,
        rng: np.random.Generator,
    ) -> tuple[Rollout, np.ndarray]:
        """Up to n_steps steps of the ``active`` copies (``obs`` is updated in place); returns
        the window as a rollout, one piece per copy after another, and the copies still active."""
        steps: list[_Step] = []
        live = active
        for t in range(self.config.n_steps):
            if not live.size:
                break
            actions, log_mu = self.act(obs[live], practice, rng)
            next_obs, rewards, terminated, truncated, final = env.step(live, actions)
            ended = terminated | truncated
            spent = ledger.record(live, rewards, ended)
            step_next = next_obs.copy()
            step_next[ended] = final[ended]
            steps.append(
                _Step(
                    live,
                    np.full(live.size, t),
                    obs[live],
                    actions,
                    rewards,
                    step_next,
                    terminated,
                    ended | spent,
                    log_mu,
                )
            )
            obs[live] = next_obs
            live = live[~spent]
        return _window_rollout(steps, practice), live

    # -- the match update ------------------------------------------------------------------------

    def _returns(
        self, rollout: Rollout, rewards: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """n-step returns of ``rewards`` (λ-returns with gae_lambda < 1), bootstrapped by
        V(next_obs) where a piece was cut; with the discounts, continuations and bootstrap values
        they were computed from (maths/returns.py's recursion)."""
        terminals, ends = rollout.terminals.numpy(), rollout.episode_ends.numpy()
        lam = self.config.gae_lambda
        # λ < 1 reads V(s_{t+1}) at every step, not only where a piece was cut.
        read = ~terminals if lam < 1.0 else ends & ~terminals
        bootstrap = np.zeros(rollout.steps, dtype=np.float32)
        if read.any():
            bootstrap[read] = self.evaluate(rollout.next_obs.numpy()[read], rollout.practice)[1]
        dtype = rewards.dtype
        discount_t = torch.from_numpy(np.where(terminals, 0.0, self.discount)).to(dtype)
        continues_t = torch.from_numpy(np.where(ends, 0.0, lam)).to(dtype)
        bootstrap_t = torch.from_numpy(bootstrap).to(dtype)
        returns = discounted_returns(rewards, discount_t, continues_t, bootstrap_t)
        return returns, discount_t, continues_t, bootstrap_t

    def match_rewards(self, rewards: torch.Tensor) -> torch.Tensor:
        """The rewards a match update learns from: the env's, scaled by ``reward_scale``, then
        clipped to [-1, 1] (unless ``clip_rewards`` is False)."""
        if self.config.reward_scale != 1.0:
            rewards = rewards * self.config.reward_scale
        return rewards.clamp(-1, 1) if self.config.clip_rewards else rewards

    def match_update(self, rollout: Rollout, method: PracticeMethod) -> None:
        """One A2C step on a match window; the method sees the window first, with the rewards
        learned from (scaled and clipped) and their returns."""
        self.updates["match"] += 1
        rewards = self.match_rewards(rollout.rewards)
        returns, *_ = self._returns(rollout, rewards)
        self.call_hook(
            method,
            "learn_from_match",
            dataclasses.replace(rollout, rewards=rewards, returns=returns),
        )
        self._step(rollout, returns)

    def _loss_gradient(
        self,
        kind: str,
        rollout: Rollout,
        returns: torch.Tensor,
        advantages: torch.Tensor | None = None,
    ) -> tuple[tuple[torch.Tensor, ...], SavedPass | None]:
        """∇_θ of the A2C loss of ``rollout`` (policy term on ``advantages``, by default
        R_t - V(s_t)), and for a practice update the forward pass it was taken on (detached;
        the meta-gradient's JVP reuses it); a non-finite loss is named."""
        logits, values, saved = self.network.functional_saving(
            self.params, rollout.obs, rollout.practice
        )
        loss = a2c_loss(
            logits, values, rollout.actions, returns, self.coefficients, advantages=advantages
        )
        self._check_loss(loss, f"{kind} update {self.updates[kind]} of the a2c learner")
        # allow_unused: with practice_value_head, each update leaves the other's value head out.
        grads = grad_or_zeros(loss.total, list(self.params.values()), keep_graph=False)
        return grads, saved.detached() if kind == "practice" else None

    def _step(self, rollout: Rollout, returns: torch.Tensor) -> None:
        """Clipped RMSProp on the A2C loss of a match window, in place; with match_epochs > 1,
        further steps on the clipped surrogate of the same window."""
        if self.config.numpy_match_updates:
            self._numpy_step(rollout, returns)
            return
        advantages = None
        if self.config.match_epochs > 1 or self.config.normalize_advantages:
            # Every pass reads the window as the first layer does: centre PacMan's grid once,
            # not once a pass (centring was a sixth of a run's profile at 4 passes).
            rollout = dataclasses.replace(rollout, obs=self.network.prepare(rollout.obs))
            with torch.no_grad():
                _, values = self.network.functional(self.params, rollout.obs, False)
            advantages = returns - values
        if self.config.normalize_advantages:
            assert advantages is not None  # normalize_advantages entered the branch that sets it
            advantages = standardised(advantages)
            grads, _ = self._loss_gradient("match", rollout, returns, advantages)
        else:  # the first pass computes R_t - V(s_t) itself, bit for bit as before the option
            grads, _ = self._loss_gradient("match", rollout, returns)
        self._rmsprop_step_(grads)
        for _ in range(self.config.match_epochs - 1):
            self._rmsprop_step_(self._surrogate_gradient(rollout, returns, advantages))

    def _numpy_step(self, rollout: Rollout, returns: torch.Tensor) -> None:
        """:meth:`_step` in numpy (``numpy_match_updates``)."""
        assert self._numpy_update is not None  # _step calls this only where it was made
        where = f"match update {self.updates['match']} of the a2c learner"

        def check(quantity: str, value: float) -> None:
            check_finite(value, self.method_name, where, quantity)

        config = self.config
        self._numpy_update.match_step(
            rollout.obs.numpy(),
            rollout.actions.numpy(),
            returns.numpy(),
            rollout.behaviour_log_probs.numpy(),
            self.rmsprop.square_average,
            self.learning_rate,
            self.rmsprop_settings,
            self.coefficients,
            config.match_epochs,
            config.clip_range,
            config.normalize_advantages,
            check,
        )

    def _rmsprop_step_(self, grads: Sequence[torch.Tensor]) -> None:
        with torch.no_grad():
            optimizers.clipped_rmsprop_step_(
                list(self.params.values()),
                list(grads),
                list(self.rmsprop.square_average.values()),
                self.learning_rate,
                self.rmsprop_settings,
            )

    def _surrogate_gradient(
        self, rollout: Rollout, returns: torch.Tensor, advantages: torch.Tensor | None
    ) -> tuple[torch.Tensor, ...]:
        """∇_θ of the clipped-surrogate loss of a match window that π_old (μ) played."""
        logits, values = self.network.functional(self.params, rollout.obs, False)
        loss = a2c_loss(
            logits,
            values,
            rollout.actions,
            returns,
            self.coefficients,
            behaviour_log_probs=rollout.behaviour_log_probs,
            clip_range=self.config.clip_range,
            advantages=advantages,
        )
        where = f"match update {self.updates['match']} of the a2c learner (a further pass)"
        self._check_loss(loss, where)
        return grad_or_zeros(loss.total, list(self.params.values()), keep_graph=False)

    def _check_loss(self, loss: A2CLoss, where: str) -> None:
        """A non-finite loss raises, naming the part that is not finite and where."""
        if not bool(torch.isfinite(loss.total.detach())):
            for quantity, value in loss.parts().items():
                check_finite(value.detach(), self.method_name, where, quantity)

    # -- the practice update ---------------------------------------------------------------------

    def _tangent_buffer(self) -> FlatBuffer:
        if not self.tangent_buffer.fits(self.params):
            self.tangent_buffer = FlatBuffer(self.params)
        return self.tangent_buffer

    def _numpy_practice_gradient(
        self, rollout: Rollout, returns: torch.Tensor
    ) -> tuple[tuple[torch.Tensor, ...], SavedPass]:
        """:meth:`_loss_gradient` of a practice update in numpy (``numpy_practice_updates``)."""
        assert self._numpy_update is not None  # made wherever the option is on
        where = f"practice update {self.updates['practice']} of the a2c learner"

        def check(quantity: str, value: float) -> None:
            check_finite(value, self.method_name, where, quantity)

        grads, outputs = self._numpy_update.practice_gradient(
            rollout.obs.numpy(), rollout.actions.numpy(), returns.numpy(), self.coefficients, check
        )
        *trunk, features, logits, values = (torch.from_numpy(array) for array in outputs)
        saved = SavedPass(True, tuple(trunk), features, (logits, values))
        return tuple(torch.from_numpy(grads[name]) for name in self.params), saved

    def practice_update(self, rollout: Rollout, rewards: torch.Tensor) -> A2CPracticeUpdate:
        """θ' -> θ'' by one A2C step on the practice rewards; what a method needs to
        differentiate through it (``rewards`` may carry a graph to the method's parameters)."""
        self.updates["practice"] += 1
        state_before, learning_rate = self.rmsprop, self.learning_rate
        returns, discount_t, continues_t, bootstrap_t = self._returns(rollout, rewards.detach())
        saved: SavedPass | None
        if self.config.numpy_practice_updates:
            grads, saved = self._numpy_practice_gradient(rollout, returns)
        else:
            grads, saved = self._loss_gradient("practice", rollout, returns)
        step, self.rmsprop = optimizers.clipped_rmsprop_step(
            self.params,
            dict(zip(self.params, grads, strict=True)),
            self.rmsprop,
            learning_rate,
            self.rmsprop_settings,
            self._tangent_buffer(),
        )
        with torch.no_grad():
            for name, param in self.params.items():
                param.copy_(step.params_after[name])
        batch = PracticeSamples(
            rollout.obs,
            rollout.actions,
            rewards,
            discount_t,
            continues_t,
            bootstrap_t,
            saved=saved,
        )
        return A2CPracticeUpdate(self, step, batch, state_before, learning_rate)


@dataclass(frozen=True)
class A2CPracticeUpdate:
    """One practice update θ' -> θ'', kept so that a method can differentiate through it."""

    learner: A2C
    step: optimizers.InnerStep
    samples: PracticeSamples
    rmsprop_before: optimizers.RMSPropState  # the optimiser's state before the step
    learning_rate: float  # the step size it was taken with

    def reward_gradient(
        self, match: Rollout | MatchSamples, how: amg.Outer | None = None
    ) -> torch.Tensor:
        """[T] ∂L^ex(θ'')/∂r_t on ``match`` (replayed samples, or a match rollout with returns),
        importance weighted by π_θ''/μ, for each practice reward r_t the update learned from;
        the fast form (maths/a2c_meta_gradient.py). ``how``: the outer objective, the second
        moment held or differentiated, the ratios' truncation (amg.Outer; None: the paper's)."""
        how = amg.PAPER if how is None else how
        learner = self.learner
        reward_weights_t, loss = amg.a2c_reward_gradient(
            learner.forward,
            self.step,
            self.samples,
            self._match(match),
            learner.coefficients,
            learner.network.functional_jvp,
            how,
        )
        where = f"meta-gradient of practice update {learner.updates['practice']}"
        check_finite(loss.total.detach(), learner.method_name, where, "extrinsic loss at θ''")
        return reward_weights_t

    def meta_gradient(
        self,
        match: Rollout | MatchSamples,
        wrt: Sequence[torch.Tensor],
        how: amg.Outer | None = None,
    ) -> tuple[torch.Tensor, ...]:
        """∇_wrt L^ex(θ'') on ``match``: :meth:`reward_gradient` carried back through the
        practice rewards' autograd graph to ``wrt``."""
        return through_rewards(self.reward_gradient(match, how), self.samples.r_t, wrt)

    def reference_meta_gradient(
        self,
        match: Rollout | MatchSamples,
        wrt: Sequence[torch.Tensor],
        how: amg.Outer = amg.PAPER,
    ) -> tuple[torch.Tensor, ...]:
        """The same gradient by double backward (for tests and the perf check)."""
        learner = self.learner
        return amg.reference_a2c_meta_gradient(
            learner.forward,
            self.step.params_before,
            self.rmsprop_before,
            self.learning_rate,
            learner.rmsprop_settings,
            self.samples,
            self._match(match),
            learner.coefficients,
            wrt,
            how,
        )

    # -- diagnostics (meta_gradient's; none of them moves θ, η or a random generator) ----------

    @property
    def clipped(self) -> bool:
        """Whether the step's gradient was clipped to the learner's max_grad_norm."""
        return self.step.grad_norm > self.step.max_grad_norm

    def importance_ratios(self, match: Rollout | MatchSamples) -> torch.Tensor:
        """[M] π_θ''(a|s) / μ(a|s) on ``match``, untruncated (their spread is the diagnostic)."""
        samples = self._match(match)
        with torch.no_grad():
            logits, _ = self.learner.forward(self.step.params_after, samples.obs, False)
            log_pi = torch.log_softmax(logits, 1).gather(1, samples.actions[:, None]).squeeze(1)
            return torch.exp(log_pi - samples.behaviour_log_probs)

    def gradient_norms(self) -> dict[str, float]:
        """The global norms of the practice loss's terms at θ' (before clipping): "policy",
        "value" (times c_v) and "entropy" (times c_e); two more backward passes."""
        learner, samples = self.learner, self.samples
        returns = discounted_returns(
            samples.r_t.detach(), samples.discount_t, samples.continues_t, samples.bootstrap_t
        )
        before = self.step.params_before
        leaves = {name: p.detach().requires_grad_(True) for name, p in before.items()}
        logits, values = learner.forward(leaves, samples.obs, True)
        loss = a2c_loss(logits, values, samples.actions, returns, learner.coefficients)
        terms = {
            "policy": loss.policy,
            "value": learner.coefficients.value * loss.value,
            "entropy": learner.coefficients.entropy * loss.entropy,
        }
        norms = {}
        for index, (name, term) in enumerate(terms.items()):
            grads = torch.autograd.grad(
                term, list(leaves.values()), retain_graph=index < 2, allow_unused=True
            )
            present = [g for g in grads if g is not None]
            norms[name] = float(optimizers.global_norm(present)) if present else 0.0
        return norms

    @staticmethod
    def _match(match: Rollout | MatchSamples) -> MatchSamples:
        if isinstance(match, MatchSamples):
            return match
        if match.practice:
            raise ValueError("meta_gradient needs match samples, got a practice rollout")
        if match.returns is None:
            raise ValueError(
                "A2C's meta_gradient needs match samples with their returns: the rollouts "
                "learn_from_match receives carry them (Rollout.returns)"
            )
        return MatchSamples(match.obs, match.actions, match.behaviour_log_probs, match.returns)


class _Ledger:
    """Each copy's budget left, and the episodes it played (returns, lengths; cut ones too)."""

    def __init__(self, copies: int, budget: Budget) -> None:
        self.left = np.full(copies, budget.amount, dtype=np.int64)
        self.per_step = budget.unit == "steps"
        self.running_return = np.zeros(copies)
        self.running_length = np.zeros(copies, dtype=np.int64)
        self.returns: list[list[float]] = [[] for _ in range(copies)]
        self.lengths: list[list[int]] = [[] for _ in range(copies)]

    def record(self, which: np.ndarray, rewards: np.ndarray, ended: np.ndarray) -> np.ndarray:
        """Count one step of copies ``which``; return which of them have spent their budget."""
        self.running_return[which] += rewards
        self.running_length[which] += 1
        self.left[which] -= 1 if self.per_step else ended
        spent = self.left[which] == 0
        for i in which[ended | spent].tolist():
            self.returns[i].append(float(self.running_return[i]))
            self.lengths[i].append(int(self.running_length[i]))
            self.running_return[i], self.running_length[i] = 0.0, 0
        return spent

    def closed_returns(self) -> tuple[tuple[float, ...], ...]:
        return tuple(tuple(r) for r in self.returns)

    def closed_lengths(self) -> tuple[tuple[int, ...], ...]:
        return tuple(tuple(n) for n in self.lengths)


class _Step(NamedTuple):
    """One step of the live copies of a window (arrays over those copies)."""

    copy: np.ndarray  # which copies stepped
    t: np.ndarray  # the step's index in the window
    obs: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_obs: np.ndarray  # the final observation where an episode ended
    terminals: np.ndarray
    ends: np.ndarray  # the episode ended or the copy's budget ran out
    log_mu: np.ndarray


def _window_rollout(steps: list[_Step], practice: bool) -> Rollout:
    """A window's steps as one rollout ordered copy by copy, each copy's last step ending its
    piece."""
    copy, t, obs, actions, rewards, next_obs, terminals, ends, log_mu = (
        np.concatenate(column) for column in zip(*steps, strict=True)
    )
    order = np.lexsort((t, copy))
    copy, ends, rewards = copy[order], ends[order], rewards[order]
    ends[:-1] |= copy[1:] != copy[:-1]
    ends[-1] = True
    starts = np.flatnonzero(np.concatenate(([True], ends[:-1])))
    return Rollout(
        obs=torch.from_numpy(obs[order]),
        actions=torch.from_numpy(actions[order].astype(np.int64)),
        rewards=torch.from_numpy(rewards.astype(np.float32)),
        next_obs=torch.from_numpy(next_obs[order]),
        episode_ends=torch.from_numpy(ends),
        terminals=torch.from_numpy(terminals[order]),
        behaviour_log_probs=torch.from_numpy(log_mu[order].astype(np.float32)),
        practice=practice,
        episode_returns=tuple(np.add.reduceat(rewards, starts).tolist()),
        episode_lengths=tuple(np.diff(np.append(starts, len(ends))).tolist()),
    )


def a2c_from_env(env: EnvCopies, config: A2CConfig) -> A2C:
    """The learner for ``env``'s observations and actions."""
    space: Any = env.observation_space
    return A2C(space, int(env.action_space.n), config)
