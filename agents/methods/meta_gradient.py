"""meta_gradient: the paper's method; the practice reward r_η is learned by meta-gradient.

After each practice update θ' -> θ'', η descends ∇_η L^ex(θ''), the extrinsic loss of the updated
policy on match samples, differentiated through the practice update (agents/meta_gradient.py):

* ``match_samples="next"`` (default, the paper's corridor agent): the samples are the *next*
  match, played by θ'' itself; the η step waits until that match is over.
* ``match_samples="previous"``: the samples are the match before the practice update, played by an
  older policy μ, and weighted by the importance ratio π_θ''(a|s) / μ(a|s).
* ``replay_matches=K`` adds the K matches before those, importance weighted in the same way: more
  match samples per η step, so a less noisy meta-gradient (the paper's Atari agents use a replay
  buffer of match samples for the same reason).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Literal

import torch

from .. import meta_gradient as mg
from ..rollout import Rollout
from .base import PracticeUpdate, register_method
from .random_reward import RandomReward


@register_method
class MetaGradient(RandomReward):
    """A random_reward network whose parameters η learn, by Adam, what practice helps matches."""

    name = "meta_gradient"

    @dataclass(frozen=True)
    class Options:
        match_samples: Literal["next", "previous"] = "next"  # which match evaluates θ''
        # β, Adam's step size for η; tuned on seeds 100-119 (0.01 saturates the tanh in ~10
        # matches: Adam's steps do not shrink with the gradient, and tanh's gradient vanishes).
        learning_rate: float = 3e-4
        replay_matches: int = 0  # earlier matches added to the outer loss's samples

        def __post_init__(self) -> None:
            if self.match_samples not in ("next", "previous"):
                raise ValueError(
                    f"match_samples={self.match_samples!r} is not allowed; "
                    "choose 'next' or 'previous'"
                )
            if not isinstance(self.learning_rate, int | float) or not self.learning_rate > 0:
                raise ValueError(f"learning_rate={self.learning_rate!r} must be a number > 0")
            replay = self.replay_matches
            if isinstance(replay, bool) or not isinstance(replay, int) or replay < 0:
                raise ValueError(f"replay_matches={replay!r} must be an integer >= 0")

    def __init__(self, learner, options=None) -> None:  # type: ignore[no-untyped-def]
        super().__init__(learner, options)
        self.options: MetaGradient.Options
        self.parameters = list(self.reward_network.parameters())
        self.adam = mg.AdamState.zeros_like(dict(self.reward_network.named_parameters()))
        self.pending: list[PracticeUpdate] = []  # practice updates awaiting the next match
        self.recent_matches: deque[Rollout] = deque(maxlen=self.options.replay_matches + 1)
        self.meta_updates = 0

    def learn_from_practice(self, practice: Rollout, update: PracticeUpdate) -> None:
        if self.options.match_samples == "next":
            self.pending.append(update)
        elif self.recent_matches:
            self._descend([update.meta_gradient(self._match_samples(), self.parameters)])

    def learn_from_match(self, match: Rollout) -> None:
        self.recent_matches.append(match)
        if self.options.match_samples == "next":
            samples = self._match_samples()
            # Every gradient is taken before η moves: each update's graph holds the η it used.
            grads = [update.meta_gradient(samples, self.parameters) for update in self.pending]
            self.pending.clear()
            self._descend(grads)

    def _match_samples(self) -> Rollout:
        """The latest match and up to ``replay_matches`` before it, as one rollout."""
        return Rollout.concatenate(list(self.recent_matches))

    def _descend(self, grads: list[tuple[torch.Tensor, ...]]) -> None:
        """One Adam step on η per gradient, in order."""
        named = dict(self.reward_network.named_parameters())
        for grad in grads:
            new, self.adam, _ = mg.adam_update(
                {name: p.detach() for name, p in named.items()},
                dict(zip(named, grad, strict=True)),
                self.adam,
                self.options.learning_rate,
            )
            with torch.no_grad():
                for name, parameter in named.items():
                    parameter.copy_(new[name])
            self.meta_updates += 1
