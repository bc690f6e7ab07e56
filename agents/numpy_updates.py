"""A2C's updates in numpy, for an actor-critic with an MLP trunk (``numpy_match_updates``,
``numpy_practice_updates``).

The same maths as the torch path (maths/losses.py's A2C loss and clipped surrogate, the global
norm clip and TensorFlow's RMSProp of maths/optimizers.py), with the gradient written out for
the MLP: on Pong's and PacMan's small feature networks torch's per-op and autograd costs are
most of an update, and this path takes a quarter of its time. It is not torch's result bit for
bit (float32 sums in another order), so a suite that turns it on is a version of its own.

Its products are large enough for OpenBLAS to split over threads, and split they sum in another
order: a PacMan run's seed played other matches on two threads than on one. So the updates
limit numpy's BLAS to one thread in their process, as a sweep's run processes already are.

A match update is made here whole: parameters and the optimiser's squared-gradient averages are
numpy views of the learner's tensors, updated in place, so the torch network and the numpy
acting view follow every step (nobody differentiates through a match update). A practice update
takes only its gradient and forward pass from here: the step itself stays torch's, whose record
(maths/optimizers.InnerStep) a meta-gradient differentiates through.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
import torch
from threadpoolctl import threadpool_limits

from .maths.losses import LossCoefficients
from .maths.optimizers import RMSPropSettings, clip_scale
from .networks import ActorCritic, MLPTrunk, NumpyActorCritic

# check(quantity, value) raises where a loss part is not finite (A2C names the update).
FiniteCheck = Callable[[str, float], None]


class NumpyUpdates:
    """Gradient steps on match windows, in place, and practice gradients, for ``network``'s
    parameters ``params`` (float32, an MLP trunk on flat features).

    Raises:
        ValueError: the network has a grid or conv trunk, or parameters that are not float32.
    """

    def __init__(self, network: ActorCritic, params: Mapping[str, torch.Tensor]) -> None:
        trunk = network.body.trunk
        if not isinstance(trunk, MLPTrunk):
            raise ValueError(
                f"numpy updates (numpy_match_updates, numpy_practice_updates) need an MLP trunk "
                f"on flat features; this network has a {type(trunk).__name__} (grid_conv, "
                f"grid_centre, grid_window, grid_overview and pixels are torch's only): leave "
                f"both False"
            )
        if any(p.dtype != torch.float32 for p in params.values()):
            raise ValueError("numpy updates read float32 parameters")
        threadpool_limits(1, user_api="blas")  # one result a seed, whatever the process set
        self.names = list(params)
        self.views = {name: p.detach().numpy() for name, p in params.items()}
        self.layers = [f"body.trunk.layers.{i}" for i in range(len(trunk.layers))]
        self.network = NumpyActorCritic(network)  # its forward pass, the one acting makes
        separate = "practice_value_head.weight" in self.views
        self.practice_value_head = "practice_value_head" if separate else "value_head"

    def match_step(
        self,
        obs: np.ndarray,
        actions: np.ndarray,
        returns: np.ndarray,
        behaviour_log_probs: np.ndarray,
        square_average: Mapping[str, torch.Tensor],
        learning_rate: float,
        settings: RMSPropSettings,
        coefficients: LossCoefficients,
        passes: int,
        clip_range: float,
        normalize_advantages: bool,
        check: FiniteCheck,
    ) -> None:
        """``passes`` clipped RMSProp steps on one match window: the A2C loss, then PPO's clipped
        surrogate against the policy that played (``behaviour_log_probs``), advantages fixed at
        the first pass's values (standardised over the window with ``normalize_advantages``)."""
        squares = {name: square_average[name].numpy() for name in self.names}
        x = self.network.scaled(obs)
        advantages = None
        # A non-finite loss is named by ``check``; numpy's own warnings would only repeat it.
        with np.errstate(all="ignore"):
            for done in range(passes):
                outputs = self.network.activations(x, practice=False)
                if advantages is None:
                    advantages = returns - outputs[-1]
                    if normalize_advantages:
                        centred = advantages - advantages.mean()
                        advantages = centred / (centred.std() + np.float32(1e-8))
                grads = self._gradient(
                    outputs,
                    actions,
                    returns,
                    advantages,
                    behaviour_log_probs if done else None,
                    clip_range,
                    coefficients,
                    check,
                )
                self._rmsprop_step(grads, squares, learning_rate, settings)

    def practice_gradient(
        self,
        obs: np.ndarray,
        actions: np.ndarray,
        returns: np.ndarray,
        coefficients: LossCoefficients,
        check: FiniteCheck,
    ) -> tuple[dict[str, np.ndarray], list[np.ndarray]]:
        """∂L/∂θ of the A2C loss of a practice rollout (the practice flag, its value head), for
        every parameter (zeros where the loss does not reach), and the forward pass it was taken
        on (NumpyActorCritic.activations), which the meta-gradient's JVP reuses."""
        outputs = self.network.activations(self.network.scaled(obs), practice=True)
        with np.errstate(all="ignore"):  # a non-finite loss is named by ``check``
            grads = self._gradient(
                outputs,
                actions,
                returns,
                returns - outputs[-1],
                None,
                0.0,
                coefficients,
                check,
                practice=True,
            )
        every = {
            name: grads[name] if name in grads else np.zeros_like(view)
            for name, view in self.views.items()
        }
        return every, outputs

    def _gradient(
        self,
        outputs: list[np.ndarray],
        actions: np.ndarray,
        returns: np.ndarray,
        advantages: np.ndarray,
        behaviour_log_probs: np.ndarray | None,
        clip_range: float,
        coefficients: LossCoefficients,
        check: FiniteCheck,
        practice: bool = False,
    ) -> dict[str, np.ndarray]:
        """∂L/∂θ of the A2C loss (``behaviour_log_probs`` None) or of the clipped surrogate, with
        the match flag and value head (or, ``practice``, the practice flag and its value head)."""
        views = self.views
        *hidden, features, logits, values = outputs
        batch = len(logits)
        rows = np.arange(batch)
        shifted = logits - logits.max(1, keepdims=True)
        log_probs = shifted - np.log(np.exp(shifted).sum(1, keepdims=True))
        probs = np.exp(log_probs)
        log_pi = log_probs[rows, actions]
        entropy = -(probs * log_probs).sum(1)
        if behaviour_log_probs is None:
            policy = -(advantages * log_pi).mean()
            d_log_pi = -advantages / batch
        else:
            ratio = np.exp(log_pi - behaviour_log_probs)
            clipped = np.clip(ratio, 1.0 - clip_range, 1.0 + clip_range)
            unclipped = ratio * advantages <= clipped * advantages  # where the min is ρ A
            policy = -np.minimum(ratio * advantages, clipped * advantages).mean()
            d_log_pi = np.where(unclipped, -advantages * ratio / batch, 0.0).astype(np.float32)
        value_loss = np.square(values - returns).mean()
        total = policy + coefficients.value * value_loss - coefficients.entropy * entropy.mean()
        if not np.isfinite(total):
            for quantity, part in (
                ("policy loss", policy),
                ("value loss", value_loss),
                ("entropy", entropy.mean()),
            ):
                check(quantity, float(part))
        # ∂/∂logits of the policy term (through log π(a)), and of -c_e H: c_e p (log p + H) / B.
        d_logits = -probs * d_log_pi[:, None]
        d_logits[rows, actions] += d_log_pi
        d_logits += (coefficients.entropy / batch) * probs * (log_probs + entropy[:, None])
        d_values = (2.0 * coefficients.value / batch) * (values - returns)
        head = self.practice_value_head if practice else "value_head"
        grads = {
            "policy_head.weight": d_logits.T @ features,
            "policy_head.bias": d_logits.sum(0),
            head + ".weight": d_values[None, :] @ features,
            head + ".bias": d_values.sum(0, keepdims=True),
        }
        d_features = d_logits @ views["policy_head.weight"] + np.outer(
            d_values, views[head + ".weight"][0]
        )
        embedding = np.zeros_like(views["body.embedding"])
        embedding[1 if practice else 0] = d_features.sum(0)  # the flag's row; the other gets 0
        grads["body.embedding"] = embedding
        d_out = d_features
        for i in reversed(range(len(self.layers))):
            layer = self.layers[i]
            d_out = d_out * (hidden[i + 1] > 0)
            grads[layer + ".weight"] = d_out.T @ hidden[i]
            grads[layer + ".bias"] = d_out.sum(0)
            if i:
                d_out = d_out @ views[layer + ".weight"]
        return grads

    def _rmsprop_step(
        self,
        grads: dict[str, np.ndarray],
        squares: dict[str, np.ndarray],
        learning_rate: float,
        settings: RMSPropSettings,
    ) -> None:
        """Clip to the global norm, then TensorFlow's RMSProp, in place (a head that the
        gradient does not reach, practice's value head, keeps its state: its gradient is 0)."""
        assert settings.max_grad_norm is not None  # A2C's settings always clip
        norm = float(np.sqrt(sum(float(np.dot(g.ravel(), g.ravel())) for g in grads.values())))
        scale = np.float32(clip_scale(norm, settings.max_grad_norm))
        alpha = np.float32(settings.alpha)
        for name in self.names:
            square = squares[name]
            square *= alpha
            if name not in grads:
                continue
            clipped = grads[name] * scale
            square += (1 - alpha) * clipped * clipped
            self.views[name] -= (
                np.float32(learning_rate) * clipped / np.sqrt(square + np.float32(settings.eps))
            )
