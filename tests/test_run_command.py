"""`practice-bench run` end to end on tiny budgets, the results store and load_results."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

import practice_bench
from practice_bench.cli import app
from practice_bench.results import ResultsError, load_results
from practice_bench.runner import parse_method_options, parse_seeds

runner = CliRunner()
METHODS = "meta_gradient,match_only,random_reward"


def invoke(*args: str):  # type: ignore[no-untyped-def]
    return runner.invoke(app, list(args), catch_exceptions=False, terminal_width=200)


@pytest.fixture(scope="module")
def results_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("results")
    result = invoke(
        "run",
        "--games",
        "corridor",
        "--methods",
        METHODS,
        "--seeds",
        "0-1",
        "--matches",
        "3",
        "--out",
        str(out),
    )
    assert result.exit_code == 0, result.output
    assert "6 runs written, 0 already complete" in " ".join(result.output.split())
    return out


def test_each_run_has_its_config_and_metrics(results_dir: Path) -> None:
    folders = sorted(p.parent for p in results_dir.glob("*/*/seed_*/metrics.parquet"))
    assert len(folders) == 6
    config = json.loads((results_dir / "corridor/meta_gradient/seed_1/config.json").read_text())
    assert config["game"] == "corridor" and config["method"] == "meta_gradient"
    assert config["seed"] == 1 and config["schedule"]["matches"] == 3
    assert config["schedule"]["match_env"]["game"] == "corridor_v0"
    assert config["method_options"]["match_samples"] == "next"  # the default, recorded
    assert set(config["versions"]) >= {"practice_bench", "torch", "numpy"}
    assert not list(results_dir.rglob("*.tmp")), "no temporary files are left behind"


def test_load_results_is_tidy(results_dir: Path) -> None:
    frame = practice_bench.load_results(results_dir)
    assert isinstance(frame, pd.DataFrame) and len(frame) == 6 * 3
    for column in (
        "game",
        "method",
        "seed",
        "match",
        "match_return",
        "env_steps",
        "match_length",
        "practice_env_steps",
        "practice_reward_mean",
        "wall_time",
    ):
        assert column in frame.columns
    assert set(frame["method"]) == set(METHODS.split(","))
    assert sorted(frame["match"].unique()) == [0, 1, 2]
    assert frame.groupby(["method", "seed"]).size().eq(3).all()
    steps = frame[(frame.method == "match_only") & (frame.seed == 0)]
    assert steps["env_steps"].tolist() == steps["match_length"].cumsum().tolist()
    practising = frame[frame.method == "meta_gradient"]
    assert (
        practising["env_steps"] > practising["match_length"].groupby(practising.seed).cumsum()
    ).all()


def test_rerunning_skips_complete_runs_and_refuses_a_different_config(results_dir: Path) -> None:
    again = invoke(
        "run",
        "--games",
        "corridor",
        "--methods",
        "match_only",
        "--seeds",
        "0,1",
        "--matches",
        "3",
        "--out",
        str(results_dir),
    )
    assert again.exit_code == 0
    assert "0 runs written, 2 already complete" in " ".join(again.output.split())
    before = (results_dir / "corridor/match_only/seed_0/metrics.parquet").read_bytes()
    changed = invoke(
        "run",
        "--games",
        "corridor",
        "--methods",
        "match_only",
        "--seeds",
        "0",
        "--matches",
        "4",
        "--out",
        str(results_dir),
    )
    assert changed.exit_code == 2
    assert "holds a complete run with a different config" in " ".join(changed.output.split())
    assert (results_dir / "corridor/match_only/seed_0/metrics.parquet").read_bytes() == before


def test_matches_and_method_options_reach_the_run(tmp_path: Path) -> None:
    result = invoke(
        "run",
        "--games",
        "corridor",
        "--methods",
        "meta_gradient",
        "--matches",
        "2",
        "--method-option",
        "meta_gradient.match_samples=previous",
        "--method-option",
        "meta_gradient.learning_rate=0.05",
        "--out",
        str(tmp_path),
    )
    assert result.exit_code == 0, result.output
    config = json.loads((tmp_path / "corridor/meta_gradient/seed_0/config.json").read_text())
    assert config["method_options"] == {
        "match_samples": "previous",
        "learning_rate": 0.05,
        "replay_matches": 0,
    }
    assert len(load_results(tmp_path)) == 2


def test_learner_options_reach_the_run(tmp_path: Path) -> None:
    result = invoke(
        "run",
        "--games",
        "corridor",
        "--methods",
        "match_only",
        "--matches",
        "2",
        "--learner-option",
        "entropy_coefficient=0.05",
        "--learner-option",
        "hidden_sizes=[8, 8]",
        "--out",
        str(tmp_path),
    )
    assert result.exit_code == 0, result.output
    config = json.loads((tmp_path / "corridor/match_only/seed_0/config.json").read_text())
    assert config["learner"]["entropy_coefficient"] == 0.05
    assert config["learner"]["hidden_sizes"] == [8, 8]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--games", "chess", "--methods", "match_only"], "unknown game 'chess'; known games:"),
        (
            ["--games", "corridor", "--methods", "telepathy"],
            "unknown method 'telepathy'; known methods: match_only, random_reward, meta_gradient",
        ),
        (
            ["--games", "corridor", "--methods", "match_only", "--seeds", "5-2"],
            "seed range '5-2' is empty",
        ),
        (["--games", "corridor", "--methods", "match_only", "--seeds", "-1"], "is not a seed"),
        (["--games", "corridor", "--methods", "match_only", "--seeds", "1,1"], "repeat [1]"),
        (
            ["--games", "corridor", "--methods", "match_only", "--method-option", "x"],
            "must look like METHOD.NAME=VALUE",
        ),
        (
            [
                "--games",
                "corridor",
                "--methods",
                "meta_gradient",
                "--method-option",
                "meta_gradient.beta=2",
            ],
            "unknown options ['beta'] for method 'meta_gradient'",
        ),
        (
            [
                "--games",
                "corridor",
                "--methods",
                "match_only",
                "--method-option",
                "meta_gradient.match_samples=next",
            ],
            "which is not being run",
        ),
        (
            ["--games", "corridor", "--methods", "match_only", "--learner-option", "entropy=1"],
            "unknown learner option 'entropy'; the learner's: ['adam_betas'",
        ),
        (
            ["--games", "corridor", "--methods", "match_only", "--learner-option", "discount=2"],
            "discount=2 is not allowed",
        ),
    ],
)
def test_bad_input_is_a_clear_error(tmp_path: Path, args: list[str], message: str) -> None:
    result = invoke("run", *args, "--out", str(tmp_path / "out"))
    assert result.exit_code == 2
    assert message in " ".join(result.output.split()), result.output
    assert "Traceback" not in result.output
    assert not (tmp_path / "out").exists()


def test_games_without_a_schedule_say_which_run() -> None:
    from practice_bench.runner import expand_runs

    with pytest.raises(ValueError, match="has no schedule yet; games that run: corridor"):
        expand_runs(["pong"], ["match_only"], [0])


def test_seed_parsing() -> None:
    assert parse_seeds("0-4") == [0, 1, 2, 3, 4]
    assert parse_seeds("0,3,5") == [0, 3, 5]
    assert parse_seeds("7") == [7]
    assert parse_seeds("0-1,9") == [0, 1, 9]
    for bad in ("", "a", "1-", "2.5", "3-1"):
        with pytest.raises(ValueError, match="seed"):
            parse_seeds(bad)


def test_method_option_values_are_json_or_strings() -> None:
    parsed = parse_method_options(
        ["meta_gradient.learning_rate=1e-3", "meta_gradient.match_samples=previous"],
        ["meta_gradient"],
    )
    assert parsed == {"meta_gradient": {"learning_rate": 0.001, "match_samples": "previous"}}


def test_list_shows_the_methods() -> None:
    result = invoke("list")
    assert result.exit_code == 0
    for name in ("corridor", "match_only", "random_reward", "meta_gradient"):
        assert name in result.output


def test_load_results_errors_name_the_problem(tmp_path: Path, results_dir: Path) -> None:
    with pytest.raises(ResultsError, match="does not exist"):
        load_results(tmp_path / "missing")
    with pytest.raises(ResultsError, match="no complete runs under"):
        load_results(tmp_path)
    broken = tmp_path / "broken"
    run = broken / "corridor/match_only/seed_0"
    run.mkdir(parents=True)
    source = results_dir / "corridor/match_only/seed_0"
    (run / "config.json").write_text((source / "config.json").read_text())
    (run / "metrics.parquet").write_bytes((source / "metrics.parquet").read_bytes()[:50])
    with pytest.raises(ResultsError, match=r"cannot read .*metrics\.parquet"):
        load_results(broken)
