"""meta_gradient: the paper's method; the practice reward r_η is learned by meta-gradient.

After each practice update θ' -> θ'', η descends ∇_η L^ex(θ''), the extrinsic loss of the updated
policy on match samples, differentiated through the practice update (agents/maths/
reinforce_meta_gradient.py, agents/maths/a2c_meta_gradient.py). Which match samples:

* ``match_samples="next"`` (the corridor's default, the paper's corridor agent): the *next* match,
  played by θ'' itself; the η step waits until that match is over.
* ``match_samples="previous"``: the match before the practice update, played by an older policy
  μ, and weighted by the importance ratio π_θ''(a|s) / μ(a|s). ``replay_matches=K`` adds the K
  matches before it, weighted in the same way.
* ``match_samples="replay"`` (A2C's, and its only one: the paper's Atari agents): a batch of
  ``batch_size`` match samples drawn from the latest ``buffer_size`` (Pong 12,000, PacMan 4,000,
  batch 1,000), each weighted by π_θ''/μ with μ stored with it; one η step after every practice
  update (A2C makes hundreds per practice period; waiting for the next match is not possible).

The first two are :class:`EpisodeMetaGradient`, the third :class:`ReplayMetaGradient`;
``MetaGradient(learner, options)`` builds whichever the options name. η's optimiser: with
next/previous, Adam at β = 0.01 (tuned on the corridor's seeds 100-109, with the learner's
plain-SGD practice steps); with replay, the paper's: RMSProp (decay 0.99, ε 1e-5, TensorFlow's
form) at β = 7e-4 annealed linearly to 0 over the run (β (1 - progress), progress the fraction of
blocks played).

Options beyond the paper's, each recorded in results, for the reproduction study (README, "Does
practice help?"): the η-gradient's outer objective, RMSProp's second moment in the lookahead and
the importance ratios' truncation (A2C; agents/maths/a2c_meta_gradient.Outer), the η-gradient's
clipping, the practice reward's scale, η's RMSProp starting state; and two controls: the η step
with its sign flipped (η ascends L^ex), and η frozen after k steps. Diagnostics per block (besides
random_reward's): ``eta_steps``, ``eta_grad_norm`` (before clipping), ``eta_clip_rate``; with
replay, on one η step in ``diagnostics_every``, ``eta_grad_cosine`` (between the η-gradients of
two independent batches), ``eta_policy_share`` (‖∇_η of the policy term alone‖ / ‖∇_η‖) and
``importance_ess`` (the batch's importance weights' effective sample fraction); with any match
samples, on one η step in ``diagnostics_every``, ``eta_oracle_alignment``: the cosine between
-∂L^ex/∂r_t over the step's practice samples (the η-gradient's direction in practice-reward
space, of the run's objective) and the game's oracle reward on them, centred (diagnostics.
oracle_alignment; the block's mean over the steps whose samples' oracle rewards differ, NaN
without one, or without an oracle: pixels).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, replace
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
import torch
from annotated_types import Ge, Gt

from ..errors import check_finite
from ..maths import a2c_meta_gradient as amg
from ..maths import optimizers
from ..networks import FlaggedNetwork, SavedPass
from ..replay import ReplayBuffer
from ..rollout import Rollout
from .base import MethodOptions, PracticeUpdate, register_method
from .diagnostics import PracticeOracle, cosine, effective_sample_fraction, oracle_alignment
from .practice_rewards import RewardNetworkPractice

# η's RMSProp with replay: the paper's Appendix (decay 0.99, ε 1e-5), not clipped.
ETA_RMSPROP = optimizers.RMSPropSettings(alpha=0.99, eps=1e-5)
PONG_BUFFER, OTHER_BUFFER, BATCH = 12_000, 4_000, 1_000  # the paper's Appendix (Pong, PacMan)


def through_saved_pass(
    network: FlaggedNetwork,
    params: dict[str, torch.Tensor],
    saved: SavedPass,
    reward_weights_t: torch.Tensor,
) -> tuple[torch.Tensor, ...]:
    """Σ_t W_t ∇_η r_η(s_t), in ``params``' order, from the reward network's pass on the practice
    samples (FlaggedNetwork.vjp: by hand, no autograd graph)."""
    with torch.no_grad():
        grads = network.vjp(params, saved, reward_weights_t[:, None].to(saved.features.dtype))
    return tuple(grads[name] for name in params)


@register_method
class MetaGradient(RewardNetworkPractice):
    """A reward network, initialised as random_reward's, whose parameters η learn, by
    meta-gradient, what practice helps."""

    name = "meta_gradient"

    @dataclass(frozen=True)
    class Options(MethodOptions):
        # Which match samples evaluate θ''; None: "next" with REINFORCE, "replay" with A2C.
        match_samples: Literal["next", "previous", "replay"] | None = None
        # β; None: 0.01 for next/previous (Adam; tuned on the corridor with SGD practice steps),
        # 7e-4 for replay (the paper).
        learning_rate: Annotated[float, Gt(0)] | None = None
        # next/previous only: earlier matches added to the samples.
        replay_matches: Annotated[int, Ge(0)] = 0
        # replay only; None: 12,000 on Pong, 4,000 elsewhere.
        buffer_size: Annotated[int, Ge(1)] | None = None
        batch_size: Annotated[int, Ge(1)] | None = None  # replay only; None: 1,000
        # A2C only (amg.Outer); None: the paper's. The outer loss: "full" A2C loss or its
        # "policy" term (LIRPG's).
        objective: Literal["full", "policy"] | None = None
        # A2C only; None: "held". RMSProp's new second moment in the lookahead: "held" a constant,
        # or "differentiated" (LIRPG's code).
        second_moment: Literal["held", "differentiated"] | None = None
        max_ratio: Annotated[float, Gt(0)] | None = None  # A2C only: ρ truncated here; None: not
        # The η-gradient clipped to this global norm before each η step; None: not clipped.
        eta_max_grad_norm: Annotated[float, Gt(0)] | None = None
        reward_scale: Annotated[float, Gt(0)] = 1.0  # as random_reward's
        # replay only; None: "ones". η's RMSProp second moment at the start: TensorFlow's ones,
        # or zeros (torch's; the first steps are then about β (1 - α)^-1/2 per entry).
        eta_initial_square: Literal["ones", "zeros"] | None = None
        # Controls. -1: each η step ascends L^ex (the sign-flipped step).
        eta_step_sign: Literal[1, -1] = 1
        freeze_eta_after: Annotated[int, Ge(0)] | None = None  # η stops after this many steps
        diagnostics_every: Annotated[int, Ge(1)] | None = 10  # as random_reward's

    A2C_ONLY: ClassVar[tuple[str, ...]] = ("objective", "second_moment", "max_ratio")

    @classmethod
    def resolve_options(cls, options: Any, learner: str, game: str) -> Any:
        """Fill the defaults of ``learner`` and ``game``; refuse settings the mode ignores."""
        samples = options.match_samples or ("replay" if learner == "a2c" else "next")
        if learner != "a2c":
            for name in cls.A2C_ONLY:
                if getattr(options, name) is not None:
                    raise ValueError(
                        f"{name}={getattr(options, name)!r} applies to the a2c learner's "
                        f"η-gradient, not {learner!r}'s"
                    )
        if learner == "a2c" and samples != "replay":
            raise ValueError(
                f"match_samples={samples!r} is not allowed with the a2c learner: it updates η "
                "after every practice update, on replayed match samples ('replay')"
            )
        if samples == "replay":
            if learner != "a2c":
                raise ValueError(f"match_samples='replay' needs the a2c learner, not {learner!r}")
            if options.replay_matches:
                raise ValueError("replay_matches applies to 'next' and 'previous', not 'replay'")
            return replace(
                options,
                match_samples=samples,
                learning_rate=options.learning_rate or 7e-4,
                buffer_size=options.buffer_size
                or (PONG_BUFFER if game.startswith("pong_v") else OTHER_BUFFER),
                batch_size=options.batch_size or BATCH,
                objective=options.objective or amg.PAPER.objective,
                second_moment=options.second_moment or amg.PAPER.second_moment,
                eta_initial_square=options.eta_initial_square or "ones",
            )
        for name in ("buffer_size", "batch_size", "eta_initial_square"):
            if getattr(options, name) is not None:
                raise ValueError(f"{name} applies to match_samples='replay' (A2C), not {samples!r}")
        return replace(options, match_samples=samples, learning_rate=options.learning_rate or 0.01)

    def __new__(cls, learner: Any, options: Any = None) -> MetaGradient:
        if cls is MetaGradient:  # the registered name builds the class its match samples need
            resolved = cls._resolved(learner, options)
            cls = ReplayMetaGradient if resolved.match_samples == "replay" else EpisodeMetaGradient
        return super().__new__(cls)

    @classmethod
    def _resolved(cls, learner: Any, options: Any) -> Any:
        options = cls.Options() if options is None else options
        if options.match_samples is None or options.learning_rate is None:
            options = cls.resolve_options(options, learner.name, "")
        return options

    def __init__(self, learner: Any, options: Any = None) -> None:
        super().__init__(learner, options)
        self.options: MetaGradient.Options = self._resolved(learner, self.options)
        named = dict(self.reward_network.named_parameters())
        self.named_parameters = named  # updated in place: the same tensors all run
        self.parameters = list(named.values())
        self.meta_updates = 0
        self.oracle = PracticeOracle(getattr(learner, "game", None), learner.name == "a2c")

    DIAGNOSTICS: tuple[str, ...] = (
        *RewardNetworkPractice.DIAGNOSTICS,
        "eta_steps",
        "eta_grad_norm",
        "eta_clip_rate",
        "eta_grad_cosine",
        "eta_policy_share",
        "importance_ess",
        "eta_oracle_alignment",
    )
    DIAGNOSTIC_TOTALS: tuple[str, ...] = ("eta_steps",)

    @property
    def frozen(self) -> bool:
        """Whether η has taken all the steps ``freeze_eta_after`` allows."""
        limit = self.options.freeze_eta_after
        return limit is not None and self.meta_updates >= limit

    def _descend(self, grads: list[tuple[torch.Tensor, ...]]) -> None:
        """One step on η per gradient, in order (clipped, its sign as the options say)."""
        limit, sign = self.options.eta_max_grad_norm, self.options.eta_step_sign
        for grad in grads:
            if self.frozen:
                return
            for name, g in zip(self.named_parameters, grad, strict=True):
                check_finite(g, self.name, f"η step {self.meta_updates + 1}", f"gradient of {name}")
            norm = float(optimizers.global_norm(list(grad)))
            self.measured.add("eta_grad_norm", norm)
            self.measured.add("eta_steps", 1)
            scale = float(sign)
            if limit is not None:
                self.measured.add("eta_clip_rate", float(norm > limit))
                scale *= optimizers.clip_scale(norm, limit)
            if scale != 1.0:
                grad = tuple(g * scale for g in grad)
            self._eta_step(grad)
            self.meta_updates += 1

    def _eta_step(self, grad: tuple[torch.Tensor, ...]) -> None:
        """Move η (in place) along ``grad``, given in ``self.parameters``' order."""
        raise NotImplementedError

    def _measures_step(self, step: int) -> bool:
        """Whether η step ``step`` (1 for the first) is one the costly diagnostics measure."""
        every, limit = self.options.diagnostics_every, self.options.freeze_eta_after
        return every is not None and step % every == 0 and (limit is None or step <= limit)

    def _align(self, practice: Rollout, reward_gradient_t: torch.Tensor) -> None:
        """Add the oracle alignment of one η step's ∂L^ex/∂r_t on ``practice`` (nothing where
        it is NaN, so that a block's mean is over the steps that measured one)."""
        oracle_t = self.oracle(practice)
        if oracle_t is None:
            return
        alignment = oracle_alignment(reward_gradient_t, oracle_t)
        if not np.isnan(alignment):
            self.measured.add("eta_oracle_alignment", alignment)


class EpisodeMetaGradient(MetaGradient):
    """meta_gradient on the next or the previous match (REINFORCE): η's gradient through the
    rewards' autograd graph, torch's Adam on η."""

    def __init__(self, learner: Any, options: Any = None) -> None:
        super().__init__(learner, options)
        assert self.options.learning_rate is not None
        # η is not differentiated through, so torch's own Adam steps it.
        self.eta_optimizer = torch.optim.Adam(self.parameters, lr=self.options.learning_rate)
        # Practice updates awaiting the next match, with their rollouts (for the diagnostics).
        self.pending: list[tuple[Rollout, PracticeUpdate]] = []
        self.recent_matches: deque[Rollout] = deque(maxlen=self.options.replay_matches + 1)

    def practice_reward(self, practice: Rollout) -> torch.Tensor:
        return self._scaled(self.reward_network(practice.next_obs, practice=True))  # with graph

    def learn_from_practice(self, practice: Rollout, update: PracticeUpdate) -> None:
        self.monitor.observe(update, self.measured)
        if self.frozen:
            return
        if self.options.match_samples == "next":
            self.pending.append((practice, update))
        elif self.recent_matches:
            samples = self._match_samples()
            self._measure_alignment(practice, update, samples, self.meta_updates + 1)
            self._descend([update.meta_gradient(samples, self.parameters)])

    def learn_from_match(self, match: Rollout) -> None:
        self.recent_matches.append(match)
        if self.options.match_samples == "next":
            samples = self._match_samples()
            for offset, (practice, update) in enumerate(self.pending, 1):
                self._measure_alignment(practice, update, samples, self.meta_updates + offset)
            # Every gradient is taken before η moves: each update's graph holds the η it used.
            grads = [update.meta_gradient(samples, self.parameters) for _, update in self.pending]
            self.pending.clear()
            self._descend(grads)

    def _measure_alignment(
        self, practice: Rollout, update: PracticeUpdate, samples: Rollout, step: int
    ) -> None:
        """The oracle alignment of η step ``step``, on one in ``diagnostics_every``: ∂L^ex/∂r_t
        once more (the η step's own goes on through the rewards' graph inside the update)."""
        if self._measures_step(step):
            self._align(practice, update.reward_gradient(samples))

    def _match_samples(self) -> Rollout:
        """The latest match and up to ``replay_matches`` before it, as one rollout."""
        return Rollout.concatenate(list(self.recent_matches))

    def _eta_step(self, grad: tuple[torch.Tensor, ...]) -> None:
        for parameter, g in zip(self.parameters, grad, strict=True):
            parameter.grad = g
        self.eta_optimizer.step()


class ReplayMetaGradient(MetaGradient):
    """meta_gradient on replayed match samples (A2C, the paper's Atari agents): ∂L^ex/∂r_t from
    the update, carried back through the reward network's saved pass by hand; RMSProp on η."""

    def __init__(self, learner: Any, options: Any = None) -> None:
        super().__init__(learner, options)
        assert self.options.buffer_size is not None
        seed = int(torch.randint(2**62, ()).item())  # drawn under the run's method seed
        self.buffer = ReplayBuffer(
            self.options.buffer_size, np.random.default_rng(seed), self.learner.prepare_observations
        )
        # The diagnostics' second batches come from a generator of their own (derived from the
        # same seed), so that measuring changes nothing the run learns.
        self.diagnostic_rng = np.random.default_rng([seed, 1])
        self.rmsprop = optimizers.RMSPropState.initial(self.named_parameters)
        if self.options.eta_initial_square == "zeros":
            self.rmsprop = optimizers.RMSPropState(
                {name: torch.zeros_like(v) for name, v in self.rmsprop.square_average.items()}
            )
        self.outer = amg.Outer(
            self.options.objective or amg.PAPER.objective,
            self.options.second_moment or amg.PAPER.second_moment,
            self.options.max_ratio,
        )
        self.reward_pass: tuple[Rollout, SavedPass] | None = None  # the latest practice's

    def practice_reward(self, practice: Rollout) -> torch.Tensor:
        # The η-gradient differentiates this pass by hand (FlaggedNetwork.vjp), which spares
        # autograd's per-call cost on every practice update; so no graph is recorded.
        with torch.no_grad():
            rewards, saved = self.reward_network.functional_saving(
                self.named_parameters, practice.next_obs, True
            )
        self.reward_pass = (practice, saved)
        return self._scaled(rewards)

    def learn_from_practice(self, practice: Rollout, update: PracticeUpdate) -> None:
        self.monitor.observe(update, self.measured)
        if len(self.buffer) and not self.frozen:
            assert self.options.batch_size is not None
            batch = self.buffer.sample(self.options.batch_size)
            saved = self._take_pass(practice)
            weights = self._reward_weights(update, batch)
            grad = self._through(saved, weights)
            if self._measures_step(self.meta_updates + 1):
                self._measure(saved, update, batch, grad)
                self._align(practice, weights)
            self._descend([grad])

    def _measure(
        self, saved: SavedPass, update: Any, batch: Any, grad: tuple[torch.Tensor, ...]
    ) -> None:
        """The costly η diagnostics, at the η before the step: the cosine with the η-gradient
        of an independent batch, the policy term's share, the importance weights' spread."""
        assert self.options.batch_size is not None
        other = self.buffer.sample(self.options.batch_size, self.diagnostic_rng)
        self.measured.add("eta_grad_cosine", cosine(grad, self._carried(saved, update, other)))
        policy = self._carried(saved, update, batch, replace(self.outer, objective="policy"))
        norm, policy_norm = (float(optimizers.global_norm(list(g))) for g in (grad, policy))
        if norm > 0:
            self.measured.add("eta_policy_share", policy_norm / norm)
        self.measured.add(
            "importance_ess", effective_sample_fraction(update.importance_ratios(batch))
        )

    def learn_from_match(self, match: Rollout) -> None:
        self.buffer.add(match)

    def _take_pass(self, practice: Rollout) -> SavedPass:
        """The reward network's saved pass on ``practice`` (once: η is about to move)."""
        if self.reward_pass is None or self.reward_pass[0] is not practice:
            raise RuntimeError(
                "meta_gradient has no saved reward pass for this practice rollout: its rewards "
                "were computed on another rollout, or the pass was used already"
            )
        saved = self.reward_pass[1]
        self.reward_pass = None
        return saved

    def _replay_gradient(
        self, practice: Rollout, update: PracticeUpdate, batch: Any
    ) -> tuple[torch.Tensor, ...]:
        """∇_η L^ex(θ'') on ``batch``: ∂L^ex/∂r_t from the update, carried back through the
        reward network's saved pass on ``practice``."""
        return self._carried(self._take_pass(practice), update, batch)

    def _carried(
        self, saved: SavedPass, update: Any, batch: Any, how: amg.Outer | None = None
    ) -> tuple[torch.Tensor, ...]:
        """∂L^ex/∂r_t on ``batch`` (the η-gradient ``how`` says) carried to η through the
        reward network's pass (and the rewards' scale)."""
        return self._through(saved, self._reward_weights(update, batch, how))

    def _reward_weights(
        self, update: Any, batch: Any, how: amg.Outer | None = None
    ) -> torch.Tensor:
        """[T] ∂L^ex/∂r_t on ``batch`` of the η-gradient ``how`` says (the run's by default)."""
        return update.reward_gradient(batch, self.outer if how is None else how)

    def _through(
        self, saved: SavedPass, reward_weights_t: torch.Tensor
    ) -> tuple[torch.Tensor, ...]:
        """∂L^ex/∂r_t carried to η through the reward network's pass (and the rewards' scale)."""
        return through_saved_pass(
            self.reward_network,
            self.named_parameters,
            saved,
            reward_weights_t * self.options.reward_scale,
        )

    def _eta_step(self, grad: tuple[torch.Tensor, ...]) -> None:
        # TensorFlow's RMSProp (ε inside the square root, v from ones by default), as the
        # paper's η: torch.optim.RMSprop has ε outside and v from zeros.
        assert self.options.learning_rate is not None
        rate = self.options.learning_rate * (1.0 - self.learner.progress)
        current = {name: p.detach() for name, p in self.named_parameters.items()}
        new, self.rmsprop, _ = optimizers.rmsprop_update(
            current, dict(zip(current, grad, strict=True)), self.rmsprop, rate, ETA_RMSPROP
        )
        with torch.no_grad():
            for name, parameter in self.named_parameters.items():
                parameter.copy_(new[name])
