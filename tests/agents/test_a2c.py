"""A2C: env copies under per-copy budgets, frame stacks, windows, every setting, its errors."""

from __future__ import annotations

import dataclasses
from typing import Any

import gymnasium
import numpy as np
import pytest
import torch

from practice_bench.agents import NonFiniteLossError
from practice_bench.agents.a2c import A2C, A2CConfig, a2c_from_env
from practice_bench.agents.env_copies import EnvCopies
from practice_bench.agents.maths import optimizers
from practice_bench.agents.maths.losses import standardised
from practice_bench.agents.methods import PracticeMethod
from practice_bench.agents.methods.registry import get_method, make_options
from practice_bench.agents.networks import ActorCritic, GridActing, GridTrunk, NumpyActorCritic
from practice_bench.agents.networks.trunks import centre_grid, overview_inputs
from practice_bench.agents.rollout import Rollout
from practice_bench.schedule import Budget

PONG = {"variant": "match", "obs_type": "features", "points_to_win": 1}
PACMAN_DIRECTIONS = {"variant": "match", "obs_type": "directions"}


class Recorder(PracticeMethod):
    """Sees what the learner hands methods, and rewards practice with a constant 0.5."""

    name = "recorder_test"

    def __init__(self, learner, options=None) -> None:  # type: ignore[no-untyped-def]
        super().__init__(learner, options)
        self.matches: list[tuple[Rollout, torch.Tensor]] = []
        self.practised: list[Rollout] = []

    def practice_reward(self, practice: Rollout) -> torch.Tensor:
        return torch.full((practice.steps,), 0.5)

    def learn_from_practice(self, practice, update) -> None:  # type: ignore[no-untyped-def]
        self.practised.append(practice)

    def learn_from_match(self, match: Rollout) -> None:
        learner = self.learner
        self.matches.append((match, learner.network.policy_head.weight.detach().clone()))


def learner_and_env(game: str = "pong", kwargs=None, **config):  # type: ignore[no-untyped-def]
    config = A2CConfig(**{"num_envs": 3, **config})
    env = EnvCopies(
        game,
        PONG if kwargs is None else kwargs,
        config.num_envs,
        config.frame_stack,
        config.grid_stack,
    )
    torch.manual_seed(0)
    return a2c_from_env(env, config), env


def test_frames_are_stacked_oldest_first_from_zeros_and_the_final_stack_is_kept() -> None:
    env = EnvCopies("pong", {"variant": "match", "obs_type": "pixels", "points_to_win": 1}, 2, 3)
    assert env.observation_space.shape == (3, 84, 84)
    first = env.start(2, seed=5)
    assert (first[:, :2] == 0).all() and first[:, 2].any()
    frames = [first[0, 2].copy()]
    ended = False
    for _ in range(400):
        obs, _, terminated, truncated, final = env.step(np.array([0]), np.array([2]))
        if terminated[0] or truncated[0]:
            ended = True
            assert np.array_equal(final[0, :2], np.stack(frames[-2:]))  # the two frames before
            assert (obs[0, :2] == 0).all()  # the next episode starts from zeros
            break
        frames.append(obs[0, 2].copy())
        assert np.array_equal(obs[0, 0], frames[-3] if len(frames) >= 3 else 0 * frames[0])
    assert ended
    stepped_once = env._obs[1].copy()  # copy 1 was never stepped
    assert np.array_equal(stepped_once, first[1])
    again = EnvCopies("pong", {"variant": "match", "obs_type": "pixels"}, 2, 3).start(2, seed=5)
    assert np.array_equal(again, first)  # copy i is seeded seed + i
    with pytest.raises(ValueError, match="copies=0 is not allowed"):
        EnvCopies("pong", PONG, 0)


def test_features_are_not_stacked() -> None:
    env = EnvCopies("pong", PONG, 2, frame_stack=4)
    assert env.observation_space.shape == (6,) and env.start(2).shape == (2, 6)


def test_feature_grids_are_stacked_newest_first_from_copies_of_the_first() -> None:
    """grid_stack=2: channels 0..C-1 are the present grid, C..2C-1 the one before; a fresh
    episode repeats its first grid, so nothing seems to move; a grid of 1 is the game's."""
    kwargs = {"variant": "match", "obs_type": "features", "layout": "small"}
    single, stacked = EnvCopies("pacman", kwargs, 1), EnvCopies("pacman", kwargs, 1, grid_stack=2)
    depth = single.observation_space.shape[0]
    assert stacked.observation_space.shape == (2 * depth, *single.observation_space.shape[1:])
    first = stacked.start(1, seed=3)
    assert np.array_equal(first[0, :depth], single.start(1, seed=3)[0])
    assert np.array_equal(first[0, depth:], first[0, :depth])
    previous = first[0, :depth]
    for _ in range(40):
        obs, _, terminated, truncated, final = stacked.step(np.array([0]), np.array([1]))
        grid, _, *_ = single.step(np.array([0]), np.array([1]))
        assert np.array_equal(obs[0, :depth], grid[0])  # the newest grid comes first
        if terminated[0] or truncated[0]:
            assert np.array_equal(final[0, depth:], previous)
            assert np.array_equal(obs[0, depth:], obs[0, :depth])  # a new episode starts still
        else:
            assert np.array_equal(obs[0, depth:], previous)
        previous = obs[0, :depth].copy()
    assert stacked.observation_space.contains(obs[0])
    with pytest.raises(ValueError, match=r"grid_stack=2 stacks feature grids .* use grid_stack=1"):
        EnvCopies("pong", PONG, 1, grid_stack=2)
    with pytest.raises(ValueError, match="grid_stack=0 is not allowed"):
        EnvCopies("pacman", kwargs, 1, grid_stack=0)


def test_each_copy_plays_its_own_budget_and_windows_are_copy_by_copy() -> None:
    practice = {"variant": "practice", "obs_type": "features", "max_cycles": 7}
    learner, env = learner_and_env(kwargs=practice)
    method = Recorder(learner)
    rng = np.random.default_rng(0)
    played = learner.play(env, Budget(12, "steps"), True, method, rng, seed=0)
    assert played.episode_lengths == ((7, 5),) * 3  # each copy: a whole episode, then 5 steps
    windows = method.practised
    assert [w.steps for w in windows] == [15, 15, 6]  # 5-step windows of 3 copies, then 2 steps
    assert [w.episode_lengths for w in windows] == [(5,) * 3, (2, 3) * 3, (2,) * 3]
    assert not any(w.terminals.any() for w in windows)  # truncated and cut: all bootstrapped
    # Within a piece next_obs is the following step's obs (the copies' steps are consecutive).
    w = windows[0]
    inside = ~w.episode_ends
    assert torch.equal(w.next_obs[:-1][inside[:-1]], w.obs[1:][inside[:-1]])
    assert len(played.practice_rewards) == 3 and (played.practice_rewards[0] == 0.5).all()
    # Two copies of three, two episodes each: the third copy is not stepped.
    played = learner.play(env, Budget(2, "episodes"), True, method, rng, copies=2)
    assert played.episode_lengths == ((7, 7), (7, 7))
    assert [w.steps for w in method.practised[3:]] == [10, 10, 8]  # 14 steps: 5, 5, 4 a copy
    with pytest.raises(ValueError, match="copies=4: this learner has 3 env copies"):
        learner.play(env, Budget(1, "steps"), True, method, rng, copies=4)


def test_a_match_is_one_episode_per_copy_and_the_method_sees_returns_before_the_update() -> None:
    learner, env = learner_and_env()
    method = Recorder(learner)
    initial = learner.network.policy_head.weight.detach().clone()
    played = learner.play(env, Budget(1, "episodes"), False, method, np.random.default_rng(1))
    assert [len(r) for r in played.episode_returns] == [1, 1, 1]
    assert all(r[0] in (-2.0, -1.0, 0.0, 1.0, 2.0) for r in played.episode_returns)
    assert sum(sum(n) for n in played.episode_lengths) == sum(w.steps for w, _ in method.matches)
    last_window, _ = method.matches[-1]
    assert last_window.returns is not None and last_window.returns.shape == (last_window.steps,)
    # The method sees a window before the learner's update on it: the first, with θ untouched.
    assert torch.equal(method.matches[0][1], initial)
    assert not torch.equal(method.matches[1][1], initial)
    # Every copy's match ended by termination (2 points) in its last window.
    ends = sum(int(w.terminals.sum()) for w, _ in method.matches)
    assert ends == 3


def parameters_after(game: str = "pong", kwargs=None, **config) -> torch.Tensor:  # type: ignore[no-untyped-def]
    """θ after a match and a practice period: the learner's whole state, to compare settings."""
    learner, env = learner_and_env(game, kwargs, **config)
    method = Recorder(learner)
    rng = np.random.default_rng(0)
    practice_kwargs = {"variant": "practice", "obs_type": (kwargs or PONG)["obs_type"]}
    config = learner.config
    practice = EnvCopies(
        game, practice_kwargs, learner.copies, config.frame_stack, config.grid_stack
    )
    learner.play(env, Budget(1, "episodes"), False, method, rng, seed=0)
    learner.progress = 0.5
    learner.play(practice, Budget(20, "steps"), True, method, rng, seed=1)
    return torch.cat([p.detach().flatten() for p in learner.network.parameters()])


@pytest.mark.parametrize(
    "change",
    [
        {"num_envs": 2},
        {"n_steps": 3},
        {"learning_rate": 1e-3},
        {"lr_schedule": "constant"},
        {"rmsprop_alpha": 0.9},
        {"rmsprop_eps": 1e-3},
        {"entropy_coefficient": 0.1},
        {"value_coefficient": 1.0},
        {"max_grad_norm": 0.05},
        {"discount": 0.9},
        {"gae_lambda": 0.5},
        {"match_epochs": 3},
        {"normalize_advantages": True},
        {"hidden_sizes": (32, 64)},
    ],
    ids=lambda change: "-".join(f"{k}={v}" for k, v in change.items()),
)
def test_every_setting_changes_what_the_learner_learns(change: dict) -> None:
    base, changed = parameters_after(), parameters_after(**change)
    assert base.shape != changed.shape or not torch.allclose(base, changed)


def test_reward_clipping_and_frame_stacking_change_what_the_learner_learns() -> None:
    pacman = {"variant": "match", "obs_type": "features"}  # rewards of -500 .. +500
    assert not torch.allclose(
        parameters_after("pacman", pacman), parameters_after("pacman", pacman, clip_rewards=False)
    )
    pixels = {"variant": "match", "obs_type": "pixels"}
    four, two = (
        parameters_after("pacman", pixels),
        parameters_after("pacman", pixels, frame_stack=2),
    )
    assert four.shape != two.shape  # the first conv layer sees 4 frames, or 2
    one_grid, two_grids = (
        parameters_after("pacman", pacman, grid_stack=stack, grid_centre=3) for stack in (1, 2)
    )
    assert one_grid.shape != two_grids.shape  # the first layer reads twice the channels


def test_a_practice_value_head_is_fitted_by_practice_alone() -> None:
    """With practice_value_head, practice updates fit a value head of their own and leave the
    match value head as it was; match updates leave the practice head; acting in practice (the
    numpy view) reads the practice head's values."""
    learner, env = learner_and_env(practice_value_head=True)
    network = learner.network
    assert network.practice_value_head is not None
    assert learner_and_env()[0].network.practice_value_head is None  # the default: one head

    def heads() -> dict[str, torch.Tensor]:
        return {
            name: torch.cat([p.detach().flatten() for p in head.parameters()])
            for name, head in [
                ("match", network.value_head),
                ("practice", network.practice_value_head),
                ("policy", network.policy_head),
            ]
        }

    method, rng = Recorder(learner), np.random.default_rng(0)
    practice = EnvCopies("pong", {"variant": "practice", "obs_type": "features"}, learner.copies)
    start = heads()
    learner.play(env, Budget(1, "episodes"), False, method, rng, seed=0)
    matched = heads()
    assert torch.equal(matched["practice"], start["practice"])
    assert not torch.equal(matched["match"], start["match"])
    learner.play(practice, Budget(20, "steps"), True, method, rng, seed=1)
    practised = heads()
    assert torch.equal(practised["match"], matched["match"])
    assert not torch.equal(practised["practice"], matched["practice"])
    assert not torch.equal(practised["policy"], matched["policy"])
    obs = env.start(3, seed=0)
    view = NumpyActorCritic(network)
    for flag in (False, True):
        _, values = network(torch.from_numpy(obs), flag)
        assert np.allclose(view(obs, flag)[1], values.detach().numpy(), atol=1e-6)
    with torch.no_grad():
        _, match_values = network(torch.from_numpy(obs), False)
        _, practice_values = network(torch.from_numpy(obs), True)
    assert not torch.allclose(match_values, practice_values)
    # The extra head is the only new parameter.
    one, two = parameters_after(), parameters_after(practice_value_head=True)
    assert two.shape[0] == one.shape[0] + network.practice_value_head.weight.numel() + 1


def test_reward_scale_scales_what_a_match_update_learns_from() -> None:
    """PacMan's rewards (a step -1, a pellet +10 - 1, caught -500) as the learner learns from
    them, and as methods see them: clipped to [-1, 1]; scaled by 1/100 first, they stay apart."""
    pacman = {"variant": "match", "obs_type": "features"}
    seen = {}
    for scale in (1.0, 0.01):
        learner, env = learner_and_env("pacman", pacman, reward_scale=scale)
        method = Recorder(learner)
        learner.play(env, Budget(1, "episodes"), False, method, np.random.default_rng(0), seed=0)
        seen[scale] = sorted(set(torch.cat([w.rewards for w, _ in method.matches]).tolist()))
    assert seen[1.0] == [-1.0, 1.0]
    assert seen[0.01] == pytest.approx([-1.0, -0.01, 0.09])
    base = parameters_after("pacman", pacman)
    assert not torch.allclose(base, parameters_after("pacman", pacman, reward_scale=0.01))


def test_gae_lambda_makes_the_updates_learn_from_lambda_returns() -> None:
    """A window's returns with gae_lambda are V(s_t) plus GAE's advantages at the θ it was played
    with (checked against a copy of that θ); 1 is the default's n-step returns, and λ changes θ."""
    kwargs = {"variant": "match", "obs_type": "features", "points_to_win": 1}
    learner, env = learner_and_env("pong", kwargs, gae_lambda=0.5, n_steps=8)
    start = {name: p.detach().clone() for name, p in learner.params.items()}
    method = Recorder(learner)
    learner.play(env, Budget(1, "episodes"), False, method, np.random.default_rng(0), seed=0)
    window = method.matches[0][0]  # learned from before any update: θ is ``start``
    with torch.no_grad():
        _, values = learner.network.functional(start, window.obs, False)
        _, next_values = learner.network.functional(start, window.next_obs, False)
    discount = 0.99 * (~window.terminals).double()
    deltas = window.rewards.double() + discount * next_values.double() - values.double()
    advantage, expected = 0.0, torch.zeros(window.steps, dtype=torch.float64)
    for t in range(window.steps - 1, -1, -1):
        advantage = deltas[t] + (0.0 if window.episode_ends[t] else 0.99 * 0.5 * advantage)
        expected[t] = advantage + values[t]
    assert window.returns is not None
    assert torch.allclose(window.returns.double(), expected, atol=1e-5)
    one = parameters_after("pong", kwargs)
    assert torch.equal(one, parameters_after("pong", kwargs, gae_lambda=1.0))
    assert not torch.allclose(one, parameters_after("pong", kwargs, gae_lambda=0.5))


def test_match_epochs_take_clipped_steps_on_each_match_window_and_leave_practice_alone() -> None:
    """One pass is A2C's step; more are further steps on the same window, their size bounded by
    clip_range (read only then); a practice update stays one step."""
    kwargs = {"variant": "match", "obs_type": "features", "points_to_win": 1}
    one = parameters_after("pong", kwargs)
    assert torch.equal(one, parameters_after("pong", kwargs, match_epochs=1))
    assert not torch.allclose(one, parameters_after("pong", kwargs, match_epochs=3))
    # At a large step the ratios leave [0.99, 1.01], so a tighter clip range changes θ.
    wide, tight = (
        parameters_after("pong", kwargs, match_epochs=4, learning_rate=0.05, clip_range=clip)
        for clip in (0.2, 0.01)
    )
    assert not torch.allclose(wide, tight)
    practised = {}
    for epochs in (1, 3):
        learner, _ = learner_and_env("pong", kwargs, match_epochs=epochs)
        practice = EnvCopies("pong", {"variant": "practice", "obs_type": "features"}, 3)
        method = Recorder(learner)
        learner.play(practice, Budget(20, "steps"), True, method, np.random.default_rng(0), seed=1)
        practised[epochs] = torch.cat([p.detach().flatten() for p in learner.params.values()])
    assert torch.equal(practised[1], practised[3])


def test_normalize_advantages_standardises_match_advantages_and_leaves_practice_alone() -> None:
    """The match step's policy term reads the window's advantages at mean 0 and standard
    deviation 1 (at one pass and at several); a practice update keeps its raw advantages."""
    advantages = torch.tensor([0.5, -1.0, 2.0, 0.1])
    normalised = standardised(advantages)
    assert float(normalised.mean()) == pytest.approx(0.0, abs=1e-6)
    assert float(normalised.std(unbiased=False)) == pytest.approx(1.0, abs=1e-6)
    assert torch.equal(standardised(torch.full((3,), 0.7)), torch.zeros(3))
    kwargs = {"variant": "match", "obs_type": "features", "points_to_win": 1}
    for epochs in (1, 3):
        plain = parameters_after("pong", kwargs, match_epochs=epochs)
        assert not torch.allclose(
            plain, parameters_after("pong", kwargs, match_epochs=epochs, normalize_advantages=True)
        )
    practised = {}
    for normalize in (False, True):
        learner, _ = learner_and_env("pong", kwargs, normalize_advantages=normalize)
        practice = EnvCopies("pong", {"variant": "practice", "obs_type": "features"}, 3)
        method = Recorder(learner)
        learner.play(practice, Budget(20, "steps"), True, method, np.random.default_rng(0), seed=1)
        practised[normalize] = torch.cat([p.detach().flatten() for p in learner.params.values()])
    assert torch.equal(practised[False], practised[True])


@pytest.mark.parametrize(
    "trunk",
    [
        {"grid_conv": (4,)},
        {"grid_centre": 3},
        {"grid_conv": (4, 2), "grid_centre": 3},
        {"grid_centre": 3, "grid_window": (4, 6)},
        {"grid_centre": 3, "grid_window": (2, 4), "grid_overview": (3, 3)},
    ],
    ids=lambda trunk: "-".join(f"{k}={v}" for k, v in trunk.items()),
)
def test_grid_trunks_change_the_network_and_what_it_learns(trunk: dict) -> None:
    """A grid trunk over PacMan's feature grid, in the learner's network and in the networks it
    makes for methods; each option changes the network's shape."""
    pacman = {"variant": "match", "obs_type": "features"}
    learner, _ = learner_and_env("pacman", pacman, **trunk)
    assert isinstance(learner.network.body.trunk, GridTrunk)
    assert learner._numpy is None and learner._grid is not None  # a grid trunk acts through torch
    reward = learner.new_network(1, squash="tanh")
    assert isinstance(reward.body.trunk, GridTrunk)
    assert len(reward.body.trunk.convs) == len(trunk.get("grid_conv", ()))
    assert reward.body.trunk.centre == trunk.get("grid_centre")
    flat = parameters_after("pacman", pacman)
    changed = parameters_after("pacman", pacman, **trunk)
    assert flat.shape != changed.shape
    if "grid_conv" in trunk and "grid_centre" in trunk:  # the centre alone changes the shape too
        uncentred = parameters_after("pacman", pacman, grid_conv=trunk["grid_conv"])
        assert uncentred.shape != changed.shape
    if "grid_window" in trunk:  # the crop alone changes the shape too
        assert reward.body.trunk.window == trunk["grid_window"]
        assert parameters_after("pacman", pacman, grid_centre=3).shape != changed.shape
    if "grid_overview" in trunk:  # the blocks alone change the shape too
        assert reward.body.trunk.overview == trunk["grid_overview"]
        window = {"grid_centre": 3, "grid_window": trunk["grid_window"]}
        assert parameters_after("pacman", pacman, **window).shape != changed.shape


def test_centring_shifts_the_grid_onto_the_channels_cell() -> None:
    obs = torch.zeros(2, 2, 3, 4)
    obs[:, 1] = torch.arange(12.0).view(3, 4)  # a map of cell numbers
    obs[0, 0, 1, 2] = obs[1, 0, 0, 0] = 1.0  # the cell to centre on
    centred = centre_grid(obs, 0)
    assert centred.shape == (2, 2, 5, 7)
    assert (centred[:, 0, 2, 3] == 1).all()  # the channel's cell is the centre
    assert centred[0, 1, 2, 3] == 6 and centred[1, 1, 2, 3] == 0  # cell (1, 2), cell (0, 0)
    assert centred[0, 1, 1:4, 1:5].tolist() == obs[0, 1].tolist()
    assert centred[1, 1, 2:5, 3:7].tolist() == obs[1, 1].tolist()
    assert centred[1, 1, :2].abs().sum() == 0 and centred[1, 1, :, :3].abs().sum() == 0
    cropped = centre_grid(obs, 0, (1, 2))  # one row and two columns either side of the centre
    assert cropped.shape == (2, 2, 3, 5)
    assert torch.equal(cropped, centred[:, :, 1:4, 1:6])


def test_the_overview_is_the_window_and_the_centred_grids_block_averages() -> None:
    obs = torch.zeros(2, 2, 3, 4)
    obs[:, 1] = torch.arange(12.0).view(3, 4)
    obs[0, 0, 1, 2] = obs[1, 0, 0, 0] = 1.0
    inputs = overview_inputs(obs, 0, (1, 2), (1, 2))
    window = centre_grid(obs, 0, (1, 2))
    assert inputs.shape == (2, 2 * 3 * 5 + 2 * 1 * 2)
    assert torch.equal(inputs[:, : 2 * 15], window.flatten(1))
    centred = centre_grid(obs, 0)  # 5 x 7: the blocks are columns 0-3 and 3-6, every row
    blocks = inputs[:, 30:].view(2, 2, 2)
    assert torch.allclose(blocks[..., 0], centred[..., :4].mean((2, 3)))
    assert torch.allclose(blocks[..., 1], centred[..., 3:].mean((2, 3)))
    # Centred on cell (0, 0), the grid lies right of the centre: the right-hand block holds all
    # of it (66 over 20 cells), the left one its first column only (0 + 4 + 8).
    assert blocks[1, 1].tolist() == pytest.approx([12 / 20, 66 / 20])


def test_centring_matches_a_cell_by_cell_shift() -> None:
    """The gather against the plainest reading of the definition: every cell copied to its
    shifted place, +0.0 off the grid (a -0.0 would change bits downstream)."""
    generator = torch.Generator().manual_seed(0)
    batch, channels, height, width = 6, 3, 5, 7
    obs = torch.randn(batch, channels, height, width, generator=generator)
    # Centres in every corner and inside, on channel 1.
    for b, (r, c) in enumerate([(0, 0), (0, 6), (4, 0), (4, 6), (2, 3), (1, 5)]):
        obs[b, 1, r, c] = 10.0
    for window in (None, (2, 3), (4, 6), (0, 0)):
        rows, columns = (height - 1, width - 1) if window is None else window
        expected = torch.zeros(batch, channels, 2 * rows + 1, 2 * columns + 1)
        for b in range(batch):
            r, c = divmod(int(obs[b, 1].argmax()), width)
            for i in range(2 * rows + 1):
                for j in range(2 * columns + 1):
                    source_row, source_column = r + i - rows, c + j - columns
                    if 0 <= source_row < height and 0 <= source_column < width:
                        expected[b, :, i, j] = obs[b, :, source_row, source_column]
        centred = centre_grid(obs, 1, window)
        assert torch.equal(centred, expected), window
        assert not torch.signbit(centred[centred == 0]).any()
        assert centred.is_contiguous()


@pytest.mark.parametrize(
    ("window", "conv"),
    [(None, ()), ((1, 2), ()), ((1, 2), (4,)), ((2, 3), ()), ((2, 3), (4,))],
)
def test_a_pass_on_prepared_grids_is_bit_identical(window, conv) -> None:  # type: ignore[no-untyped-def]
    """What prepare makes (stored once by the replay buffer) reads as the grid itself would;
    where the centred grid has the observation's own shape ((2, 3) on 5 x 7) prepare leaves it
    as it is, since a pass could not tell one from the other."""
    space = gymnasium.spaces.Box(0.0, 1.0, (3, 5, 7), np.float32)
    trunk = GridTrunk(space, conv, (16,), centre=1, window=window)
    obs = torch.rand(6, 3, 5, 7, generator=torch.Generator().manual_seed(1))
    obs[:, 1] = 0.0
    for b, cell in enumerate([0, 6, 28, 34, 17, 12]):
        obs[b, 1].view(-1)[cell] = 1.0
    params = dict(trunk.named_parameters())
    prepared = trunk.prepare(obs)
    if window == (2, 3):
        assert prepared is obs and trunk.prepared_shape == (3, 5, 7)
    else:
        assert tuple(prepared.shape[1:]) == trunk.prepared_shape != (3, 5, 7)
        assert torch.equal(prepared, centre_grid(obs, 1, window))
    features, _ = trunk.functional_saving(params, "", obs)
    again, _ = trunk.functional_saving(params, "", prepared)
    assert torch.equal(features, again)
    # Both are the pass of the same layers on the centred grid (so neither skips the centring).
    centred = centre_grid(obs, 1, window)
    same_layers = GridTrunk(
        gymnasium.spaces.Box(0.0, 1.0, tuple(centred.shape[1:]), np.float32), conv, (16,)
    )
    assert torch.equal(features, same_layers.functional_saving(params, "", centred)[0])
    plain = GridTrunk(space, conv, (16,))
    assert plain.prepare(obs) is obs
    with pytest.raises(ValueError, match=r"obs must be \[B, 3, 5, 7\] \(or prepared, \[B, 3, "):
        trunk.functional_saving(params, "", torch.zeros(2, 3, 4, 7))
    with pytest.raises(ValueError, match=r"obs must be \[B, 3, 5, 7\], got \[2, 3, 4, 7\]"):
        trunk.prepare(torch.zeros(2, 3, 4, 7))


def test_bad_settings_are_named() -> None:
    for change, message in [
        ({"num_envs": 0}, "num_envs=0 is not allowed"),
        ({"learning_rate": -1.0}, "learning_rate=-1.0 is not allowed"),
        ({"lr_schedule": "cosine"}, "lr_schedule='cosine' is not allowed"),
        ({"discount": 1.5}, "discount=1.5 is not allowed"),
        ({"hidden_sizes": ()}, r"hidden_sizes=\(\) is not allowed: tuple should have at least 1"),
        (
            {"hidden_sizes": (64, 0)},
            r"hidden_sizes=\(64, 0\) is not allowed: input should be greater",
        ),
        (
            {"clip_rewards": "yes"},
            "clip_rewards='yes' is not allowed: input should be a valid bool",
        ),
        ({"n_steps": 5.0}, "n_steps=5.0 is not allowed: input should be a valid integer"),
        (
            {"learning_rate": float("nan")},
            "learning_rate=nan is not allowed: input should be a finite",
        ),
        ({"reward_scale": 0.0}, "reward_scale=0.0 is not allowed: input should be greater"),
        ({"grid_conv": (8, 0)}, r"grid_conv=\(8, 0\) is not allowed: input should be greater"),
        ({"grid_centre": -1}, "grid_centre=-1 is not allowed"),
    ]:
        with pytest.raises(ValueError, match=message):
            A2CConfig(**change)
    pixels = {"variant": "match", "obs_type": "pixels"}
    with pytest.raises(ValueError, match=r"grid_conv=\(4,\), grid_centre=None, grid_window=None"):
        learner_and_env("pacman", pixels, grid_conv=(4,))
    with pytest.raises(ValueError, match="a grid trunk needs observations"):
        learner_and_env("pong", grid_centre=0)  # Pong's features are a vector
    features = {"variant": "match", "obs_type": "features"}
    with pytest.raises(ValueError, match=r"centre=7: the observation's channels are 0\.\.6"):
        learner_and_env("pacman", features, grid_centre=7)
    with pytest.raises(ValueError, match=r"window=\(2, 2\) crops a centred grid: give a centre"):
        learner_and_env("pacman", features, grid_window=(2, 2))
    with pytest.raises(ValueError, match=r"window=\(11, 2\): at most \(10, 19\) rows"):
        learner_and_env("pacman", features, grid_centre=3, grid_window=(11, 2))
    with pytest.raises(ValueError, match=r"overview=\(2, 2\) averages a centred grid"):
        learner_and_env("pacman", features, grid_overview=(2, 2))
    with pytest.raises(ValueError, match=r"give a centre and no conv channels"):
        learner_and_env("pacman", features, grid_centre=3, grid_conv=(4,), grid_overview=(2, 2))
    with pytest.raises(ValueError, match=r"overview=\(22, 2\): 1 to \(21, 39\) blocks"):
        learner_and_env("pacman", features, grid_centre=3, grid_overview=(22, 2))
    with pytest.raises(ValueError, match="grid_overview"):
        A2CConfig(grid_overview=(0, 2))


def test_the_numpy_view_computes_the_network_and_follows_in_place_updates() -> None:
    learner, env = learner_and_env()
    obs = env.start(3, seed=0)
    view = NumpyActorCritic(learner.network)
    for practice in (False, True):
        logits, values = learner.network(torch.from_numpy(obs), practice)
        mine = view(obs, practice)
        assert np.allclose(mine[0], logits.detach().numpy(), atol=1e-6)
        assert np.allclose(mine[1], values.detach().numpy(), atol=1e-6)
    with torch.no_grad():
        for p in learner.network.parameters():
            p.add_(0.1)
    logits, _ = learner.network(torch.from_numpy(obs), False)
    assert np.allclose(view(obs, False)[0], logits.detach().numpy(), atol=1e-5)
    with pytest.raises(TypeError, match="float32"):
        NumpyActorCritic(ActorCritic(env.observation_space, 3, (8,)).double())


@pytest.mark.parametrize(
    "trunk",
    [
        {"grid_conv": (4,)},
        {"grid_centre": 3, "grid_window": (4, 6), "practice_value_head": True},
        {"grid_conv": (4, 2), "grid_centre": 3},
        {"grid_conv": (16, 16), "grid_centre": 3, "grid_window": (5, 9), "hidden_sizes": (64,)},
        {"grid_centre": 3, "grid_window": (2, 4), "grid_overview": (3, 5)},
    ],
    ids=lambda trunk: "-".join(f"{k}={v}" for k, v in trunk.items()),
)
def test_the_grid_acting_view_is_the_network_bit_for_bit_and_follows_updates(trunk: dict) -> None:
    learner, env = learner_and_env("pacman", {"variant": "match", "obs_type": "features"}, **trunk)
    view = GridActing(learner.network)
    rng = np.random.default_rng(3)
    obs = (rng.random((5, *env.observation_space.shape)) < 0.3).astype(np.float32)
    obs[:, 3] = 0.0
    obs[:, 3, 1, 2] = obs[:, 3, 4, 8] = 1.0  # a tie: the first hottest cell is the centre
    for step in range(3):
        for batch in (obs[:1], obs[:2], obs):
            for practice in (False, True):
                with torch.inference_mode():
                    logits, values = learner.network(torch.from_numpy(batch), practice)
                mine = view(batch, practice)
                assert torch.equal(mine[0], logits) and torch.equal(mine[1], values), step
                assert not mine[0].requires_grad
        with torch.no_grad():
            for p in learner.network.parameters():
                p.add_(0.05 * torch.randn_like(p))
    with pytest.raises(ValueError, match=r"obs must be float32 \[B, 7, 11, 20\], got float64"):
        view(obs.astype(np.float64), False)
    with pytest.raises(TypeError, match="only a grid trunk"):
        GridActing(learner_and_env()[0].network)


def rewarded_practice_update(
    learner: A2C, env: EnvCopies, practice_env: EnvCopies, reward: torch.nn.Module
) -> tuple[Rollout, Any]:
    """A match's samples, then the last practice update of a period rewarded by ``reward``."""
    seen: list = []

    class Keep(Recorder):
        def learn_from_practice(self, practice, update) -> None:  # type: ignore[no-untyped-def]
            seen.append(update)

    class Rewarded(Keep):
        def practice_reward(self, practice: Rollout) -> torch.Tensor:
            return reward(practice.next_obs, practice=True).squeeze(1)

    method = Keep(learner)
    rng = np.random.default_rng(0)
    learner.play(env, Budget(1, "episodes"), False, method, rng, seed=0)
    match = Rollout.concatenate([w for w, _ in method.matches])
    learner.play(practice_env, Budget(4, "steps"), True, Rewarded(learner), rng, seed=1)
    return match, seen[-1]


def meta_gradient_error(update: Any, match: Rollout, reward: torch.nn.Module) -> float:
    """The fast meta-gradient's largest difference from double backward's, over the latter's
    largest entry."""
    eta = list(reward.parameters())
    fast = update.meta_gradient(match, eta)
    reference = update.reference_meta_gradient(match, eta)
    scale = max(r.abs().max().item() for r in reference)
    assert scale > 0
    return max((f - r).abs().max().item() for f, r in zip(fast, reference, strict=True)) / scale


@pytest.mark.parametrize("obs_type", ["features", "pixels"])
def test_the_learners_practice_update_gives_the_reference_meta_gradient(obs_type: str) -> None:
    """What A2C hands a method: its own step, differentiated fast and by double backward."""
    kwargs = {"variant": "match", "obs_type": obs_type}
    learner, env = learner_and_env("pacman", kwargs, num_envs=2)
    learner.network.double()  # float64, so that the two can agree closely
    learner.rmsprop = optimizers.RMSPropState.initial(learner.params)
    learner._numpy = None  # the numpy view reads float32; act through torch
    reward = learner.new_network(1, squash="tanh").double()
    practice_env = EnvCopies("pacman", {"variant": "practice", "obs_type": obs_type}, 2)
    match, update = rewarded_practice_update(learner, env, practice_env, reward)
    assert meta_gradient_error(update, match, reward) < 1e-5
    with pytest.raises(ValueError, match="needs match samples with their returns"):
        update.meta_gradient(dataclasses.replace(match, returns=None), list(reward.parameters()))


def test_a_non_finite_loss_names_the_method_the_update_and_the_quantity() -> None:
    learner, env = learner_and_env()
    with torch.no_grad():
        learner.network.value_head.bias.fill_(float("inf"))
    method = get_method("match_only")(learner, make_options(get_method("match_only"), {}))
    with pytest.raises(NonFiniteLossError, match=r"match_only: match update 1 of the a2c learner"):
        learner.play(env, Budget(1, "episodes"), False, method, np.random.default_rng(0))

    class NaNReward(Recorder):
        name = "nan_reward_test"

        def practice_reward(self, practice: Rollout) -> torch.Tensor:
            return torch.full((practice.steps,), float("nan"))

    learner, env = learner_and_env(kwargs={"variant": "practice", "obs_type": "features"})
    with pytest.raises(
        NonFiniteLossError,
        match="nan_reward_test: practice update 1 of the a2c learner: the practice reward is nan",
    ):
        learner.play(env, Budget(5, "steps"), True, NaNReward(learner), np.random.default_rng(0))


def test_the_learner_offers_methods_what_the_interface_promises() -> None:
    learner, _ = learner_and_env()
    assert isinstance(learner, A2C) and learner.name == "a2c" and learner.n_actions == 3
    assert learner.discount == 0.99 and learner.progress == 0.0
    network = learner.new_network(2, squash="tanh")
    obs = torch.rand(4, 6) * 2 - 1
    out = network(obs, practice=True)
    assert out.shape == (4, 2) and (out.abs() < 1).all()
    assert not torch.allclose(out, network(obs, practice=False))  # the flag's embedding
    learner.progress = 0.25
    assert learner.learning_rate == pytest.approx(7e-4 * 0.75)
    assert learner.coefficients.entropy == 0.01  # constant without entropy_final


def test_entropy_final_anneals_the_entropy_bonus_linearly_over_the_run() -> None:
    learner, _ = learner_and_env(entropy_coefficient=0.005, entropy_final=0.001)
    for progress, expected in ((0.0, 0.005), (0.25, 0.004), (0.5, 0.003), (1.0, 0.001)):
        learner.progress = progress
        assert learner.coefficients.entropy == pytest.approx(expected)
        assert learner.coefficients.value == 0.5
    # The practice period is played at progress 0.5, where the schedule has moved c_e; near the
    # uniform initial policy the entropy's gradient is small, hence the large bonus and step.
    large = {"entropy_coefficient": 0.5, "learning_rate": 0.01}
    assert not torch.allclose(
        parameters_after(**large), parameters_after(entropy_final=0.0, **large)
    )
    # The schedule's end equal to its start is the constant bonus, to the bit.
    assert parameters_after(entropy_final=0.01).equal(parameters_after())


@pytest.mark.parametrize(
    "change",
    [
        {},
        {"match_epochs": 3, "learning_rate": 0.05},  # ratios leave the clip range: clipped steps
        {"match_epochs": 2, "normalize_advantages": True},
        {"practice_value_head": True, "entropy_coefficient": 0.1},
        {"gae_lambda": 0.9, "max_grad_norm": 0.05},
    ],
    ids=lambda change: "-".join(f"{k}={v}" for k, v in change.items()) or "defaults",
)
def test_numpy_match_updates_take_torchs_steps_to_float32_rounding(change: dict) -> None:
    """The numpy path is the same loss and the same clipped RMSProp steps (a match and then a
    practice period, which stays in torch), not bit for bit: its sums run in another order."""
    torch_path = parameters_after(**change)
    numpy_path = parameters_after(numpy_match_updates=True, **change)
    assert not torch.equal(torch_path, numpy_path)
    assert torch.allclose(torch_path, numpy_path, rtol=1e-4, atol=1e-6)


def test_numpy_match_updates_leave_torch_out_of_match_updates_and_blas_on_one_thread() -> None:
    from threadpoolctl import threadpool_info, threadpool_limits

    threadpool_limits(2, user_api="blas")  # what a process of a user's might have
    learner, env = learner_and_env(numpy_match_updates=True)
    assert {pool["num_threads"] for pool in threadpool_info() if pool["user_api"] == "blas"} == {1}
    passes = []
    learner._loss_gradient = lambda kind, *args, **kwargs: passes.append(kind)  # type: ignore[method-assign]
    learner.play(env, Budget(1, "episodes"), False, Recorder(learner), np.random.default_rng(0))
    assert learner.updates["match"] > 0 and passes == []


def test_numpy_match_updates_refuse_grid_trunks_and_name_a_non_finite_loss() -> None:
    features = {"variant": "match", "obs_type": "features"}
    for option in ("numpy_match_updates", "numpy_practice_updates"):
        with pytest.raises(ValueError, match=r"numpy updates \(numpy_match_updates, numpy_pr"):
            learner_and_env("pacman", features, grid_conv=(4,), **{option: True})
    learner, env = learner_and_env(numpy_match_updates=True)
    with torch.no_grad():
        learner.network.value_head.bias.fill_(float("inf"))
    method = get_method("match_only")(learner, make_options(get_method("match_only"), {}))
    with pytest.raises(
        NonFiniteLossError,
        match=r"match_only: match update 1 of the a2c learner: the policy loss is nan",
    ):
        learner.play(env, Budget(1, "episodes"), False, method, np.random.default_rng(0))


@pytest.mark.parametrize(
    "change",
    [
        {},
        {"practice_value_head": True, "entropy_coefficient": 0.1},
        {"gae_lambda": 0.9, "max_grad_norm": 0.05},
        {"numpy_match_updates": True},
    ],
    ids=lambda change: "-".join(f"{k}={v}" for k, v in change.items()) or "defaults",
)
def test_numpy_practice_updates_take_torchs_steps_to_float32_rounding(change: dict) -> None:
    """The practice gradient in numpy is the practice loss's (its flag, its value head), so the
    steps after it are torch's to float32 rounding, not bit for bit."""
    torch_path = parameters_after(**change)
    numpy_path = parameters_after(numpy_practice_updates=True, **change)
    assert not torch.equal(torch_path, numpy_path)
    assert torch.allclose(torch_path, numpy_path, rtol=1e-4, atol=1e-6)


def test_a_numpy_practice_update_gives_the_reference_meta_gradient() -> None:
    """A meta-gradient through a practice update made in numpy, by its saved forward pass and by
    double backward through the step rebuilt in torch (float32, so to float32 rounding)."""
    learner, env = learner_and_env(
        "pacman", PACMAN_DIRECTIONS, num_envs=2, numpy_practice_updates=True
    )
    passes: list = []
    taken = learner._loss_gradient
    learner._loss_gradient = lambda kind, *args: passes.append(kind) or taken(kind, *args)  # type: ignore[method-assign]
    reward = learner.new_network(1, squash="tanh")
    practice_env = EnvCopies("pacman", {**PACMAN_DIRECTIONS, "variant": "practice"}, 2)
    match, update = rewarded_practice_update(learner, env, practice_env, reward)
    assert "practice" not in passes  # no torch practice pass was taken
    assert update.samples.saved.practice and update.samples.saved.features.shape[0] == 8
    assert meta_gradient_error(update, match, reward) < 1e-3


def test_numpy_practice_updates_name_a_non_finite_loss_as_torch_does() -> None:
    def failure(**config: bool) -> str:
        learner, _ = learner_and_env(**config)
        with torch.no_grad():
            learner.network.value_head.bias.fill_(float("inf"))
        practice = EnvCopies("pong", {"variant": "practice", "obs_type": "features"}, 3)
        method = get_method("random_reward")(learner, make_options(get_method("random_reward"), {}))
        with pytest.raises(NonFiniteLossError) as raised:
            learner.play(practice, Budget(5, "steps"), True, method, np.random.default_rng(0))
        return str(raised.value)

    message = failure(numpy_practice_updates=True)
    assert message.startswith("random_reward: practice update 1 of the a2c learner: the policy")
    assert message == failure()
