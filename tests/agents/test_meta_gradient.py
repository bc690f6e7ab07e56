"""The meta-gradient maths against hand-computed values and a double-backward reference."""

from __future__ import annotations

import math

import pytest
import torch
from torch.func import functional_call

from practice_bench.agents.maths import autodiff, losses, optimizers, samples
from practice_bench.agents.maths import reinforce_meta_gradient as rmg
from practice_bench.agents.maths.returns import discounted_returns, returns_vjp
from practice_bench.agents.networks import FlaggedMLP


def tensor(values: list[float]) -> torch.Tensor:
    return torch.tensor(values, dtype=torch.float64)


# -- returns -----------------------------------------------------------------------------------


def test_returns_of_one_episode_by_hand() -> None:
    g = discounted_returns(tensor([1, 2, 3]), tensor([0.5] * 3), tensor([1, 1, 0]))
    assert g.tolist() == [1 + 0.5 * (2 + 0.5 * 3), 2 + 0.5 * 3, 3]


def test_returns_restart_at_each_episode_and_bootstrap_only_where_cut() -> None:
    r, discount = tensor([1, 2, 3, 4]), tensor([0.5, 0.5, 0.5, 0.5])
    continues = tensor([1, 0, 1, 0])
    assert discounted_returns(r, discount, continues).tolist() == [2.0, 2.0, 5.0, 4.0]
    bootstrap = tensor([100, 10, 100, 20])  # read only after the cut steps 1 and 3
    g = discounted_returns(r, discount, continues, bootstrap)
    assert g.tolist() == [1 + 0.5 * 7, 2 + 0.5 * 10, 3 + 0.5 * 14, 4 + 0.5 * 20]
    terminated = tensor([0.5, 0.0, 0.5, 0.5])  # episode 1 terminated: no bootstrap after step 1
    assert discounted_returns(r, terminated, continues, bootstrap)[:2].tolist() == [
        2.0,
        2.0,
    ]


def test_returns_vjp_by_hand_and_against_autograd() -> None:
    weights = returns_vjp(tensor([1, 1, 1]), tensor([0.5] * 3), tensor([1, 1, 0]))
    assert weights.tolist() == [1.0, 1.5, 1.75]  # Σ_t G_t = r_0 + 1.5 r_1 + 1.75 r_2
    torch.manual_seed(0)
    r = torch.randn(7, dtype=torch.float64, requires_grad=True)
    discount = torch.rand(7, dtype=torch.float64)
    continues = tensor([1, 1, 0, 1, 0, 1, 0])
    assert torch.autograd.gradcheck(
        lambda rewards: discounted_returns(rewards, discount, continues), (r,)
    )
    w = torch.randn(7, dtype=torch.float64)
    (expected,) = torch.autograd.grad((w * discounted_returns(r, discount, continues)).sum(), r)
    assert torch.allclose(returns_vjp(w, discount, continues), expected)


def test_fractional_continuations_give_gae_lambda_returns() -> None:
    """continues λ and V(s_{t+1}) at every step: G_t - V(s_t) is GAE's advantage, Σ (γλ)^k δ_{t+k},
    the last step of each piece bootstrapping fully; the VJP still matches autograd."""
    torch.manual_seed(1)
    gamma, lam = 0.9, 0.7
    r = torch.randn(6, dtype=torch.float64, requires_grad=True)
    values = torch.randn(6, dtype=torch.float64)  # V(s_t)
    next_values = torch.randn(6, dtype=torch.float64)  # V(s_{t+1})
    next_values[:2] = values[1:3]  # within piece 0 (steps 0-2), s_{t+1} is the next step's s
    next_values[3:5] = values[4:6]
    discount = torch.full((6,), gamma, dtype=torch.float64)
    discount[2] = 0.0  # piece 0 terminated at step 2; piece 1 (steps 3-5) was cut
    ends = torch.tensor([0, 0, 1, 0, 0, 1], dtype=torch.bool)
    continues = torch.where(ends, 0.0, lam).to(torch.float64)
    g = discounted_returns(r, discount, continues, next_values)
    deltas = r.detach() + discount * next_values - values
    advantage, expected = 0.0, []
    for t in range(5, -1, -1):
        advantage = deltas[t] + (0.0 if ends[t] else gamma * lam * advantage)
        expected.insert(0, float(advantage + values[t]))
    assert torch.allclose(g.detach(), torch.tensor(expected, dtype=torch.float64))
    w = torch.randn(6, dtype=torch.float64)
    (by_autograd,) = torch.autograd.grad((w * g).sum(), r)
    assert torch.allclose(returns_vjp(w, discount, continues), by_autograd)
    assert torch.autograd.gradcheck(
        lambda rewards: discounted_returns(rewards, discount, continues, next_values), (r,)
    )


def test_returns_check_shapes() -> None:
    with pytest.raises(ValueError, match=r"r_t must be 1-D \[T\]"):
        discounted_returns(torch.zeros(2, 3), torch.zeros(2), torch.zeros(2))
    with pytest.raises(ValueError, match="discount_t has 2 steps, expected 3"):
        discounted_returns(torch.zeros(3), torch.zeros(2), torch.zeros(3))
    with pytest.raises(ValueError, match=r"continues_t\[-1\] must be 0"):
        discounted_returns(torch.zeros(2), torch.zeros(2), torch.ones(2))


# -- losses ------------------------------------------------------------------------------------


def test_policy_gradient_losses_by_hand() -> None:
    log_pi, advantage = tensor([math.log(0.5), math.log(0.25)]), tensor([2.0, -1.0])
    assert losses.policy_gradient_loss(log_pi, advantage).item() == pytest.approx(
        -(2 * math.log(0.5) - math.log(0.25)) / 2
    )
    behaviour = tensor([math.log(0.25), math.log(0.5)])
    loss = losses.importance_weighted_policy_gradient_loss(log_pi, behaviour, advantage)
    assert loss.item() == pytest.approx(-(2.0 * 2 + 0.5 * -1) / 2)  # ratios 2 and 0.5


def test_clipped_surrogate_by_hand() -> None:
    """PPO's clipped surrogate: at ρ = 1 its gradient is the A2C policy term's; a sample whose
    ratio left the range on the side its advantage pushes to adds no gradient."""
    torch.manual_seed(3)
    logits = torch.randn(4, 3, requires_grad=True)
    actions, returns = torch.tensor([0, 1, 2, 1]), torch.tensor([1.0, -1.0, 0.5, 2.0])
    values = torch.zeros(4)
    coefficients = losses.LossCoefficients(0.0, 0.0)
    old = torch.log_softmax(logits, 1).gather(1, actions[:, None]).squeeze(1).detach()
    a2c = losses.a2c_loss(logits, values, actions, returns, coefficients)
    clipped = losses.a2c_loss(logits, values, actions, returns, coefficients, old, clip_range=0.2)
    (g_a2c,) = torch.autograd.grad(a2c.total, logits)
    (g_clipped,) = torch.autograd.grad(clipped.total, logits)
    assert torch.allclose(g_a2c, g_clipped)
    # Samples 0 (A > 0) and 1 (A < 0) moved past 1 + ε and 1 - ε: their gradients vanish.
    moved_old = old - torch.tensor([0.5, -0.5, 0.0, 0.0])  # ρ = e^0.5, e^-0.5, 1, 1
    moved = losses.a2c_loss(
        logits, values, actions, returns, coefficients, moved_old, clip_range=0.2
    )
    (g_moved,) = torch.autograd.grad(moved.total, logits)
    assert torch.equal(g_moved[:2], torch.zeros(2, 3))
    assert not torch.equal(g_moved[2:], torch.zeros(2, 3))
    assert moved.policy.item() == pytest.approx(-(1.2 * 1.0 + 0.8 * -1.0 + 0.5 + 2.0) / 4)
    given = losses.a2c_loss(
        logits,
        values + 5.0,
        actions,
        returns,
        coefficients,
        old,
        clip_range=0.2,
        advantages=returns,
    )
    assert given.policy.item() == pytest.approx(clipped.policy.item())  # A given: V unread


def test_importance_weighted_gradient_equals_the_policy_gradient_on_policy() -> None:
    log_pi = torch.log(tensor([0.3, 0.6, 0.8])).requires_grad_(True)
    advantage = tensor([1.0, -2.0, 0.5])
    (on_policy,) = torch.autograd.grad(losses.policy_gradient_loss(log_pi, advantage), log_pi)
    weighted = losses.importance_weighted_policy_gradient_loss(log_pi, log_pi.detach(), advantage)
    (same,) = torch.autograd.grad(weighted, log_pi)
    assert torch.allclose(on_policy, same)


# -- the inner update --------------------------------------------------------------------------


def test_adam_update_matches_torch_adam_and_its_jacobian_is_exact() -> None:
    torch.manual_seed(1)
    weight = torch.randn(3, 2, dtype=torch.float64)
    reference = weight.clone().requires_grad_(True)
    optimiser = torch.optim.Adam([reference], lr=0.01)
    state = optimizers.AdamState.zeros_like({"w": weight})
    params = {"w": weight}
    for _ in range(4):
        grad = torch.randn(3, 2, dtype=torch.float64)
        reference.grad = grad.clone()
        optimiser.step()
        params, state, _ = optimizers.adam_update(params, {"w": grad}, state, 0.01)
        assert torch.allclose(params["w"], reference.detach(), atol=1e-12)
    grad = torch.randn(3, 2, dtype=torch.float64, requires_grad=True)
    new, _, jacobian = optimizers.adam_update(params, {"w": grad}, state, 0.01)
    (derivative,) = torch.autograd.grad(new["w"].sum(), grad)  # v is held constant
    assert torch.allclose(derivative, jacobian["w"])
    assert (jacobian["w"] < 0).all()


def test_sgd_update_and_its_jacobian() -> None:
    grad = tensor([1.0, -2.0]).requires_grad_(True)
    new, jacobian = optimizers.sgd_update({"w": tensor([0.5, 0.5])}, {"w": grad}, 0.1)
    assert new["w"].tolist() == pytest.approx([0.4, 0.7])
    (derivative,) = torch.autograd.grad(new["w"].sum(), grad)
    assert torch.equal(derivative, jacobian["w"]) and jacobian["w"].tolist() == [-0.1, -0.1]


# -- the meta-gradient -------------------------------------------------------------------------


def test_meta_gradient_by_hand_on_a_two_action_bandit() -> None:
    """Logits [w0, w1] whatever the state; r^in = 2η; one practice step, one match step."""
    w0, w1, eta, baseline, lr, eps = 0.2, -0.1, 0.4, 0.3, 0.05, 1e-8
    mu, match_advantage = 0.4, 1.5  # the match action 1 was played with probability 0.4

    def log_prob(params, obs, actions, practice):  # type: ignore[no-untyped-def]
        return torch.log_softmax(params["w"].expand(len(actions), 2), 1)[
            torch.arange(len(actions)), actions
        ]

    eta_tensor = torch.tensor(eta, dtype=torch.float64, requires_grad=True)
    practice = samples.PracticeSamples(
        obs=torch.zeros(1, 1),
        actions=torch.tensor([0]),
        r_t=(2 * eta_tensor)[None],
        discount_t=tensor([0.9]),
        continues_t=tensor([0.0]),
        bootstrap_t=tensor([0.0]),
        baseline_t=tensor([baseline]),
    )
    match = samples.MatchSamples(  # returns minus a zero baseline: the advantage
        torch.zeros(1, 1),
        torch.tensor([1]),
        tensor([math.log(mu)]),
        returns=tensor([match_advantage]),
        baseline=tensor([0.0]),
    )
    # By hand: the inner gradient g, Adam's first step (v̂ = g²), the outer gradient u at θ''.
    p0 = math.exp(w0) / (math.exp(w0) + math.exp(w1))
    grad_log_pi0 = [1 - p0, -(1 - p0)]
    advantage = 2 * eta - baseline
    g = [-advantage * x for x in grad_log_pi0]
    jacobian = [-lr / (abs(x) + eps) for x in g]
    after = [w - lr * x / (abs(x) + eps) for w, x in zip((w0, w1), g, strict=True)]
    q1 = math.exp(after[1]) / (math.exp(after[0]) + math.exp(after[1]))
    u = [-(match_advantage / mu) * q1 * x for x in (-(1 - q1), 1 - q1)]
    d_g_d_eta = [-2 * x for x in grad_log_pi0]
    by_hand = sum(u[i] * jacobian[i] * d_g_d_eta[i] for i in range(2))

    before = {"w": tensor([w0, w1])}
    grads = {"w": tensor(g)}
    params_after, _, step_jacobian = optimizers.adam_update(
        before, grads, optimizers.AdamState.zeros_like(before), lr, eps=eps
    )
    assert params_after["w"].tolist() == pytest.approx(after)
    weights = rmg.reward_gradient(log_prob, before, params_after, step_jacobian, practice, match)
    (fast,) = autodiff.through_rewards(weights, practice.r_t, [eta_tensor])
    fresh = optimizers.AdamState.zeros_like(before)
    (reference,) = rmg.reference_meta_gradient(
        log_prob,
        before,
        lambda params, grads: optimizers.adam_update(params, grads, fresh, lr, eps=eps)[0],
        practice,
        match,
        [eta_tensor],
    )
    assert fast.item() == pytest.approx(by_hand, rel=1e-9)
    assert reference.item() == pytest.approx(by_hand, rel=1e-9)


def _networks(seed: int) -> tuple[FlaggedMLP, FlaggedMLP]:
    torch.manual_seed(seed)
    policy = FlaggedMLP(3, 4, (16, 16)).double()
    reward = FlaggedMLP(3, 1, (8,), squash="tanh").double()
    return policy, reward


def _log_prob(policy: FlaggedMLP):  # type: ignore[no-untyped-def]
    def log_prob(params, obs, actions, practice):  # type: ignore[no-untyped-def]
        logits = functional_call(policy, dict(params), (obs, practice))
        return torch.log_softmax(logits, 1).gather(1, actions[:, None]).squeeze(1)

    return log_prob


@pytest.mark.parametrize("inner", ["adam", "sgd"])
@pytest.mark.parametrize("on_policy", [True, False], ids=["next-match", "previous-match"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_meta_gradient_agrees_with_double_backward(seed: int, on_policy: bool, inner: str) -> None:
    """Small random networks, three practice episodes (one terminated, one cut), float64."""
    policy, reward = _networks(seed)
    log_prob = _log_prob(policy)
    generator = torch.Generator().manual_seed(seed)
    n, m = 23, 17
    obs_p = torch.rand(n, 3, generator=generator, dtype=torch.float64)
    next_p = torch.rand(n, 3, generator=generator, dtype=torch.float64)
    actions_p = torch.randint(0, 4, (n,), generator=generator)
    continues = torch.ones(n, dtype=torch.float64)
    continues[[6, 15, n - 1]] = 0  # three episodes, the last one cut
    discount = torch.full((n,), 0.95, dtype=torch.float64)
    discount[6] = 0.0  # the first episode terminated
    before = {name: p.detach() for name, p in policy.named_parameters()}
    state = optimizers.AdamState.zeros_like(before)
    for _ in range(3):  # Adam's moments as after a few earlier updates
        fake = {
            k: torch.randn(v.shape, generator=generator, dtype=torch.float64)
            for k, v in before.items()
        }
        _, state, _ = optimizers.adam_update(before, fake, state, 0.01)
    eta = list(reward.parameters())
    practice = samples.PracticeSamples(
        obs=obs_p,
        actions=actions_p,
        r_t=reward(next_p, practice=True).squeeze(1),
        discount_t=discount,
        continues_t=continues,
        bootstrap_t=torch.rand(n, generator=generator, dtype=torch.float64),
        baseline_t=torch.rand(n, generator=generator, dtype=torch.float64),
    )
    returns = discounted_returns(practice.r_t.detach(), discount, continues, practice.bootstrap_t)
    params = {k: v.clone().requires_grad_(True) for k, v in before.items()}
    inner = losses.policy_gradient_loss(
        log_prob(params, obs_p, actions_p, True), returns - practice.baseline_t
    )
    grads = dict(zip(params, torch.autograd.grad(inner, list(params.values())), strict=True))
    if inner == "adam":
        after, _, jacobian = optimizers.adam_update(before, grads, state, 0.01)

        def update(params, grads):  # type: ignore[no-untyped-def]
            return optimizers.adam_update(params, grads, state, 0.01)[0]
    else:
        after, jacobian = optimizers.sgd_update(before, grads, 0.5)

        def update(params, grads):  # type: ignore[no-untyped-def]
            return optimizers.sgd_update(params, grads, 0.5)[0]

    obs_m = torch.rand(m, 3, generator=generator, dtype=torch.float64)
    actions_m = torch.randint(0, 4, (m,), generator=generator)
    played_by = after if on_policy else before
    with torch.no_grad():
        behaviour = log_prob(played_by, obs_m, actions_m, False)
    match = samples.MatchSamples(
        obs_m,
        actions_m,
        behaviour,
        returns=torch.randn(m, generator=generator, dtype=torch.float64),
        baseline=torch.randn(m, generator=generator, dtype=torch.float64),
    )

    weights = rmg.reward_gradient(log_prob, before, after, jacobian, practice, match)
    fast = autodiff.through_rewards(weights, practice.r_t, eta)
    reference = rmg.reference_meta_gradient(log_prob, before, update, practice, match, eta)
    for f, r in zip(fast, reference, strict=True):
        assert torch.allclose(f, r, rtol=1e-7, atol=1e-12), (f - r).abs().max()
    assert max(r.abs().max().item() for r in reference) > 1e-6  # the check is not vacuous
