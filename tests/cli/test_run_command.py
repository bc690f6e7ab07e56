"""`practice-bench run` end to end on the smoke suite: the results store, resuming, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

import practice_bench
from practice_bench.cli import app
from practice_bench.cli.parsing import parse_method_options, parse_seeds
from practice_bench.results import ResultsError, load_results
from practice_bench.suites import Suite, get_suite

runner = CliRunner()
METHODS = "meta_gradient,match_only,random_reward"


def invoke(*args: str):  # type: ignore[no-untyped-def]
    return runner.invoke(app, list(args), catch_exceptions=False, terminal_width=200)


def said(result) -> str:  # type: ignore[no-untyped-def]
    return " ".join(result.output.split())


def smoke(out: Path, *args: str):  # type: ignore[no-untyped-def]
    return invoke("run", "--suite", "smoke", "--games", "corridor", "--out", str(out), *args)


@pytest.fixture(scope="module")
def results_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("results")
    result = smoke(out, "--methods", METHODS, "--seeds", "0-1", "--workers", "2")
    assert result.exit_code == 0, result.output
    assert "6 runs written, 0 already complete, 0 failed" in said(result)
    assert "6/6 runs done" in said(result)
    return out


def test_each_run_has_its_config_metrics_and_marker(results_dir: Path) -> None:
    folders = sorted(p.parent for p in results_dir.glob("*/*/seed_*/complete.json"))
    assert len(folders) == 6
    run = results_dir / "corridor/meta_gradient/seed_1"
    config = json.loads((run / "config.json").read_text())
    assert config["game"] == "corridor" and config["method"] == "meta_gradient"
    assert config["seed"] == 1 and config["schedule"]["matches"] == 6
    assert config["env_versions"] == {"match_env": "corridor_v1", "practice_env": "corridor_v1"}
    assert config["method_options"]["match_samples"] == "next"  # the default, recorded
    smoke_suite = get_suite("smoke")
    assert config["suite"] == {
        "name": "smoke",
        "version": smoke_suite.version,
        "digest": smoke_suite.digest,
        "overrides": {},
    }
    versions = config["versions"]
    assert {"practice_bench", "git_commit", "torch", "numpy", "pettingzoo", "pyarrow"} <= set(
        versions
    )
    assert versions["torch"].startswith("2.")
    assert versions["git_commit"] is None or len(versions["git_commit"]) == 40
    marker = json.loads((run / "complete.json").read_text())
    assert marker["rows"] == 6 and len(marker["metrics_sha256"]) == 64
    record = json.loads((results_dir / "suite.json").read_text())
    assert record["identity"] == config["suite"] and record["suite"]["name"] == "smoke"
    assert not list(results_dir.rglob("*.tmp")), "no temporary files are left behind"


def test_load_results_is_tidy(results_dir: Path) -> None:
    frame = practice_bench.load_results(results_dir)
    assert isinstance(frame, pd.DataFrame) and len(frame) == 6 * 6
    assert list(frame.columns[:5]) == ["game", "env_id", "method", "seed", "match"]
    for column in (
        "match_return",
        "env_steps",
        "match_length",
        "practice_env_steps",
        "practice_reward_mean",
        "wall_time",
        "suite",
        "suite_version",
    ):
        assert column in frame.columns
    assert set(frame["method"]) == set(METHODS.split(","))
    assert set(frame["suite"]) == {"smoke"}
    assert frame.groupby(["method", "seed"]).size().eq(6).all()
    steps = frame[(frame.method == "match_only") & (frame.seed == 0)]
    assert steps["env_steps"].tolist() == steps["match_length"].cumsum().tolist()
    practising = frame[frame.method == "meta_gradient"]
    assert (
        practising["env_steps"] > practising["match_length"].groupby(practising.seed).cumsum()
    ).all()


def test_rerunning_skips_complete_runs_and_refuses_overrides(results_dir: Path) -> None:
    before = (results_dir / "corridor/match_only/seed_0/metrics.parquet").read_bytes()
    again = smoke(results_dir, "--methods", "match_only", "--seeds", "0,1")
    assert again.exit_code == 0
    assert "0 runs written, 2 already complete" in said(again)
    changed = smoke(results_dir, "--methods", "match_only", "--seeds", "0", "--matches", "4")
    assert changed.exit_code == 2
    assert f"holds results of suite 'smoke' v{get_suite('smoke').version}" in said(changed)
    assert 'with overrides {"matches": 4}' in said(changed)
    quick = invoke(
        "run",
        "--suite",
        "quick",
        "--games",
        "corridor",
        "--methods",
        "match_only",
        "--out",
        str(results_dir),
    )
    quick_version = get_suite("quick").version
    assert quick.exit_code == 2 and f"this sweep is suite 'quick' v{quick_version}" in said(quick)
    assert (results_dir / "corridor/match_only/seed_0/metrics.parquet").read_bytes() == before


def test_the_default_suite_is_quick_its_cost_is_said_and_overrides_reach_the_run(
    tmp_path: Path,
) -> None:
    result = invoke(
        "run",
        "--games",
        "corridor",
        "--methods",
        "meta_gradient",
        "--seeds",
        "3",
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
    label = "meta_gradient[learning_rate=0.05,match_samples=previous]"
    config = json.loads((tmp_path / f"corridor/{label}/seed_3/config.json").read_text())
    assert config["suite"]["name"] == "quick"
    assert config["suite"]["overrides"] == {"matches": 2}
    # Its cost before it starts (a variant counts as its method, scaled to 2 of 200 matches),
    # and at the end what it took against that.
    said_ = said(result)
    version = get_suite("quick").version
    assert (
        f"expected under 1 s of CPU, under 1 s of wall time (quick v{version}'s runs as measured on"
        in said_
    )
    assert "of CPU; expected under 1 s and under 1 s of CPU)" in said_
    # ... scaled to this machine by its calibration (tests/harness/test_calibration.py).
    assert "to this machine, whose calibration took" in said_
    assert config["label"] == label and config["method"] == "meta_gradient"
    # The progress lines name the variant by its label (rich markup would eat the brackets).
    assert f"done corridor/{label}/seed_3: 2 matches in" in said_
    assert config["schedule"]["matches"] == 2
    assert config["method_options"]["match_samples"] == "previous"
    assert config["method_options"]["learning_rate"] == 0.05
    assert len(load_results(tmp_path)) == 2


def test_learner_options_reach_the_run(tmp_path: Path) -> None:
    result = smoke(
        tmp_path,
        "--methods",
        "match_only",
        "--seeds",
        "0",
        "--learner-option",
        "entropy_coefficient=0.05",
        "--learner-option",
        "hidden_sizes=[8, 8]",
    )
    assert result.exit_code == 0, result.output
    config = json.loads((tmp_path / "corridor/match_only/seed_0/config.json").read_text())
    assert config["learner"] == "reinforce"
    assert config["learner_options"]["entropy_coefficient"] == 0.05
    assert config["learner_options"]["hidden_sizes"] == [8, 8]
    assert config["suite"]["overrides"]["learner_options"] == {
        "entropy_coefficient": 0.05,
        "hidden_sizes": [8, 8],
    }


def test_the_suites_seeds_and_methods_are_the_defaults(tmp_path: Path) -> None:
    result = smoke(tmp_path / "seeds", "--methods", "match_only")
    assert result.exit_code == 0, result.output
    assert sorted(load_results(tmp_path / "seeds")["seed"].unique()) == [0, 1]
    every = smoke(tmp_path / "all", "--seeds", "0", "--matches", "1")
    assert every.exit_code == 0, every.output
    assert set(load_results(tmp_path / "all")["method"]) == set(get_suite("smoke").methods)


def test_runs_that_fail_are_recorded_and_counted(tmp_path: Path) -> None:
    result = smoke(
        tmp_path,
        "--methods",
        "match_only,random_reward",
        "--seeds",
        "0",
        "--learner-option",
        "learning_rate=1e12",
    )
    assert result.exit_code == 1
    text = said(result)
    assert "0 runs written, 0 already complete, 2 failed" in text
    assert "error: 2 of 2 runs failed" in text and "Traceback" not in result.output
    failure = json.loads((tmp_path / "corridor/match_only/seed_0/failed.json").read_text())
    assert "finite" in failure["error"] or "nan" in failure["error"].lower()
    with pytest.raises(ResultsError, match="no complete runs"):
        load_results(tmp_path)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--suite", "huge"], "unknown suite 'huge'; known suites: smoke, quick, paper, repro"),
        (["--games", "chess"], "unknown game 'chess'; known games: pong (pong_v1)"),
        (["--methods", "telepathy"], "unknown method 'telepathy'; known methods:"),
        (["--seeds", "5-2"], "seed range '5-2' is empty"),
        (["--seeds", "-1"], "is not a seed"),
        (["--seeds", "1,1"], "repeat [1]"),
        (
            ["--workers", "0"],
            "--workers=0 is not allowed: input should be greater than or equal to 1",
        ),
        (["--backend", "slurm"], "unknown backend 'slurm'; known backends: local, ray"),
        (["--address", "auto"], "--address is for --backend ray"),
        (
            ["--backend", "ray", "--address", "127.0.0.1:9"],
            "cannot reach a Ray cluster at --address '127.0.0.1:9'",
        ),
        (["--backend", "ray", "--address", "nowhere"], "must be auto or HOST:PORT"),
        (["--method-option", "x"], "must look like METHOD.NAME=VALUE"),
        (
            ["--methods", "meta_gradient", "--method-option", "meta_gradient.beta=2"],
            "unknown options 'beta' for method 'meta_gradient'",
        ),
        (
            ["--methods", "match_only", "--method-option", "meta_gradient.match_samples=next"],
            "which is not being run",
        ),
        (["--learner-option", "entropy=1"], "entropy"),
        (["--learner-option", "discount=2"], "discount=2 is not allowed"),
    ],
)
def test_bad_input_is_a_clear_error(tmp_path: Path, args: list[str], message: str) -> None:
    base = ["--suite", "smoke", "--games", "corridor", "--methods", "match_only", "--seeds", "0"]
    result = invoke("run", *base, *args, "--out", str(tmp_path / "out"))
    assert result.exit_code == 2
    assert message in said(result), result.output
    assert "Traceback" not in result.output
    assert not (tmp_path / "out").exists()


def test_a_damaged_metrics_file_stops_the_sweep_and_is_kept(tmp_path: Path) -> None:
    assert smoke(tmp_path, "--methods", "match_only", "--seeds", "0").exit_code == 0
    path = tmp_path / "corridor/match_only/seed_0/metrics.parquet"
    path.write_bytes(path.read_bytes()[:50])
    damaged = path.read_bytes()
    result = smoke(tmp_path, "--methods", "match_only", "--seeds", "0-1")
    assert result.exit_code == 2
    assert "metrics.parquet is damaged" in said(result) and "Traceback" not in result.output
    assert path.read_bytes() == damaged
    assert not (tmp_path / "corridor/match_only/seed_1").exists()


def test_seed_parsing() -> None:
    assert parse_seeds("0-4") == [0, 1, 2, 3, 4]
    assert parse_seeds("0,3,5") == [0, 3, 5]
    assert parse_seeds("7") == [7]
    assert parse_seeds("0-1,9") == [0, 1, 9]
    for bad in ("", "a", "1-", "2.5", "3-1"):
        with pytest.raises(ValueError, match="seed"):
            parse_seeds(bad)


def test_errors_echo_long_values_shortened() -> None:
    with pytest.raises(ValueError, match="at most 10,000 seeds") as many:
        parse_seeds(",".join(str(seed) for seed in range(2_000_000)))
    assert len(str(many.value)) < 300
    with pytest.raises(ValueError, match="repeat") as repeated:
        parse_seeds(",".join(["1", "2"] * 4000))
    assert len(str(repeated.value)) < 300
    data = json.loads(get_suite("smoke").to_json())
    data["seeds"] = list(range(20_000))
    with pytest.raises(ValueError, match="seeds") as suite_seeds:
        Suite.from_dict(data)
    assert "(20,000 items)" in str(suite_seeds.value) and len(str(suite_seeds.value)) < 400


def test_method_option_values_are_json_or_strings() -> None:
    parsed = parse_method_options(
        ["meta_gradient.learning_rate=1e-3", "meta_gradient.match_samples=previous"],
        ["meta_gradient"],
    )
    assert parsed == {"meta_gradient": {"learning_rate": 0.001, "match_samples": "previous"}}


def test_list_shows_games_methods_and_suites() -> None:
    result = invoke("list")
    assert result.exit_code == 0
    for name in ("corridor", "match_only", "random_reward", "meta_gradient", "smoke", "quick"):
        assert name in result.output
    assert get_suite("quick").digest in result.output
    spec = invoke("list", "--suite", "quick")
    assert json.loads(spec.output)["name"] == "quick"
    unknown = invoke("list", "--suite", "huge")
    assert unknown.exit_code == 2 and "unknown suite 'huge'" in said(unknown)


def test_list_shows_each_method_s_first_sentence(monkeypatch: pytest.MonkeyPatch) -> None:
    from rich.console import Console

    from practice_bench.cli import sweeps

    # A docstring's first line stops mid-sentence where the docstring wraps it.
    doc = (
        "Practise where practice has rarely\n    been, e.g. a new cell. Then more.\n\n    Details."
    )
    assert sweeps.first_sentence(doc) == "Practise where practice has rarely been, e.g. a new cell."
    assert sweeps.first_sentence("No full stop\n  at all") == "No full stop at all"
    monkeypatch.setattr(sweeps, "console", Console(width=1000))  # one line a row
    result = invoke("list")
    assert result.exit_code == 0, result.output
    assert (
        "A reward network, initialised as random_reward's, whose parameters η learn, by "
        "meta-gradient, what practice helps." in result.output
    )
    assert "of a network initialised as meta_gradient's, never updated." in result.output


def test_run_help_shows_the_label_s_default_whole(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "300")  # the help's options table, one line an option
    result = invoke("run", "--help")
    assert result.exit_code == 0, result.output
    assert "derived from the options, e.g. meta_gradient[learning_rate=0.001])" in result.output


def test_an_error_naming_a_variant_prints_its_label_whole(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from practice_bench.cli.app import fail

    fail("results/corridor/meta_gradient[learning_rate=0.001]/seed_0 holds another config")
    assert "meta_gradient[learning_rate=0.001]/seed_0" in capsys.readouterr().out


def test_ray_auto_without_a_cluster_is_a_clear_error(tmp_path: Path) -> None:
    from ray._private.services import find_bootstrap_address, find_gcs_addresses

    if find_gcs_addresses() or find_bootstrap_address(None):
        pytest.skip("a Ray cluster is running on this machine")
    result = smoke(tmp_path / "out", "--backend", "ray", "--address", "auto")
    assert result.exit_code == 2
    assert "--address auto found no running Ray cluster on this machine" in said(result)
    assert "Traceback" not in result.output and not (tmp_path / "out").exists()
