"""The practice-match loop: schedule semantics, records, determinism, every learner setting."""

from __future__ import annotations

import dataclasses
import json
import math

import pytest
import torch

from practice_bench.agents.reinforce import ReinforceConfig
from practice_bench.schedule import Budget, EnvConfig, Schedule
from practice_bench.suites import paper_schedule
from practice_bench.training import RunConfig, run


def records(method: str = "meta_gradient", matches: int = 3, seed: int = 0, **changes):  # type: ignore[no-untyped-def]
    schedule_changes = {
        k: v
        for k, v in changes.items()
        if k in ("practice_before", "practice_after", "practice_as_extra_matches")
    }
    learner = {k: v for k, v in changes.items() if k in ReinforceConfig.__dataclass_fields__}
    options = changes.get("options", {})
    schedule = paper_schedule("corridor", matches).replace(**schedule_changes)
    config = RunConfig(schedule, method, seed, options, "reinforce", learner)
    return list(run(config))


def without_wall_time(rows):  # type: ignore[no-untyped-def]
    """Records as comparable dicts: wall time dropped, NaN (no practice) made equal to itself."""
    return [
        {
            k: "nan" if isinstance(v, float) and math.isnan(v) else v
            for k, v in {**dataclasses.asdict(r), "wall_time": None}.items()
        }
        for r in rows
    ]


def test_a_run_yields_one_record_per_match_with_cumulative_steps() -> None:
    rows = records(matches=4)
    assert [r.match for r in rows] == [0, 1, 2, 3]
    total = 0
    for r in rows:
        assert 45 <= r.match_length <= 50 and r.match_env_steps == r.match_length
        assert 3 * 45 <= r.practice_env_steps <= 3 * 50  # 3 practice episodes before each match
        total += r.match_length + r.practice_env_steps
        assert r.env_steps == total
        assert -1 <= r.practice_reward_min <= r.practice_reward_mean <= r.practice_reward_max <= 1
        assert r.practice_reward_std > 0 and r.wall_time > 0 and r.extra_matches == 0


def test_same_seed_same_records_and_seeds_differ() -> None:
    first, again = records(seed=3), records(seed=3)
    assert without_wall_time(first) == without_wall_time(again)
    assert without_wall_time(first) != without_wall_time(records(seed=4))


def test_methods_on_one_seed_share_the_first_match() -> None:
    """Same policy initialisation and match actions: the first match is played identically."""
    first = {m: records(m, matches=1)[0] for m in ("match_only", "random_reward", "meta_gradient")}
    assert len({(r.match_return, r.match_length) for r in first.values()}) == 1
    assert (
        first["random_reward"].practice_reward_mean == first["meta_gradient"].practice_reward_mean
    )


def test_match_only_spends_no_practice_steps() -> None:
    rows = records("match_only")
    for r in rows:
        assert r.practice_env_steps == 0
        assert r.env_steps == sum(x.match_length for x in rows[: r.match + 1])
        assert math.isnan(r.practice_reward_mean)


def test_practice_budgets_in_steps_before_and_after() -> None:
    rows = records(practice_before=Budget(30, "steps"), practice_after=Budget(20, "steps"))
    assert [r.practice_env_steps for r in rows] == [50, 50, 50]
    assert records(practice_before=Budget(0, "steps"))[0].practice_env_steps == 0


def test_practice_as_extra_matches_plays_matches_for_every_method() -> None:
    for method in ("match_only", "meta_gradient"):
        rows = records(method, practice_as_extra_matches=True)
        assert all(r.extra_matches == 3 and 3 * 45 <= r.practice_env_steps <= 150 for r in rows)
        assert all(math.isnan(r.practice_reward_mean) for r in rows)  # no practice rewards
    steps = records(
        "match_only", practice_as_extra_matches=True, practice_before=Budget(100, "steps")
    )
    assert [r.practice_env_steps for r in steps] == [100, 100, 100]
    assert all(r.extra_matches == 3 for r in steps)  # 100 steps: two whole matches and a cut one


@pytest.mark.parametrize(
    "change",
    [
        {"learning_rate": 0.003},
        {"discount": 0.9},
        {"hidden_sizes": (32, 32)},
        {"practice_learning_rate": 0.003},
        {"practice_optimizer": "shared_adam"},
        {"practice_optimizer": "adam"},
        {"practice_updates": "per_episode"},
        {"practice_baseline": "match_value"},
        {"practice_baseline": "none"},
        {"entropy_coefficient": 0.0},
        {"scale_observations": False},
        {"adam_betas": (0.5, 0.9)},
        {"adam_eps": 1e-3},
        {"options": {"match_samples": "previous"}},
        {"options": {"learning_rate": 0.003}},
        {"options": {"replay_matches": 3}},
    ],
    ids=lambda change: "-".join(f"{k}={v}" for k, v in change.items()),
)
def test_every_setting_changes_the_run(change: dict) -> None:
    assert without_wall_time(records(matches=6, **change)) != without_wall_time(records(matches=6))


def test_bad_settings_are_named() -> None:
    with pytest.raises(ValueError, match="practice_optimizer='rmsprop' is not allowed"):
        ReinforceConfig(practice_optimizer="rmsprop")
    with pytest.raises(ValueError, match="learning_rate=0 is not allowed"):
        ReinforceConfig(learning_rate=0)
    with pytest.raises(ValueError, match="unknown method 'mystery'; known methods: match_only"):
        RunConfig(paper_schedule("corridor"), "mystery", 0)
    with pytest.raises(ValueError, match=r"unknown options 'beta' for method 'meta_gradient'"):
        RunConfig(paper_schedule("corridor"), "meta_gradient", 0, {"beta": 1})
    with pytest.raises(
        ValueError,
        match=r"unknown learner options 'entropy' \(did you mean 'entropy_coefficient'\?\) for",
    ):
        RunConfig(paper_schedule("corridor"), "match_only", 0, learner_options={"entropy": 1})
    with pytest.raises(ValueError, match="unknown learner 'ppo'; known learners: reinforce, a2c"):
        RunConfig(paper_schedule("corridor"), "match_only", 0, learner="ppo")
    with pytest.raises(ValueError, match="discount=2 is not allowed"):
        RunConfig(paper_schedule("pong"), "match_only", 0, learner_options={"discount": 2})
    with pytest.raises(ValueError, match="match_samples='both' is not allowed"):
        RunConfig(paper_schedule("corridor"), "meta_gradient", 0, {"match_samples": "both"})
    with pytest.raises(ValueError, match="seed=-1 is not allowed"):
        RunConfig(paper_schedule("corridor"), "match_only", -1)


def test_run_config_round_trips_through_its_dict() -> None:
    config = RunConfig(
        paper_schedule("corridor", 9),
        "meta_gradient",
        4,
        {"match_samples": "previous"},
        "reinforce",
        {"hidden_sizes": [8]},
    )
    recorded = json.loads(json.dumps(config.to_dict()))
    assert RunConfig.from_dict(recorded).to_dict() == config.to_dict()
    assert recorded["learner"] == "reinforce"
    assert recorded["learner_options"]["hidden_sizes"] == [8]
    assert recorded["learner_options"]["entropy_coefficient"] == 0.02  # every setting recorded
    with pytest.raises(ValueError, match=r"unknown learner \{'name': 'reinforce'\}"):
        RunConfig.from_dict({**recorded, "learner": {"name": "reinforce"}})
    # A settings object stands for its learner and settings.
    same = RunConfig(paper_schedule("corridor", 9), "match_only", 0, {}, ReinforceConfig())
    assert same.learner == "reinforce" and same.to_dict()["learner_options"]["discount"] == 0.99


def test_runs_use_one_torch_thread() -> None:
    before = torch.get_num_threads()
    try:
        next(run(RunConfig(paper_schedule("corridor", 1), "match_only", 0)))
        assert torch.get_num_threads() == 1
    finally:
        torch.set_num_threads(before)


def test_runs_honour_the_torch_threads_variable(monkeypatch: pytest.MonkeyPatch) -> None:
    before = torch.get_num_threads()
    try:
        monkeypatch.setenv("PRACTICE_BENCH_TORCH_THREADS", "2")
        next(run(RunConfig(paper_schedule("corridor", 1), "match_only", 0)))
        assert torch.get_num_threads() == 2
        monkeypatch.setenv("PRACTICE_BENCH_TORCH_THREADS", "many")
        with pytest.raises(ValueError, match="PRACTICE_BENCH_TORCH_THREADS='many' must be"):
            next(run(RunConfig(paper_schedule("corridor", 1), "match_only", 0)))
    finally:
        torch.set_num_threads(before)


# -- A2C on Pong and PacMan --------------------------------------------------------------------

METHODS = ("match_only", "extra_matches", "random_reward", "reward_prediction", "meta_gradient")


def tiny(game: str, matches: int = 5, obs_type: str = "features") -> Schedule:
    """Seconds-long budgets: short Pong matches, a few practice steps or episodes, 2 copies."""
    if game == "pong":
        return Schedule(
            match_env=EnvConfig("pong", {"obs_type": obs_type, "points_to_win": 1}),
            practice_env=EnvConfig("pong", {"variant": "practice", "obs_type": obs_type}),
            matches=matches,
            practice_after=Budget(12, "steps"),
        )
    return Schedule(
        match_env=EnvConfig("pacman", {"obs_type": obs_type}),
        practice_env=EnvConfig(
            "pacman", {"variant": "practice", "obs_type": obs_type, "max_cycles": 6}
        ),
        matches=matches,
        practice_after=Budget(2, "episodes"),
    )


def a2c_records(game: str, method: str, seed: int = 0, **config: object) -> list:  # type: ignore[type-arg]
    options = {"batch_size": 20} if method == "meta_gradient" else {}
    learner = {"num_envs": 2, **config}
    return list(run(RunConfig(tiny(game), method, seed, options, learner_options=learner)))


def test_pong_and_pacman_run_a2c_by_default_and_record_it() -> None:
    config = RunConfig(paper_schedule("pong"), "meta_gradient", 0)
    recorded = config.to_dict()
    assert recorded["learner"] == "a2c" and recorded["learner_options"]["num_envs"] == 16
    assert recorded["learner_options"]["hidden_sizes"] == [64, 64]
    assert recorded["method_options"] == {
        "match_samples": "replay",
        "learning_rate": 7e-4,
        "replay_matches": 0,
        "buffer_size": 12_000,
        "batch_size": 1_000,
        "objective": "full",
        "second_moment": "held",
        "max_ratio": None,
        "eta_max_grad_norm": None,
        "reward_scale": 1.0,
        "eta_initial_square": "ones",
        "eta_step_sign": 1,
        "freeze_eta_after": None,
        "diagnostics_every": 10,
    }
    pacman = RunConfig(paper_schedule("pacman"), "meta_gradient", 0).to_dict()
    assert pacman["method_options"]["buffer_size"] == 4_000
    assert RunConfig(paper_schedule("corridor"), "match_only", 0).to_dict()["learner"] == (
        "reinforce"
    )
    assert RunConfig.from_dict(json.loads(json.dumps(recorded))).to_dict() == recorded


@pytest.mark.parametrize("game", ["pong", "pacman"])
@pytest.mark.parametrize("method", METHODS)
def test_every_method_runs_on_both_games_in_seconds(game: str, method: str) -> None:
    rows = a2c_records(game, method)
    assert [r.match for r in rows] == [0, 1, 2, 3, 4]
    assert [r.block for r in rows] == [0, 0, 1, 1, 2]  # 2 copies a block, 1 in the last
    total = 0
    for r in rows:
        total += r.match_length + r.practice_env_steps
        assert r.env_steps == total and r.match_env_steps == r.match_length > 0
    practice = {"pong": 12, "pacman": 12}[game]  # 12 steps; 2 episodes of 6 steps
    if method == "match_only":
        assert all(r.practice_env_steps == 0 and r.extra_matches == 0 for r in rows)
    elif method == "extra_matches":  # the same env steps, spent on matches
        assert all(r.practice_env_steps == practice and r.extra_matches >= 1 for r in rows)
        assert all(math.isnan(r.practice_reward_mean) for r in rows)
    else:
        assert all(r.practice_env_steps == practice and r.extra_matches == 0 for r in rows)
        assert all(-1 <= r.practice_reward_min <= r.practice_reward_max <= 1 for r in rows)
    again = a2c_records(game, method)
    assert without_wall_time(again) == without_wall_time(rows)


def test_a2c_seeds_differ_and_methods_share_their_first_block() -> None:
    first = a2c_records("pong", "random_reward")
    assert without_wall_time(a2c_records("pong", "random_reward", seed=1)) != without_wall_time(
        first
    )
    others = {m: a2c_records("pong", m)[:2] for m in ("match_only", "meta_gradient")}
    for rows in others.values():  # the first matches come before any practice
        assert [(r.match_return, r.match_length) for r in rows] == [
            (r.match_return, r.match_length) for r in first[:2]
        ]


def test_learner_options_change_an_a2c_run() -> None:
    base = without_wall_time(a2c_records("pacman", "match_only"))
    assert without_wall_time(a2c_records("pacman", "match_only", num_envs=3)) != base
    assert without_wall_time(a2c_records("pacman", "match_only", learning_rate=0.05)) != base
