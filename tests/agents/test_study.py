"""The reproduction study's options, controls and diagnostics (docs/study/index.md):
every option moves what it says and nothing else, the controls reward what they say, and the
diagnostics reach the metrics without changing a run's learning."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest
import torch

from practice_bench.agents.methods.diagnostics import (
    BlockDiagnostics,
    PracticeOracle,
    cosine,
    effective_sample_fraction,
    oracle_alignment,
    saturated,
)
from practice_bench.agents.methods.meta_gradient import ReplayMetaGradient
from practice_bench.agents.methods.registry import get_method, make_options
from practice_bench.agents.rollout import Rollout
from practice_bench.games import get_game, learner_env
from practice_bench.games.corridor_v1 import oracle_reward as corridor_oracle
from practice_bench.games.pacman_v1 import oracle_reward as pacman_oracle
from practice_bench.games.pong_v1 import oracle_reward as pong_oracle
from practice_bench.runner import make_run_config
from practice_bench.suites import get_suite, paper_schedule
from practice_bench.training import RunConfig, Session, run

from .sessions import a2c_session, play

REPLAY = {"batch_size": 30, "buffer_size": 50}


def eta(session: Session) -> torch.Tensor:
    return torch.cat([p.detach().flatten() for p in session.method.parameters])


def frame(rows: list) -> pd.DataFrame:  # type: ignore[type-arg]
    return pd.DataFrame([row.row() for row in rows])


# -- meta_gradient's options -----------------------------------------------------------------


@pytest.mark.parametrize(
    "option",
    [
        {"objective": "policy"},
        {"second_moment": "differentiated"},
        {"max_ratio": 0.9},
        {"eta_max_grad_norm": 1e-5},
        {"reward_scale": 0.1},
        {"eta_initial_square": "zeros"},
        {"eta_step_sign": -1},
        {"freeze_eta_after": 1},
    ],
    ids=lambda option: next(iter(option)),
)
def test_every_meta_gradient_option_changes_where_eta_goes(option: dict) -> None:  # type: ignore[type-arg]
    paper, _ = a2c_session("meta_gradient", REPLAY)
    varied, _ = a2c_session("meta_gradient", {**REPLAY, **option})
    assert not torch.equal(eta(paper), eta(varied))
    start = eta(Session(RunConfig(paper.config.schedule, "meta_gradient", 0, REPLAY, "a2c",
                                  {"num_envs": 2})))  # fmt: skip
    assert not torch.equal(eta(varied), start)  # every option still lets η learn


def test_the_sign_flipped_step_mirrors_the_first_eta_step() -> None:
    """RMSProp's first step is odd in the gradient: the flipped step is its mirror. (From v = 0,
    so that the step is β (1 - α)^-1/2 per entry, not β ‖g‖ as from v = 1.)"""
    once = {**REPLAY, "freeze_eta_after": 1, "eta_initial_square": "zeros", "learning_rate": 0.1}
    start = eta(Session(RunConfig(a2c_session("meta_gradient", once)[0].config.schedule,
                                  "meta_gradient", 0, once, "a2c", {"num_envs": 2})))  # fmt: skip
    down, _ = a2c_session("meta_gradient", once)
    up, _ = a2c_session("meta_gradient", {**once, "eta_step_sign": -1})
    assert down.method.meta_updates == up.method.meta_updates == 1
    assert torch.allclose(eta(down) - start, start - eta(up), atol=1e-9)
    assert (eta(down) - start).abs().max() > 1e-4


def test_freezing_eta_stops_its_steps_and_their_cost() -> None:
    frozen, rows = a2c_session("meta_gradient", {**REPLAY, "freeze_eta_after": 2}, matches=6)
    assert frozen.method.meta_updates == 2
    assert frame(rows)["diag_eta_steps"].groupby(frame(rows)["block"]).first().tolist() == [
        2.0,
        0.0,
        0.0,
    ]
    never, _ = a2c_session("meta_gradient", {**REPLAY, "freeze_eta_after": 0})
    assert never.method.meta_updates == 0


def test_clipping_the_eta_gradient_is_counted_and_bounds_the_step() -> None:
    _, rows = a2c_session("meta_gradient", {**REPLAY, "eta_max_grad_norm": 1e-9})
    assert (frame(rows)["diag_eta_clip_rate"] == 1.0).all()
    _, loose = a2c_session("meta_gradient", {**REPLAY, "eta_max_grad_norm": 1e9})
    assert (frame(loose)["diag_eta_clip_rate"] == 0.0).all()
    _, unclipped = a2c_session("meta_gradient", REPLAY)
    assert frame(unclipped)["diag_eta_clip_rate"].isna().all()  # no clipping asked: not measured


def test_the_reward_scale_scales_the_practice_rewards_exactly() -> None:
    for method in ("random_reward", "meta_gradient"):
        _, one = a2c_session(method, {"freeze_eta_after": 0} if method == "meta_gradient" else {})
        options = {"reward_scale": 0.25}
        if method == "meta_gradient":
            options["freeze_eta_after"] = 0
        _, quarter = a2c_session(method, options)
        first_one, first_quarter = frame(one).iloc[0], frame(quarter).iloc[0]
        for column in ("practice_reward_min", "practice_reward_max"):
            assert first_quarter[column] == pytest.approx(0.25 * first_one[column], rel=1e-6)


def test_a2c_only_options_are_refused_with_reinforce() -> None:
    method = get_method("meta_gradient")
    for option in ({"objective": "policy"}, {"second_moment": "held"}, {"max_ratio": 2.0}):
        with pytest.raises(ValueError, match=r"applies to the a2c learner's η-gradient"):
            make_options(method, option, "reinforce", "corridor_v1")
    with pytest.raises(ValueError, match="eta_initial_square applies to match_samples='replay'"):
        make_options(method, {"eta_initial_square": "zeros"}, "reinforce", "corridor_v1")
    with pytest.raises(ValueError, match="eta_step_sign"):
        make_options(method, {"eta_step_sign": 2}, "a2c", "pong_v1")
    resolved = make_options(method, {}, "a2c", "pong_v1")
    assert (resolved.objective, resolved.second_moment, resolved.eta_initial_square) == (
        "full",
        "held",
        "ones",
    )


def test_the_episode_path_takes_the_controls_too() -> None:
    """REINFORCE's meta_gradient (next match): the sign flip, the freeze, clipping, the scale."""
    schedule = paper_schedule("corridor", 4)

    def final_eta(options: dict) -> tuple[torch.Tensor, Session]:  # type: ignore[type-arg]
        session, _ = play(RunConfig(schedule, "meta_gradient", 0, options))
        return eta(session), session

    paper, session = final_eta({})
    assert session.method.meta_updates > 0
    for option in ({"eta_step_sign": -1}, {"eta_max_grad_norm": 1e-6}, {"reward_scale": 0.5}):
        assert not torch.equal(final_eta(option)[0], paper), option
    _, session = final_eta({"freeze_eta_after": 1})
    assert session.method.meta_updates == 1 and not session.method.pending


# -- diagnostics -------------------------------------------------------------------------------


def test_diagnostics_change_nothing_the_run_learns() -> None:
    """With the costly diagnostics on every step or never, the same matches, rewards and η."""
    every, rows_every = a2c_session("meta_gradient", {**REPLAY, "diagnostics_every": 1}, matches=6)
    never, rows_never = a2c_session(
        "meta_gradient", {**REPLAY, "diagnostics_every": None}, matches=6
    )
    a, b = frame(rows_every), frame(rows_never)
    plain = [c for c in a.columns if not c.startswith("diag_") and c != "wall_time"]
    pd.testing.assert_frame_equal(a[plain], b[plain])
    assert torch.equal(eta(every), eta(never))
    costly = ["diag_eta_grad_cosine", "diag_eta_policy_share", "diag_importance_ess"]
    costly.append("diag_practice_value_share")
    assert a[costly].notna().all().all() and b[costly].isna().all().all()
    # The oracle alignment is NaN in blocks whose practice saw no return off the paddle.
    assert a["diag_eta_oracle_alignment"].notna().any()
    assert b["diag_eta_oracle_alignment"].isna().all()
    # The free ones are measured either way, and agree.
    free = ["diag_eta_steps", "diag_eta_grad_norm", "diag_practice_clip_rate"]
    free.append("diag_reward_saturated")
    pd.testing.assert_frame_equal(a[free], b[free])


def test_diagnostics_are_in_range() -> None:
    _, rows = a2c_session("meta_gradient", {**REPLAY, "diagnostics_every": 1}, matches=6)
    diag = frame(rows).filter(like="diag_")
    for column in ("reward_saturated", "practice_clip_rate", "practice_value_share",
                   "eta_policy_share", "importance_ess"):  # fmt: skip
        values = diag[f"diag_{column}"]
        assert ((values >= 0) & (values <= 1 + 1e-9)).all(), column
    assert (diag["diag_eta_grad_cosine"].abs() <= 1 + 1e-9).all()
    assert (diag["diag_eta_oracle_alignment"].dropna().abs() <= 1 + 1e-9).all()
    assert (diag["diag_eta_grad_norm"] > 0).all()
    # Every record of a block shares the block's diagnostics.
    assert (frame(rows).groupby("block")["diag_eta_grad_norm"].nunique() == 1).all()


def test_methods_without_diagnostics_add_no_columns() -> None:
    _, rows = a2c_session("match_only")
    assert not any(c.startswith("diag_") for c in frame(rows).columns)


def test_bad_diagnostics_fail_the_run_naming_the_method(registered) -> None:  # type: ignore[no-untyped-def]
    from practice_bench.agents.methods import PracticeMethod

    for name, reported, message in [
        ("diag_list_test", [1.0], "must return a mapping"),
        ("diag_name_test", {"a b": 1.0}, "names are identifiers"),
        ("diag_value_test", {"x": "1"}, "values are floats"),
    ]:
        registered(
            type(
                "Bad",
                (PracticeMethod,),
                {"name": name, "diagnostics": lambda self, reported=reported: reported},
            )
        )
        with pytest.raises((TypeError, ValueError), match=message):
            a2c_session(name, matches=2)


def test_block_diagnostics_means_totals_and_nan() -> None:
    block = BlockDiagnostics(["a", "b", "n"], totals=["n"])
    block.add("a", 3.0, 2)
    block.add("a", 1.0)
    block.add("n", 1)
    block.add("n", 1)
    assert block.report() == {"a": pytest.approx(4 / 3), "b": pytest.approx(math.nan, nan_ok=True),
                              "n": 2.0}  # fmt: skip
    assert block.report()["n"] == 0.0  # cleared
    with pytest.raises(KeyError, match="diagnostic 'c' is not one of"):
        block.add("c", 1.0)
    assert saturated(torch.tensor([0.995, -0.999, 0.5])) == (2, 3)
    assert effective_sample_fraction(torch.ones(8)) == pytest.approx(1.0)
    assert effective_sample_fraction(torch.tensor([1.0, 0, 0, 0])) == pytest.approx(0.25)
    x = (torch.tensor([1.0, 0.0]), torch.tensor([2.0]))
    assert cosine(x, x) == pytest.approx(1.0)
    assert cosine(x, tuple(-t for t in x)) == pytest.approx(-1.0)
    assert math.isnan(cosine(x, (torch.zeros(2), torch.zeros(1))))


def test_the_oracle_alignment_of_known_reward_gradients() -> None:
    """The descent direction -∂L/∂r against the centred oracle: the sign, the centring, NaN."""
    oracle = torch.tensor([1.0, 0.0, 0.0, 2.0])  # centred: [0.25, -0.75, -0.75, 1.25]
    centred = oracle - oracle.mean()
    assert oracle_alignment(-3 * centred, oracle) == pytest.approx(1.0)  # parallel
    assert oracle_alignment(0.5 * centred, oracle) == pytest.approx(-1.0)  # anti-parallel
    # Orthogonal to the centred oracle: a uniform gradient, and one that trades sample 2 for 3.
    assert oracle_alignment(torch.ones(4), oracle) == pytest.approx(0.0, abs=1e-12)
    assert oracle_alignment(torch.tensor([0.0, 1.0, -1.0, 0.0]), oracle) == pytest.approx(0.0)
    # The oracle itself, not centred, is not parallel to its centred self: 2.75 / (√5 √2.75).
    assert oracle_alignment(-oracle, oracle) == pytest.approx(math.sqrt(2.75 / 5))
    assert oracle_alignment(-centred, oracle + 7) == pytest.approx(1.0)  # a shift changes nothing
    for constant in (torch.zeros(4), torch.full((4,), 0.1), torch.full((3,), 1 / 3)):
        assert math.isnan(oracle_alignment(torch.tensor([1.0, -2.0, 3.0, 0.5])[: len(constant)],
                                           constant))  # fmt: skip
    assert math.isnan(oracle_alignment(torch.zeros(4), oracle))
    assert math.isnan(oracle_alignment(torch.zeros(0), torch.zeros(0)))
    with pytest.raises(ValueError, match="3 reward gradients for 4 oracle rewards"):
        oracle_alignment(torch.ones(3), oracle)


def test_the_practice_oracle_reads_what_it_can() -> None:
    before, after, info, _ = _practice_play("pong_v1", 600)
    steps, no = len(before), torch.zeros(len(before), dtype=torch.bool)
    practice = Rollout(
        obs=torch.from_numpy(before),
        actions=torch.zeros(steps, dtype=torch.long),
        rewards=torch.zeros(steps),
        next_obs=torch.from_numpy(after),
        episode_ends=no,
        terminals=no,
        behaviour_log_probs=torch.zeros(steps),
        practice=True,
        episode_returns=(0.0,),
        episode_lengths=(steps,),
    )
    assert float(PracticeOracle("pong_v1", True)(practice).sum()) == info["hits"]
    assert PracticeOracle(None, True)(practice) is None  # a learner built outside a run
    pixels = dataclasses.replace(practice, obs=torch.zeros(3, 4, 84, 84),
                                 next_obs=torch.zeros(3, 4, 84, 84))  # fmt: skip
    oracle = PracticeOracle("pong_v1", True)
    assert oracle(pixels) is None and oracle(practice) is None  # pixels: none for the whole run


# The η steps' reward gradients and the practice rollouts they were measured on, per test.
ALIGNED: list[tuple[torch.Tensor, Rollout, torch.Tensor]] = []


class AlignmentRecorded(ReplayMetaGradient):
    """meta_gradient that records, per measured η step, the ∂L^ex/∂r_t its η step carried."""

    name = "meta_gradient_alignment_test"

    def learn_from_practice(self, practice: Rollout, update) -> None:  # type: ignore[no-untyped-def]
        self.carried: list[torch.Tensor] = []
        super().learn_from_practice(practice, update)

    def _through(self, saved, reward_weights_t):  # type: ignore[no-untyped-def]
        self.carried.append(reward_weights_t)
        return super()._through(saved, reward_weights_t)

    def _align(self, practice: Rollout, reward_gradient_t: torch.Tensor) -> None:
        ALIGNED.append((reward_gradient_t, practice, self.carried[0]))
        super()._align(practice, reward_gradient_t)


@pytest.mark.parametrize("objective", ["full", "policy"])
@pytest.mark.parametrize("game", ["pong", "pacman"])
def test_the_oracle_alignment_is_that_of_the_eta_steps_own_reward_gradient(
    registered,
    game: str,
    objective: str,  # type: ignore[no-untyped-def]
) -> None:
    """Recomputed here from the oracle of the game's own module: the η step's ∂L^ex/∂r_t (the
    first the step carried to η, not the diagnostics' other batches'), on its practice samples
    (PacMan's grids channels last again), its block mean over the steps with oracle variance."""
    registered(AlignmentRecorded)
    entry = get_suite("smoke").entry(game)
    options = {**entry.method_options["meta_gradient"], "objective": objective}
    config = make_run_config(entry, AlignmentRecorded.name, 0, {**options, "diagnostics_every": 1})
    ALIGNED.clear()
    session = Session(config)
    oracle = get_game(game).load().oracle_reward
    for block in range(session.blocks):
        start = len(ALIGNED)
        reported = session.play_block(block)[0].diagnostics["eta_oracle_alignment"]
        expected = []
        for weights, practice, carried in ALIGNED[start:]:
            assert weights is carried
            obs, next_obs = practice.obs.numpy(), practice.next_obs.numpy()
            if obs.ndim == 4:
                obs, next_obs = np.moveaxis(obs, 1, -1), np.moveaxis(next_obs, 1, -1)
            rewards = oracle(obs, next_obs).astype(np.float64)
            if rewards.min() < rewards.max():
                descent, centred = -weights.double().numpy(), rewards - rewards.mean()
                expected.append(
                    descent @ centred / np.linalg.norm(descent) / np.linalg.norm(centred)
                )
        assert len(ALIGNED) > start  # every η step measured
        assert reported == pytest.approx(np.mean(expected) if expected else math.nan, nan_ok=True)
    session.close()
    assert session.method.options.objective == objective


@pytest.mark.parametrize("objective", ["full", "policy"])
@pytest.mark.parametrize("game", ["pong", "pacman"])
def test_a_smoke_run_records_the_oracle_alignment(game: str, objective: str) -> None:
    entry = get_suite("smoke").entry(game)
    options = {"objective": objective, "diagnostics_every": 1}  # smoke has few η steps
    rows = frame(list(run(make_run_config(entry, "meta_gradient", 0, options))))
    alignment = rows["diag_eta_oracle_alignment"]
    assert alignment.notna().all() and (alignment.abs() <= 1 + 1e-9).all()
    assert alignment.nunique() > 1  # measured in every block, not a constant


@pytest.mark.parametrize("match_samples", ["next", "previous"])
def test_the_episode_path_measures_the_oracle_alignment_and_changes_nothing(
    match_samples: str,
) -> None:
    """REINFORCE's meta_gradient: its ∂L^ex/∂r_t taken once more on the measured η steps; the
    run's matches, rewards and η as without."""
    schedule = paper_schedule("corridor", 30)  # deliveries in practice begin after a few matches
    sessions, frames = [], []
    for every in (1, None):
        options = {"match_samples": match_samples, "diagnostics_every": every}
        session, rows = play(RunConfig(schedule, "meta_gradient", 0, options))
        sessions.append(session)
        frames.append(frame(rows))
    (a, b), plain = frames, [c for c in frames[0].columns if not c.startswith("diag_")]
    pd.testing.assert_frame_equal(
        a[plain].drop(columns="wall_time"), b[plain].drop(columns="wall_time")
    )
    assert torch.equal(eta(sessions[0]), eta(sessions[1]))
    measured = a["diag_eta_oracle_alignment"]
    assert measured.notna().any() and (measured.dropna().abs() <= 1 + 1e-9).all()
    assert b["diag_eta_oracle_alignment"].isna().all()


# -- the controls ----------------------------------------------------------------------------


def _practice_play(game: str, steps: int, seed: int = 0):  # type: ignore[no-untyped-def]
    """The practice env (features) played by the game's reference player for up to ``steps``
    steps: the observations before and after each step, the last info, the env."""
    kwargs = {} if game.startswith("corridor") else {"obs_type": "features"}
    env = learner_env(game, variant="practice", **kwargs)
    policy = get_game(game).load().reference_policy()
    obs, info = env.reset(seed=seed)
    policy.reset(np.random.default_rng(seed))
    before, after = [], []
    for _ in range(steps):
        next_obs, _, terminated, truncated, info = env.step(policy(env.aec.game_state, env.agent))
        before.append(obs)
        after.append(next_obs)
        obs = next_obs
        if terminated or truncated:
            break
    return np.array(before), np.array(after), info, env


def test_the_corridor_oracle_counts_deliveries() -> None:
    before, after, _, env = _practice_play("corridor_v1", 1_000)
    rewards = corridor_oracle(before, after)
    deliveries = env.aec.game_state.deliveries
    assert deliveries >= 3 and rewards.sum() == deliveries
    assert set(np.unique(rewards)) == {0.0, 1.0}


def test_the_pong_oracle_counts_returns_off_the_paddle() -> None:
    before, after, info, _ = _practice_play("pong_v1", 600)
    rewards = pong_oracle(before, after)
    assert info["hits"] >= 5 and rewards.sum() == info["hits"]
    with pytest.raises(ValueError, match="feature observations"):
        pong_oracle(np.zeros((3, 84, 84, 1)), np.zeros((3, 84, 84, 1)))


def test_the_pacman_oracle_counts_pellets() -> None:
    before, after, info, _ = _practice_play("pacman_v1", 100)
    rewards = pacman_oracle(before, after)
    assert rewards.sum() == info["pellets_eaten"] + info["power_pellets_eaten"] > 10
    with pytest.raises(ValueError, match="feature grids"):
        pacman_oracle(np.zeros((3, 6)), np.zeros((3, 6)))


def test_the_oracle_method_rewards_what_the_game_counts() -> None:
    session, rows = a2c_session("oracle_reward", matches=2, num_envs=2)
    assert session.method.options.game == "pong_v1"
    assert frame(rows)["practice_reward_max"].max() in (0.0, 1.0)
    with pytest.raises(ValueError, match="unknown game 'tennis'"):
        make_options(get_method("oracle_reward"), {"game": "tennis"}, "a2c", "pong_v1")


def test_zero_reward_practises_with_no_reward() -> None:
    session, rows = a2c_session("zero_reward")
    data = frame(rows)
    assert (data["practice_reward_max"] == 0).all() and (data["practice_env_steps"] > 0).all()
    only, _ = a2c_session("match_only")
    changed = any(
        not torch.equal(a, b)
        for a, b in zip(session.learner.params.values(), only.learner.params.values(), strict=True)
    )
    assert changed  # practice updates on zero reward still move θ


def test_the_pacman_policy_probe_reads_the_policy() -> None:
    """The evaluation's probe (notebooks/study/probe_pacman_policy.py) on a run of 2 matches: a
    policy that has barely learned is near uniform, and the lines say so per env."""
    import importlib.util
    import re
    from pathlib import Path

    path = Path(__file__).parents[2] / "notebooks/study/probe_pacman_policy.py"
    spec = importlib.util.spec_from_file_location("probe_pacman_policy", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    lines = module.probe("oracle_reward", 100, 2)
    assert lines[0].startswith("matches 2: mean return -")
    assert lines[1].startswith("match: ") and lines[2].startswith("practice: 100.0 steps")
    for line in lines[1:]:
        pattern = r"([\d.]+) pellets an episode, (\d+)% of moves into a wall, (\d+)% STOP"
        found = re.search(pattern + r", entropy ([\d.]+)", line)
        assert found is not None, line
        pellets, walls, stops, entropy = (float(value) for value in found.groups())
        # A near-uniform policy: one move in five is STOP, about a third run into a wall (as
        # the action mask reads), it still eats a few pellets, and its entropy is near ln 5.
        assert pellets > 0 and 20 <= walls <= 50 and 10 <= stops <= 30, line
        assert 1.55 <= entropy <= 1.61, line
