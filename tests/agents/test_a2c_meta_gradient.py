"""A2C's loss, its clipped RMSProp step and the meta-gradient through it: fast vs reference."""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import gymnasium
import numpy as np
import pytest
import torch
from torch.func import functional_call

from practice_bench.agents.maths import a2c_meta_gradient as amg
from practice_bench.agents.maths import autodiff, losses, optimizers, samples
from practice_bench.agents.maths.returns import discounted_returns
from practice_bench.agents.networks import ActorCritic, FlaggedNetwork

COEFFICIENTS = losses.LossCoefficients(value=0.5, entropy=0.01)
LR, ALPHA, EPS = 0.05, 0.99, 1e-5


def SETTINGS(max_grad_norm: float) -> optimizers.RMSPropSettings:
    return optimizers.RMSPropSettings(ALPHA, EPS, max_grad_norm)


def tensor(values: list[float]) -> torch.Tensor:
    return torch.tensor(values, dtype=torch.float64)


def test_a2c_loss_by_hand() -> None:
    logits = torch.log(tensor([[0.25, 0.75], [0.5, 0.5]]))
    values, returns, actions = tensor([1.0, -1.0]), tensor([2.0, 0.0]), torch.tensor([1, 0])
    loss = losses.a2c_loss(logits, values, actions, returns, COEFFICIENTS)
    policy = -((2 - 1) * math.log(0.75) + (0 + 1) * math.log(0.5)) / 2
    value = ((1 - 2) ** 2 + (-1 - 0) ** 2) / 2
    entropy = (-(0.25 * math.log(0.25) + 0.75 * math.log(0.75)) + math.log(2)) / 2
    assert loss.policy.item() == pytest.approx(policy)
    assert loss.value.item() == pytest.approx(value)
    assert loss.entropy.item() == pytest.approx(entropy)
    assert loss.total.item() == pytest.approx(policy + 0.5 * value - 0.01 * entropy)
    behaviour = torch.log(tensor([0.5, 0.25]))  # ratios 0.75/0.5 and 0.5/0.25
    weighted = losses.a2c_loss(logits, values, actions, returns, COEFFICIENTS, behaviour)
    assert weighted.policy.item() == pytest.approx(-(1.5 * 1 + 2.0 * 1) / 2)


def test_rmsprop_is_tensorflows_and_the_clip_is_tf_clip_by_global_norm() -> None:
    """v starts at ones, ε sits inside the square root; clipping scales by m / max(‖g‖, m)."""
    params = {"w": tensor([1.0, 2.0])}
    grads = {"w": tensor([3.0, 4.0])}  # norm 5
    step, state = optimizers.clipped_rmsprop_step(
        params,
        grads,
        optimizers.RMSPropState.initial(params),
        0.1,
        optimizers.RMSPropSettings(0.9, 1e-5, 1.0),
    )
    clipped = [0.6, 0.8]
    v = [0.9 + 0.1 * c**2 for c in clipped]
    expected = [
        p - 0.1 * c / math.sqrt(s + 1e-5) for p, c, s in zip([1, 2], clipped, v, strict=True)
    ]
    assert step.params_after["w"].tolist() == pytest.approx(expected)
    assert state.square_average["w"].tolist() == pytest.approx(v)
    assert step.clip_scale == pytest.approx(0.2) and step.grad_norm == pytest.approx(5.0)
    assert params["w"].tolist() == [1.0, 2.0] and step.params_before["w"].tolist() == [1.0, 2.0]
    unclipped, _ = optimizers.clipped_rmsprop_step(
        params, grads, state, 0.1, optimizers.RMSPropSettings(0.9, 1e-5, 10.0)
    )
    assert unclipped.clip_scale == 1.0
    g = tensor([3.0, 4.0]).requires_grad_(True)
    new, _, jacobian = optimizers.rmsprop_update(
        params, {"w": g}, state, 0.1, optimizers.RMSPropSettings(0.9, 1e-5)
    )
    (derivative,) = torch.autograd.grad(new["w"].sum(), g)  # v is held constant
    assert torch.allclose(derivative, jacobian["w"]) and (jacobian["w"] < 0).all()


GRID = gymnasium.spaces.Box(0.0, 1.0, (3, 5, 6), np.float32)
SPACES = {
    "features": gymnasium.spaces.Box(-1.0, 1.0, (5,), np.float32),
    "pixels": gymnasium.spaces.Box(0, 255, (2, 36, 36), np.uint8),
    "grid conv": GRID,
    "centred grid": GRID,
    "centred grid conv": GRID,
    "windowed grid": GRID,
    "grid overview": GRID,
    "features, practice value head": gymnasium.spaces.Box(-1.0, 1.0, (5,), np.float32),
}
# Each kind's trunk options (grid_conv, grid_centre, grid_window): the MLP, the paper's conv trunk
# (pixels), and the shapes of the grid trunk.
TRUNKS = {
    "features": ((), None, None),
    "pixels": ((), None, None),
    "grid conv": ((4, 3), None, None),
    "centred grid": ((), 1, None),
    "centred grid conv": ((4,), 1, None),
    "windowed grid": ((3,), 1, (2, 3)),
    "grid overview": ((), 1, (1, 2)),
    "features, practice value head": ((), None, None),
}
# Kinds whose grid trunk adds the centred grid's block averages (A2C's grid_overview).
OVERVIEWS = {"grid overview": (2, 3)}
KINDS = list(SPACES)
# Kinds whose actor-critic has a value head of its own for practice (A2C's practice_value_head).
PRACTICE_VALUE_HEAD = {"features, practice value head"}


def _actor_critic(kind: str, hidden: tuple[int, ...]) -> ActorCritic:
    return ActorCritic(
        SPACES[kind],
        4,
        hidden,
        *TRUNKS[kind],
        practice_value_head=kind in PRACTICE_VALUE_HEAD,
        grid_overview=OVERVIEWS.get(kind),
    )


def _observations(kind: str, count: int, generator: torch.Generator) -> torch.Tensor:
    if kind == "pixels":
        return torch.randint(0, 256, (count, 2, 36, 36), generator=generator, dtype=torch.uint8)
    if SPACES[kind] is GRID:  # random values, so the centred channel's hottest cell is unique
        return torch.rand(count, *GRID.shape, generator=generator, dtype=torch.float64)
    return torch.rand(count, 5, generator=generator, dtype=torch.float64) * 2 - 1


def _problem(  # type: ignore[no-untyped-def]
    kind: str, seed: int, max_grad_norm: float, gae_lambda: float = 1.0
):
    """Random networks (float64), a practice window of 3 pieces (one terminated, two cut), a
    practice step from an RMSProp state of earlier updates, and replayed match samples; with
    gae_lambda < 1 the practice step learns from λ-returns (continuations λ inside a piece)."""
    torch.manual_seed(seed)
    space = SPACES[kind]
    network = _actor_critic(kind, (16, 16)).double()
    reward = FlaggedNetwork(
        space, 1, (8,), "tanh", *TRUNKS[kind], grid_overview=OVERVIEWS.get(kind)
    ).double()

    def forward(params, obs, practice):  # type: ignore[no-untyped-def]
        """The reference's forward: the module itself, its parameters swapped by functional_call."""
        return functional_call(network, dict(params), (obs, practice))

    generator = torch.Generator().manual_seed(seed)
    n, m = 13, 29
    obs, next_obs = _observations(kind, n, generator), _observations(kind, n, generator)
    actions = torch.randint(0, 4, (n,), generator=generator)
    continues = torch.full((n,), gae_lambda, dtype=torch.float64)
    continues[[4, 9, n - 1]] = 0
    discount = torch.full((n,), 0.99, dtype=torch.float64)
    discount[4] = 0.0  # the first piece terminated
    bootstrap = torch.randn(n, generator=generator, dtype=torch.float64)
    r_t = reward(next_obs, practice=True).squeeze(1)
    practice = samples.PracticeSamples(obs, actions, r_t, discount, continues, bootstrap)
    params = {name: p.detach() for name, p in network.named_parameters()}
    state = optimizers.RMSPropState(
        {
            name: torch.rand(p.shape, generator=generator, dtype=torch.float64) * 1e-3
            for name, p in params.items()
        }
    )
    # The learner's own practice step, as A2C.practice_update takes it.
    returns = discounted_returns(r_t.detach(), discount, continues, bootstrap)
    leaves = {name: p.clone().requires_grad_(True) for name, p in params.items()}
    logits, values = forward(leaves, obs, True)
    loss = losses.a2c_loss(logits, values, actions, returns, COEFFICIENTS)
    grads = dict(
        zip(leaves, autodiff.grad_or_zeros(loss.total, list(leaves.values())), strict=True)
    )
    step, _ = optimizers.clipped_rmsprop_step(params, grads, state, LR, SETTINGS(max_grad_norm))
    match_obs = _observations(kind, m, generator)
    match_actions = torch.randint(0, 4, (m,), generator=generator)
    behaviour = torch.log(torch.rand(m, generator=generator, dtype=torch.float64) * 0.5 + 0.2)
    match = samples.MatchSamples(
        match_obs,
        match_actions,
        behaviour,
        torch.randn(m, generator=generator, dtype=torch.float64),
    )
    # The fast form runs on the network's own pure function and JVP (what A2C gives it).
    fast = SimpleNamespace(
        forward=network.functional,
        jvp=network.functional_jvp,
        reward=reward,
        next_obs=next_obs,
    )
    return forward, fast, params, state, step, practice, match, list(reward.parameters())


def relative_error(fast, reference) -> float:  # type: ignore[no-untyped-def]
    """The largest difference over the parameters, relative to the reference's largest entry."""
    scale = max(r.abs().max().item() for r in reference)
    return max((f - r).abs().max().item() for f, r in zip(fast, reference, strict=True)) / scale


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("clipped", [True, False], ids=["clipped", "unclipped"])
@pytest.mark.parametrize("seed", [0, 1])
def test_fast_meta_gradient_agrees_with_double_backward(
    kind: str, clipped: bool, seed: int
) -> None:
    forward, fast, params, state, step, practice, match, eta = _problem(
        kind, seed, 1e-3 if clipped else 1e6
    )
    assert (step.grad_norm > step.max_grad_norm) == clipped
    reference = amg.reference_a2c_meta_gradient(
        forward, params, state, LR, SETTINGS(step.max_grad_norm), practice, match, COEFFICIENTS,
        eta,
    )  # fmt: skip
    assert max(r.abs().max().item() for r in reference) > 1e-8  # the check is not vacuous
    for jvp in (fast.jvp, None):  # the network's JVP, and torch's forward-mode AD
        grads, loss = amg.a2c_meta_gradient(
            fast.forward, step, practice, match, COEFFICIENTS, eta, jvp
        )
        assert relative_error(grads, reference) < 1e-5
        assert torch.isfinite(loss.total)


@pytest.mark.parametrize("clipped", [True, False], ids=["clipped", "unclipped"])
def test_the_meta_gradient_through_a_lambda_return_practice_step_is_exact(clipped: bool) -> None:
    """gae_lambda's practice step (continuations λ, V(s_{t+1}) read at every step) differentiates
    as exactly as the n-step one, and λ changes the gradient."""
    gradients = {}
    for gae_lambda in (1.0, 0.8):
        forward, fast, params, state, step, practice, match, eta = _problem(
            "features", 0, 1e-3 if clipped else 1e6, gae_lambda
        )
        reference = amg.reference_a2c_meta_gradient(
            forward, params, state, LR, SETTINGS(step.max_grad_norm), practice, match,
            COEFFICIENTS, eta,
        )  # fmt: skip
        grads, _ = amg.a2c_meta_gradient(
            fast.forward, step, practice, match, COEFFICIENTS, eta, fast.jvp
        )
        assert relative_error(grads, reference) < 1e-5
        gradients[gae_lambda] = torch.cat([g.flatten() for g in grads])
    assert not torch.allclose(gradients[1.0], gradients[0.8])


@pytest.mark.parametrize("kind", KINDS)
def test_the_networks_jvp_is_forward_mode_ad(kind: str) -> None:
    _, fast, params, _, _, practice, _, _ = _problem(kind, 3, 1.0)
    generator = torch.Generator().manual_seed(3)
    tangents = {
        name: torch.randn(p.shape, generator=generator, dtype=torch.float64)
        for name, p in params.items()
    }
    for flag in (True, False):
        mine = fast.jvp(params, tangents, practice.obs, flag)
        torchs = amg.forward_mode_jvp(fast.forward)(params, tangents, practice.obs, flag)
        for a, b in zip(mine, torchs, strict=True):
            assert torch.allclose(a, b, rtol=1e-10, atol=1e-12)


def test_holding_the_clip_factor_constant_would_be_caught() -> None:
    """With the clip factor held constant the gradient differs: the check above is sensitive to
    the clip's derivative (the rank-one term), which the fast form includes."""
    forward, fast, params, state, step, practice, match, eta = _problem("features", 0, 1e-3)
    reference = amg.reference_a2c_meta_gradient(
        forward, params, state, LR, SETTINGS(step.max_grad_norm), practice, match, COEFFICIENTS,
        eta,
    )  # fmt: skip
    scale = step.clip_scale
    constant_clip = dataclasses.replace(
        step,
        max_grad_norm=math.inf,
        step_jacobian={k: scale * d for k, d in step.step_jacobian.items()},
    )
    held, _ = amg.a2c_meta_gradient(
        fast.forward, constant_clip, practice, match, COEFFICIENTS, eta, fast.jvp
    )
    assert relative_error(held, reference) > 1e-3


HAND_DIFFERENTIATED = [  # (kind, hidden sizes, dtype): the shapes the hand-written code meets
    ("features", (16, 8), torch.float64),
    ("features", (8,), torch.float64),
    ("features", (5, 6, 7), torch.float64),
    ("features", (16, 8), torch.float32),
    ("pixels", (16, 8), torch.float64),
    ("grid conv", (16, 8), torch.float64),
    ("centred grid", (8,), torch.float64),
    ("centred grid conv", (5, 6), torch.float64),
    ("centred grid conv", (16,), torch.float32),
    ("windowed grid", (6, 5), torch.float64),
    ("features, practice value head", (16, 8), torch.float64),
]


@pytest.mark.parametrize(("kind", "hidden", "dtype"), HAND_DIFFERENTIATED)
@pytest.mark.parametrize("squash", ["tanh", None])
@pytest.mark.parametrize("flag", [True, False], ids=["practice", "match"])
def test_the_reward_networks_vjp_is_autograds(
    kind: str, hidden: tuple[int, ...], dtype: torch.dtype, squash: str | None, flag: bool
) -> None:
    """FlaggedNetwork.vjp (reverse mode by hand, from a saved pass) against torch.autograd."""
    torch.manual_seed(5)
    network = FlaggedNetwork(
        SPACES[kind], 3, hidden, squash, *TRUNKS[kind], grid_overview=OVERVIEWS.get(kind)
    ).to(dtype)
    generator = torch.Generator().manual_seed(5)
    obs = _observations(kind, 11, generator)
    if kind != "pixels":
        obs = obs.to(dtype)
    d_out = torch.randn(11, 3, generator=generator, dtype=torch.float64).to(dtype)
    params = dict(network.named_parameters())
    out, saved = network.functional_saving(params, obs, flag)
    expected = torch.autograd.grad((out * d_out).sum(), list(params.values()))
    with torch.no_grad():
        out_again, saved = network.functional_saving(params, obs, flag)
        mine = network.vjp(params, saved, d_out)
    assert torch.equal(out_again, out.detach())
    assert list(mine) == list(params)
    rtol, atol = (1e-10, 1e-13) if dtype == torch.float64 else (1e-5, 1e-6)
    for name, theirs in zip(params, expected, strict=True):
        assert torch.allclose(mine[name], theirs, rtol=rtol, atol=atol), name
    # The embedding row of the other flag gets no gradient; the one used does.
    row = 1 if flag else 0
    assert (mine["body.embedding"][1 - row] == 0).all() and mine["body.embedding"][
        row
    ].abs().sum() > 0
    with pytest.raises(ValueError, match=r"d_out must be \[11, 3\]"):
        network.vjp(params, saved, d_out[:, :1])


@pytest.mark.parametrize(("kind", "hidden", "dtype"), HAND_DIFFERENTIATED)
@pytest.mark.parametrize("flag", [True, False], ids=["practice", "match"])
def test_the_actor_critics_tangent_is_torch_func_jvp(
    kind: str, hidden: tuple[int, ...], dtype: torch.dtype, flag: bool
) -> None:
    """ActorCritic.tangent (forward mode by hand, from a saved pass) against torch.func.jvp."""
    torch.manual_seed(6)
    network = _actor_critic(kind, hidden).to(dtype)
    generator = torch.Generator().manual_seed(6)
    obs = _observations(kind, 9, generator)
    if kind != "pixels":
        obs = obs.to(dtype)
    params = {name: p.detach() for name, p in network.named_parameters()}
    tangents = {
        name: torch.randn(p.shape, generator=generator, dtype=torch.float64).to(dtype)
        for name, p in params.items()
    }
    names = list(params)

    def outputs(*values: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return network.functional(dict(zip(names, values, strict=True)), obs, flag)

    _, (d_logits, d_values) = torch.func.jvp(
        outputs, tuple(params.values()), tuple(tangents.values())
    )
    _, _, saved = network.functional_saving(params, obs, flag)
    mine = network.tangent(params, tangents, saved.detached())
    rtol, atol = (1e-10, 1e-12) if dtype == torch.float64 else (1e-5, 1e-5)
    assert torch.allclose(mine[0], d_logits, rtol=rtol, atol=atol)
    assert torch.allclose(mine[1], d_values, rtol=rtol, atol=atol)


@pytest.mark.parametrize("kind", KINDS)
def test_the_jvp_reuses_the_practice_updates_forward_pass(kind: str) -> None:
    """A JVP from a saved pass (what A2C's practice update keeps) equals one that makes its own,
    and a pass of other observations or the other flag is refused."""
    _, fast, params, _, _, practice, _, _ = _problem(kind, 4, 1.0)
    network_jvp = fast.jvp
    network = network_jvp.__self__
    generator = torch.Generator().manual_seed(4)
    tangents = {
        name: torch.randn(p.shape, generator=generator, dtype=torch.float64)
        for name, p in params.items()
    }
    _, _, saved = network.functional_saving(params, practice.obs, True)
    reused = network_jvp(params, tangents, practice.obs, True, saved.detached())
    remade = network_jvp(params, tangents, practice.obs, True)
    for a, b in zip(reused, remade, strict=True):
        assert torch.equal(a, b)
    with pytest.raises(ValueError, match="other observations or another flag"):
        network_jvp(params, tangents, practice.obs, False, saved.detached())
    with pytest.raises(ValueError, match="other observations or another flag"):
        network_jvp(params, tangents, practice.obs[:3], True, saved.detached())


def test_the_flat_buffer_fills_views_shaped_like_the_parameters() -> None:
    params = {"w": torch.zeros(2, 3), "b": torch.zeros(3)}
    buffer = autodiff.FlatBuffer(params)
    flat = buffer.fill({"w": torch.arange(6.0).view(2, 3), "b": torch.tensor([6.0, 7.0, 8.0])})
    assert flat.tolist() == [float(i) for i in range(9)]
    flat.mul_(2)  # the views see the flat vector's ops
    assert buffer.views["w"].tolist() == [[0, 2, 4], [6, 8, 10]]
    assert buffer.views["b"].tolist() == [12, 14, 16]
    assert buffer.fits(params)
    assert not buffer.fits({name: p.double() for name, p in params.items()})
    assert not buffer.fits({"w": torch.zeros(3, 2), "b": torch.zeros(3)})
    assert not buffer.fits({"b": torch.zeros(3), "w": torch.zeros(2, 3)})  # another order


@pytest.mark.parametrize("kind", KINDS)
def test_reward_gradient_carried_through_the_rewards_is_the_meta_gradient(kind: str) -> None:
    """∂L^ex/∂r_t (what a method that differentiates its own rewards gets) times ∇_η r_t is the
    double-backward reference; so is the meta-gradient method's own path (vjp by hand)."""
    forward, fast, params, state, step, practice, match, eta = _problem(kind, 2, 1e-3)
    reference = amg.reference_a2c_meta_gradient(
        forward, params, state, LR, SETTINGS(step.max_grad_norm), practice, match, COEFFICIENTS,
        eta,
    )  # fmt: skip
    weights, _ = amg.a2c_reward_gradient(
        fast.forward, step, practice, match, COEFFICIENTS, fast.jvp
    )
    assert weights.shape == practice.r_t.shape
    carried = torch.autograd.grad(practice.r_t, eta, grad_outputs=weights, retain_graph=True)
    assert relative_error(carried, reference) < 1e-5
    reward = fast.reward
    named = dict(reward.named_parameters())
    with torch.no_grad():
        _, saved = reward.functional_saving(named, fast.next_obs, True)
        by_hand = reward.vjp(named, saved, weights[:, None])
    assert relative_error(list(by_hand.values()), reference) < 1e-5


def test_the_perf_benchmark_times_an_exact_eta_gradient() -> None:
    """practice-bench perf's η-gradient (the method's path) is the reference's, on its problem."""
    from practice_bench.perf import agents as perf_agents

    problem = perf_agents._problem("features", torch.float64, replay=50)
    fast = perf_agents._fast(problem)
    assert relative_error(fast, perf_agents._reference(problem)) < 1e-10
    perf_agents._floor(problem)  # the anchor runs on the same problem


def test_gradients_through_rewards_without_a_graph_are_refused_not_zero() -> None:
    forward, fast, params, state, step, practice, match, eta = _problem("features", 0, 1.0)
    plain = dataclasses.replace(practice, r_t=practice.r_t.detach())
    with pytest.raises(ValueError, match="do not depend on any parameters"):
        amg.reference_a2c_meta_gradient(
            forward,
            params,
            state,
            LR,
            SETTINGS(1.0),
            plain,
            match,
            COEFFICIENTS,
            eta,
        )
    with pytest.raises(ValueError, match="do not depend on any parameters"):
        amg.a2c_meta_gradient(fast.forward, step, plain, match, COEFFICIENTS, eta, fast.jvp)
    weights, _ = amg.a2c_reward_gradient(fast.forward, step, plain, match, COEFFICIENTS)
    assert weights.shape == plain.r_t.shape and weights.abs().sum() > 0  # W needs no graph


def test_a_step_refuses_a_buffer_laid_out_otherwise() -> None:
    """The step's flat gradient and Jacobian follow its parameters' order; so must the buffer."""
    _, _, params, _, step, _, _, _ = _problem("features", 1, 1e-3)
    reversed_order = dict(reversed(list(params.items())))
    with pytest.raises(ValueError, match="tangent buffer does not fit these parameters"):
        dataclasses.replace(step, buffer=autodiff.FlatBuffer(reversed_order))


def test_a_shared_tangent_buffer_is_used_and_gives_the_same_gradient() -> None:
    """A learner hands every step one buffer: the η-gradient builds its tangent there, and the
    result is that of a step with a buffer of its own."""
    _, fast, params, _, step, practice, match, eta = _problem("features", 1, 1e-3)
    shared = autodiff.FlatBuffer(params)
    with_shared = dataclasses.replace(step, buffer=shared)
    assert with_shared.tangent_buffer is shared and step.tangent_buffer is not shared
    before = shared.flat.clone()
    mine, _ = amg.a2c_meta_gradient(fast.forward, with_shared, practice, match, COEFFICIENTS, eta)
    assert not torch.equal(shared.flat, before)  # the tangent was built in it
    own, _ = amg.a2c_meta_gradient(fast.forward, step, practice, match, COEFFICIENTS, eta)
    for a, b in zip(mine, own, strict=True):
        assert torch.equal(a, b)


OUTERS = [
    amg.Outer(objective, second_moment, max_ratio)
    for objective in ("full", "policy")
    for second_moment in ("held", "differentiated")
    for max_ratio in (None, 1.0)
]


@pytest.mark.parametrize("how", OUTERS, ids=lambda how: f"{how.objective}-{how.second_moment}-"
                         f"{how.max_ratio}")  # fmt: skip
@pytest.mark.parametrize("kind", ["features", "pixels"])
@pytest.mark.parametrize("clipped", [True, False], ids=["clipped", "unclipped"])
def test_every_outer_option_is_exact_against_double_backward(
    how: amg.Outer, kind: str, clipped: bool
) -> None:
    forward, fast, params, state, step, practice, match, eta = _problem(
        kind, 7, 1e-3 if clipped else 1e6
    )
    settings = SETTINGS(step.max_grad_norm)
    reference = amg.reference_a2c_meta_gradient(
        forward, params, state, LR, settings, practice, match, COEFFICIENTS, eta, how
    )
    assert max(r.abs().max().item() for r in reference) > 1e-8
    grads, _ = amg.a2c_meta_gradient(
        fast.forward, step, practice, match, COEFFICIENTS, eta, fast.jvp, how
    )
    assert relative_error(grads, reference) < 1e-5
    if how != amg.PAPER:  # each option changes the gradient: none of them is a silent no-op
        paper = amg.reference_a2c_meta_gradient(
            forward, params, state, LR, settings, practice, match, COEFFICIENTS, eta
        )
        assert relative_error(grads, paper) > 1e-9  # float64 rounding is about 1e-15


def test_truncation_matters_only_where_ratios_exceed_it() -> None:
    """With ρ̄ above every ratio at θ'' truncation changes nothing; the problem's ratios reach
    beyond 1 (so the parametrised test above truncates some)."""
    _, fast, _, _, step, practice, match, eta = _problem("features", 7, 1e-3)
    logits, _ = fast.forward(step.params_after, match.obs, False)
    log_pi = torch.log_softmax(logits, 1).gather(1, match.actions[:, None]).squeeze(1)
    ratios = torch.exp(log_pi - match.behaviour_log_probs)
    assert ratios.max() > 1.0 and ratios.min() < 1.0
    loose = amg.Outer(max_ratio=float(ratios.max()) * 2)
    a, _ = amg.a2c_meta_gradient(
        fast.forward, step, practice, match, COEFFICIENTS, eta, None, loose
    )
    b, _ = amg.a2c_meta_gradient(fast.forward, step, practice, match, COEFFICIENTS, eta)
    for x, y in zip(a, b, strict=True):
        assert torch.equal(x, y)


def test_outer_options_refuse_unknown_values() -> None:
    with pytest.raises(ValueError, match="objective='value': choose 'full' or 'policy'"):
        amg.Outer(objective="value")
    with pytest.raises(ValueError, match="second_moment='frozen'"):
        amg.Outer(second_moment="frozen")
    with pytest.raises(ValueError, match=r"max_ratio=0.0: must be > 0"):
        amg.Outer(max_ratio=0.0)


def _extrinsic_loss_after_practice(eta_values, fast, params, state, practice, match, how, baseline):  # type: ignore[no-untyped-def]
    """L^ex(θ''(η)) computed from scratch, with no derivative anywhere: the practice rewards of
    the reward network at ``eta_values``, their returns, the practice loss's gradient, the
    clipped RMSProp step, the (truncated) extrinsic loss at θ''. The policy term's advantage
    uses ``baseline``, V at the unperturbed θ'': the loss stops the gradient there, so its
    derivative is the loss with that baseline a constant."""
    reward = fast.reward
    with torch.no_grad():
        r_t = functional_call(reward, eta_values, (fast.next_obs, True)).squeeze(1)
    returns = discounted_returns(
        r_t, practice.discount_t, practice.continues_t, practice.bootstrap_t
    )
    leaves = {name: p.clone().requires_grad_(True) for name, p in params.items()}
    logits, values = fast.forward(leaves, practice.obs, True)
    loss = losses.a2c_loss(logits, values, practice.actions, returns, COEFFICIENTS)
    grads = dict(zip(leaves, torch.autograd.grad(loss.total, list(leaves.values())), strict=True))
    step, _ = optimizers.clipped_rmsprop_step(params, grads, state, LR, SETTINGS(1e-3))
    with torch.no_grad():
        logits, values = fast.forward(step.params_after, match.obs, False)
        log_probs = torch.log_softmax(logits, 1)
        log_pi = log_probs.gather(1, match.actions[:, None]).squeeze(1)
        ratio = torch.exp(log_pi - match.behaviour_log_probs)
        if how.max_ratio is not None:
            ratio = torch.clamp(ratio, max=how.max_ratio)
        policy = -(ratio * (match.returns - baseline)).mean()
        value = ((values - match.returns) ** 2).mean()
        entropy = -(log_probs.exp() * log_probs).sum(1).mean()
        c = how.coefficients(COEFFICIENTS)
        return (policy + c.value * value - c.entropy * entropy).item()


@pytest.mark.parametrize("objective", ["full", "policy"])
@pytest.mark.parametrize("max_ratio", [None, 1.0])
def test_the_meta_gradient_is_the_finite_difference_of_the_extrinsic_loss(
    objective: str, max_ratio: float | None
) -> None:
    """The independent check: central differences of L^ex(θ''(η)) along random directions in η
    (everything recomputed from scratch, the second moment moving with η as it really does)
    agree with the fast η-gradient with the second moment differentiated."""
    _, fast, params, state, step, practice, match, eta = _problem("features", 8, 1e-3)
    assert step.grad_norm > step.max_grad_norm  # the clip's derivative is in play
    how = amg.Outer(objective=objective, second_moment="differentiated", max_ratio=max_ratio)
    grads, _ = amg.a2c_meta_gradient(fast.forward, step, practice, match, COEFFICIENTS, eta,
                                     fast.jvp, how)  # fmt: skip
    named = {name: p.detach() for name, p in fast.reward.named_parameters()}
    with torch.no_grad():
        _, baseline = fast.forward(step.params_after, match.obs, False)
    generator = torch.Generator().manual_seed(8)
    h = 1e-6
    for _ in range(3):
        direction = {
            name: torch.randn(p.shape, generator=generator, dtype=torch.float64)
            for name, p in named.items()
        }
        plus = {name: p + h * direction[name] for name, p in named.items()}
        minus = {name: p - h * direction[name] for name, p in named.items()}
        args = (fast, params, state, practice, match, how, baseline)
        numeric = (
            _extrinsic_loss_after_practice(plus, *args)
            - _extrinsic_loss_after_practice(minus, *args)
        ) / (2 * h)
        analytic = sum(
            float((g * direction[name]).sum()) for g, name in zip(grads, named, strict=True)
        )
        assert analytic == pytest.approx(numeric, rel=1e-5, abs=1e-10)
        assert abs(numeric) > 1e-7
