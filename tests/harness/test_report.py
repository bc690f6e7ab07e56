"""The report: scores per run, the table with its intervals, its formats, the command and plots."""

from __future__ import annotations

import hashlib
import json
import math
import shutil
from io import StringIO
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from practice_bench import bootstrap
from practice_bench.cli import app
from practice_bench.plots import (
    METHOD_ORDER,
    default_window,
    method_colours,
    method_look,
    method_order,
    plot_game,
)
from practice_bench.report import final_window, format_report, report_table, run_scores
from practice_bench.results import ResultsError, load_results

runner = CliRunner()


def results_of(returns: dict[tuple[str, str, int], list[float]]) -> pd.DataFrame:
    """A load_results-shaped frame from {(game, method, seed): match returns}."""
    rows = []
    for (game, method, seed), values in returns.items():
        steps = 0
        for match, value in enumerate(values):
            steps += 10
            rows.append(
                {
                    "game": game,
                    "env_id": f"{game}_v1",
                    "method": method,
                    "seed": seed,
                    "match": match,
                    "match_return": value,
                    "env_steps": steps * (2 if method != "match_only" else 1),
                }
            )
    return pd.DataFrame(rows)


def test_final_window_is_a_tenth_at_least_one() -> None:
    assert [final_window(n) for n in (1, 9, 10, 11, 200)] == [1, 1, 1, 2, 20]


def test_run_scores_by_hand() -> None:
    returns = list(range(20))  # 20 matches: the final score averages matches 18 and 19
    scores = run_scores(results_of({("g", "match_only", 0): returns}))
    # match_only's matches are 10 env steps each, so by env steps its AUC is its AUC by matches.
    assert scores.to_dict("records") == [
        {
            "game": "g",
            "method": "match_only",
            "seed": 0,
            "matches": 20,
            "final": 18.5,
            "auc": 9.5,
            "auc_env_steps": 9.5,
            "auc_env_steps_own": 9.5,
        }
    ]


def test_the_auc_by_env_steps_weights_each_return_by_the_steps_it_took() -> None:
    """A return stands for the env steps since the previous match, its practice included: the
    late matches that took longer count for more."""
    frame = results_of({("g", "zero_reward", 0): [0.0, 4.0]})
    frame["env_steps"] = [10, 40]  # the second match and its practice took 30 steps
    assert run_scores(frame).loc[0, "auc_env_steps"] == pytest.approx((0 * 10 + 4 * 30) / 40)
    assert run_scores(frame).loc[0, "auc"] == 2.0
    table = report_table(frame, replicates=100)
    assert table.loc[0, "auc_env_steps_mean"] == pytest.approx(3.0)
    with pytest.raises(ValueError, match=r"lack the columns \['env_steps'\]"):
        run_scores(frame.drop(columns="env_steps"))


def test_the_auc_by_env_steps_compares_methods_over_the_same_span() -> None:
    """A method whose runs take more steps (practice) is scored over the shortest run's steps,
    not averaged over a span of its own; the old figure stays beside it."""
    frame = results_of({("g", "match_only", 0): [1.0, 1.0], ("g", "practising", 0): [0.0, 9.0]})
    frame["env_steps"] = [10, 20, 10, 100]  # match_only's run: 20 steps; practising's: 100
    scores = run_scores(frame).set_index("method")
    assert scores.loc["match_only", "auc_env_steps"] == pytest.approx(1.0)
    # Over the first 20 steps: 0 for 10 of them, then 9 for the 10 after (the 90 of the match).
    assert scores.loc["practising", "auc_env_steps"] == pytest.approx((0 * 10 + 9 * 10) / 20)
    assert scores.loc["practising", "auc_env_steps_own"] == pytest.approx((0 * 10 + 9 * 90) / 100)
    # A run shorter than the horizon (never, within one results set) counts its last return on.
    from practice_bench.report import auc_by_env_steps_until

    assert auc_by_env_steps_until(np.array([2.0]), np.array([10]), 20.0) == pytest.approx(2.0)


def test_report_table_by_hand() -> None:
    results = results_of(
        {
            **{("g", "match_only", s): [0.0, float(s)] for s in range(4)},  # finals 0, 1, 2, 3
            **{("g", "meta_gradient", s): [1.0, 10.0 + s] for s in range(4)},  # all beat them
            **{("h", "match_only", s): [0.0, 5.0] for s in range(4)},
            **{("h", "meta_gradient", s): [0.0, 5.0] for s in range(4)},  # ties everywhere
        }
    )
    table = report_table(results, replicates=500).set_index(["game", "method"])
    mine = table.loc[("g", "match_only")]
    assert mine["seeds"] == 4 and mine["final_mean"] == pytest.approx(1.5)
    assert mine["final_iqm"] == pytest.approx(1.5)  # the middle half of 0, 1, 2, 3
    assert mine["auc_mean"] == pytest.approx(0.75)  # (0 + s) / 2 averaged over s
    assert mine["final_mean_low"] <= 1.5 <= mine["final_mean_high"]
    assert math.isnan(mine["poi"])
    theirs = table.loc[("g", "meta_gradient")]
    assert (theirs["poi"], theirs["poi_low"], theirs["poi_high"]) == (1.0, 1.0, 1.0)
    assert table.loc[("h", "meta_gradient")]["poi"] == 0.5
    pooled = table.loc[("all", "meta_gradient")]  # games as strata: (1 + 0.5) / 2
    assert pooled["poi"] == pytest.approx(0.75) and pooled["seeds"] == 8
    assert math.isnan(pooled["final_mean"])
    expected = bootstrap.stratified_bootstrap(
        [np.array([0.0, 1.0, 2.0, 3.0])], bootstrap.batched_mean, replicates=500
    )
    assert (mine["final_mean_low"], mine["final_mean_high"]) == (expected.low, expected.high)


def test_the_improvement_can_be_on_the_auc() -> None:
    # meta_gradient learns sooner (a higher AUC on every seed) and ends lower (every final).
    results = results_of(
        {
            **{("g", "match_only", s): [0.0, 0.0, 0.0, 9.0 + s] for s in range(3)},
            **{("g", "meta_gradient", s): [5.0, 5.0, 5.0, 1.0 + s] for s in range(3)},
        }
    )
    on_final = report_table(results, replicates=200).set_index("method")
    on_auc = report_table(results, replicates=200, improvement_on="auc").set_index("method")
    assert on_final.loc["meta_gradient", "poi"] == 0.0
    assert on_auc.loc["meta_gradient", "poi"] == 1.0
    assert on_auc.loc["meta_gradient", "auc_mean"] == on_final.loc["meta_gradient", "auc_mean"]
    assert "improvement on the AUC" in format_report(
        on_auc.reset_index(), "md", "match_only", "auc"
    )
    assert "improvement on the final score" in format_report(on_final.reset_index(), "md")
    with pytest.raises(ValueError, match="improvement_on='length' is not allowed; choose one of"):
        report_table(results, improvement_on="length")


def test_report_arguments_change_the_intervals() -> None:
    results = results_of({("g", "match_only", s): [float(s), float(s * s)] for s in range(6)})
    wide = report_table(results, replicates=500, confidence=0.99).iloc[0]
    narrow = report_table(results, replicates=500, confidence=0.5).iloc[0]
    assert wide["final_mean_low"] < narrow["final_mean_low"] <= narrow["final_mean_high"]
    assert narrow["final_mean_high"] < wide["final_mean_high"]
    other = report_table(results, replicates=500, confidence=0.5, seed=1).iloc[0]
    assert other["final_mean_low"] != narrow["final_mean_low"] or (
        other["final_mean_high"] != narrow["final_mean_high"]
    )
    with pytest.raises(ValueError, match="lack the columns"):
        run_scores(results.drop(columns="match_return"))


def test_formats() -> None:
    results = results_of(
        {
            **{("g", "match_only", s): [0.0, float(s)] for s in range(3)},
            **{("g", "random_reward", s): [0.0, 1.0 + s] for s in range(3)},
        }
    )
    table = report_table(results, replicates=200)
    markdown = format_report(table, "md")
    assert "### g" in markdown and "| match_only | 3 | 1 [0, 2]" in markdown
    assert "| random_reward | 3 |" in markdown and "P(> match_only)" in markdown
    csv = pd.read_csv(StringIO(format_report(table, "csv")))
    assert csv["method"].tolist() == ["match_only", "random_reward"]
    assert csv.loc[1, "poi"] == pytest.approx(table.loc[1, "poi"])
    rows = json.loads(format_report(table, "json"))
    assert rows[0]["poi"] is None and rows[1]["final_mean"] == pytest.approx(2.0)
    with pytest.raises(ValueError, match="format 'xml' is not allowed"):
        format_report(table, "xml")
    big = results_of({("p", "match_only", s): [1500.4, 1500.4] for s in range(2)})
    assert "| match_only | 2 | 1,500 [1,500, 1,500]" in format_report(report_table(big), "md")


def test_methods_are_drawn_in_the_papers_order() -> None:
    assert method_order(["meta_gradient", "mine", "match_only", "random_reward"]) == [
        "match_only",
        "random_reward",
        "meta_gradient",
        "mine",
    ]


def test_a_methods_colour_is_the_same_in_every_figure() -> None:
    labels = [f"variant_{index}" for index in range(40)]
    alone = {label: method_colours([label])[label] for label in labels}
    for others in (labels, labels[::-1], labels[:3], ["match_only", "meta_gradient", *labels]):
        together = method_colours(others)
        assert {label: together[label] for label in others if label in alone} == {
            label: alone[label] for label in others if label in alone
        }
    assert method_colours(["meta_gradient", *labels])["meta_gradient"] == "tab:red"
    assert not set(alone.values()) & set(method_colours(METHOD_ORDER).values())
    looks = {method_look(label) for label in labels}
    assert len(looks) > len(set(alone.values())), "line styles set apart labels of one colour"


def test_the_report_command(smoke_results: Path, tmp_path: Path) -> None:
    result = runner.invoke(app, ["report", str(smoke_results), "--plots", str(tmp_path / "p")])
    assert result.exit_code == 0, result.output
    assert "### corridor" in result.stdout and "| meta_gradient | 3 |" in result.stdout
    for suffix in ("png", "svg"):
        assert f"wrote {tmp_path / 'p' / ('corridor.' + suffix)}" in result.stderr
    assert (tmp_path / "p/corridor.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "p/corridor.svg").read_text().lstrip().startswith("<?xml")
    csv = runner.invoke(app, ["report", str(smoke_results), "--format", "csv"])
    table = pd.read_csv(StringIO(csv.stdout))
    assert table["method"].tolist() == ["match_only", "random_reward", "meta_gradient"]
    expected = report_table(load_results(smoke_results), replicates=300)
    fewer = runner.invoke(
        app, ["report", str(smoke_results), "--format", "json", "--replicates", "300"]
    )
    assert json.loads(fewer.stdout)[2]["final_mean_low"] == pytest.approx(
        expected.loc[2, "final_mean_low"]
    )
    by_auc = runner.invoke(
        app, ["report", str(smoke_results), "--format", "json", "--improvement-on", "auc"]
    )
    expected = report_table(load_results(smoke_results), improvement_on="auc")
    assert json.loads(by_auc.stdout)[2]["poi"] == pytest.approx(expected.loc[2, "poi"])
    wrong = runner.invoke(app, ["report", str(smoke_results), "--improvement-on", "steps"])
    assert wrong.exit_code == 2
    assert (
        "--improvement-on 'steps' is not allowed; choose one of final, auc, auc_env_steps"
        in wrong.output
    )


def test_the_report_shows_the_scores_it_is_asked_for(smoke_results: Path) -> None:
    plain = runner.invoke(app, ["report", str(smoke_results)])
    assert "| AUC (IQM) | P(> match_only) |" in plain.stdout
    assert "AUC by env steps" not in plain.stdout
    every = runner.invoke(
        app,
        [
            "report",
            str(smoke_results),
            "--scores",
            "final,auc,auc_env_steps",
            "--improvement-on",
            "auc_env_steps",
        ],
    )
    assert every.exit_code == 0, every.output
    header = "| AUC (IQM) | AUC by env steps (mean) | AUC by env steps (IQM) | P(> match_only) |"
    assert header in every.stdout
    assert "probability of improvement on the AUC by env steps" in every.stdout
    expected = report_table(load_results(smoke_results), improvement_on="auc_env_steps")
    row = next(line for line in every.stdout.splitlines() if line.startswith("| meta_gradient"))
    assert row.split("|")[-3].strip().startswith(f"{expected.loc[2, 'poi']:.3g}")
    # Three seeds a game: no verdict, and the report says why.
    assert row.split("|")[-2].strip() == "too few seeds (3) to tell"
    assert "rest on fewer than 5 seeds (as few as 3)" in every.stdout
    only = runner.invoke(app, ["report", str(smoke_results), "--scores", "auc_env_steps"])
    assert "| method | seeds | AUC by env steps (mean) | AUC by env steps (IQM) |" in only.stdout
    wrong = runner.invoke(app, ["report", str(smoke_results), "--scores", "final,steps"])
    assert wrong.exit_code == 2
    assert "--scores 'final,steps' is not allowed" in wrong.output


def test_the_report_can_keep_some_seeds(smoke_results: Path) -> None:
    results = load_results(smoke_results)
    assert sorted(results["seed"].unique()) == [0, 1, 2]
    one = runner.invoke(app, ["report", str(smoke_results), "--seeds", "1", "--format", "json"])
    assert one.exit_code == 0, one.output
    expected = report_table(results[results["seed"] == 1])
    got = json.loads(one.stdout)
    assert [row["seeds"] for row in got] == [1, 1, 1]
    assert got[2]["final_mean"] == pytest.approx(expected.loc[2, "final_mean"])
    two = runner.invoke(app, ["report", str(smoke_results), "--seeds", "0,2"])
    assert "| meta_gradient | 2 |" in two.stdout
    assert two.stdout != runner.invoke(app, ["report", str(smoke_results), "--seeds", "0-1"]).stdout
    for seeds, message in [
        ("50-51", "--seeds '50-51': the results hold none of them, only [0, 1, 2]"),
        ("one", "'one' is not a seed"),
    ]:
        wrong = runner.invoke(app, ["report", str(smoke_results), "--seeds", seeds])
        assert wrong.exit_code == 2 and message in wrong.output, wrong.output


def test_the_report_can_keep_the_seeds_every_method_has(
    smoke_results: Path, tmp_path: Path
) -> None:
    copy = tmp_path / "copy"
    shutil.copytree(smoke_results, copy)
    shutil.rmtree(copy / "corridor/random_reward/seed_1")  # a sweep part-way: not yet run
    every = runner.invoke(app, ["report", str(copy), "--format", "json"])
    assert [row["seeds"] for row in json.loads(every.stdout)] == [3, 2, 3]
    shared = runner.invoke(app, ["report", str(copy), "--seeds", "shared", "--format", "json"])
    assert shared.exit_code == 0, shared.output
    results = load_results(copy)
    expected = report_table(results[results["seed"].isin([0, 2])])
    got = json.loads(shared.stdout)
    assert [row["seeds"] for row in got] == [2, 2, 2]
    assert got[0]["final_mean"] == pytest.approx(expected.loc[0, "final_mean"])
    assert (
        shared.stdout
        == runner.invoke(app, ["report", str(copy), "--seeds", "0,2", "--format", "json"]).stdout
    )
    for seed in (0, 2):
        shutil.rmtree(copy / f"corridor/meta_gradient/seed_{seed}")
    none = runner.invoke(app, ["report", str(copy), "--seeds", "shared"])
    assert none.exit_code == 2
    assert "--seeds shared: the methods of corridor share no seed (" in none.output
    assert "meta_gradient [1]" in none.output and "random_reward [0, 2]" in none.output


def test_the_window_smooths_the_figures(smoke_results: Path, tmp_path: Path) -> None:
    results = load_results(smoke_results)
    assert default_window(results) == 2  # 20 matches
    for window in (1, 5):
        plots = ["--plots", str(tmp_path / str(window)), "--window", str(window)]
        result = runner.invoke(app, ["report", str(smoke_results), *plots])
        assert result.exit_code == 0, result.output
    first = (tmp_path / "1/corridor.svg").read_text()
    assert first != (tmp_path / "5/corridor.svg").read_text()
    paths = plot_game(results, "corridor", [tmp_path / "x.png"], window=5, methods=["match_only"])
    assert paths == [tmp_path / "x.png"]
    with pytest.raises(ValueError, match="no results for game 'pong'"):
        plot_game(results, "pong", [tmp_path / "y.png"])


def test_failed_runs_are_noted_and_left_out(smoke_results: Path, tmp_path: Path) -> None:
    copy = tmp_path / "copy"
    shutil.copytree(smoke_results, copy)
    run = copy / "corridor/random_reward/seed_2"
    for name in ("complete.json", "metrics.parquet"):
        (run / name).unlink()
    (run / "failed.json").write_text(json.dumps({"error": "NonFiniteLossError: loss is nan"}))
    result = runner.invoke(app, ["report", str(copy)])
    assert result.exit_code == 0, result.output
    assert "| random_reward | 2 |" in result.stdout
    assert "note: corridor/random_reward/seed_2 is failed: NonFiniteLossError" in result.stderr


@pytest.mark.parametrize("damage", ["truncate", "replace", "missing_dir", "format"])
def test_bad_input_is_a_clear_error(smoke_results: Path, tmp_path: Path, damage: str) -> None:
    copy = tmp_path / "copy"
    shutil.copytree(smoke_results, copy)
    path = copy / "corridor/match_only/seed_0/metrics.parquet"
    args = ["report", str(copy), "--plots", str(tmp_path / "plots")]
    message = "metrics.parquet is damaged"
    if damage == "truncate":
        path.write_bytes(path.read_bytes()[:100])
    elif damage == "replace":  # a valid Parquet file, but not the one the run wrote
        shutil.copy(copy / "corridor/match_only/seed_1/metrics.parquet", path)
    elif damage == "missing_dir":
        args[1], message = str(tmp_path / "nothing"), "does not exist"
    else:
        args += ["--format", "xml"]
        message = "--format 'xml' is not allowed; choose one of md, csv, json"
    before = path.read_bytes()
    result = runner.invoke(app, args)
    assert result.exit_code == 2
    assert message in " ".join(result.output.split())
    assert "Traceback" not in result.output
    assert not (tmp_path / "plots").exists() and path.read_bytes() == before


def _rewrite_config(run: Path, change) -> None:  # type: ignore[no-untyped-def]
    """Edit a run's config and record its new SHA-256 in complete.json: a run whose own files
    agree, as a run of another suite or schedule copied in would."""
    config = json.loads((run / "config.json").read_text())
    change(config)
    (run / "config.json").write_text(json.dumps(config, indent=2, sort_keys=True) + "\n")
    marker = json.loads((run / "complete.json").read_text())
    marker["config_sha256"] = hashlib.sha256((run / "config.json").read_bytes()).hexdigest()
    (run / "complete.json").write_text(json.dumps(marker))


def _another_suites_run(copy: Path) -> Path:
    """A run of another suite copied in beside the others, as seed 7."""
    run = copy / "corridor/match_only/seed_7"
    shutil.copytree(copy / "corridor/match_only/seed_0", run)

    def other_suite(config: dict) -> None:  # type: ignore[type-arg]
        config["seed"] = 7
        config["suite"] = {**config["suite"], "name": "other", "digest": "0" * 12}

    _rewrite_config(run, other_suite)
    return run


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        ("edited_config", "config.json is damaged or was changed after the run completed"),
        ("symlinked_metrics", "metrics.parquet is a symbolic link"),
        ("other_suite", "seed_7 is a run of suite"),
        ("other_suite_no_suite_json", "has no suite.json and its runs are of different suites"),
        ("rows", "has 20 matches; its schedule has 19"),
    ],
)
def test_load_results_refuses_runs_that_do_not_belong(
    smoke_results: Path, tmp_path: Path, damage: str, message: str
) -> None:
    copy = tmp_path / "copy"
    shutil.copytree(smoke_results, copy)
    run = copy / "corridor/random_reward/seed_1"
    if damage == "edited_config":  # the seed edited: it would merge two runs into one
        config = json.loads((run / "config.json").read_text())
        config["seed"] = 0
        (run / "config.json").write_text(json.dumps(config))
    elif damage == "symlinked_metrics":
        (run / "metrics.parquet").rename(tmp_path / "elsewhere.parquet")
        (run / "metrics.parquet").symlink_to(tmp_path / "elsewhere.parquet")
    elif damage.startswith("other_suite"):
        _another_suites_run(copy)
        if damage.endswith("no_suite_json"):
            (copy / "suite.json").unlink()
    else:
        _rewrite_config(run, lambda config: config["schedule"].update(matches=19))
    with pytest.raises(ResultsError) as refused:
        load_results(copy)
    assert message in str(refused.value) and "\n" not in str(refused.value)
    result = runner.invoke(app, ["report", str(copy)])
    assert result.exit_code == 2 and message in " ".join(result.output.split())
    assert "|" not in result.output, "no table is printed"


def test_load_results_without_suite_json_takes_runs_of_one_suite(
    smoke_results: Path, tmp_path: Path
) -> None:
    copy = tmp_path / "copy"
    shutil.copytree(smoke_results, copy)
    (copy / "suite.json").unlink()
    pd.testing.assert_frame_equal(load_results(copy), load_results(smoke_results))


def test_a_verdict_needs_the_whole_interval_on_one_side_and_enough_seeds() -> None:
    from practice_bench.report import MIN_SEEDS, verdict

    def row(method: str, poi: float, low: float, high: float) -> pd.Series:
        return pd.Series({"method": method, "poi": poi, "poi_low": low, "poi_high": high})

    enough = MIN_SEEDS
    assert verdict(row("match_only", np.nan, np.nan, np.nan), "match_only", 5) == "the baseline"
    assert verdict(row("m", 0.9, 0.6, 1.0), "match_only", enough) == "better than match_only"
    assert verdict(row("m", 0.1, 0.0, 0.4), "match_only", enough) == "worse than match_only"
    assert verdict(row("m", 0.7, 0.5, 0.9), "match_only", enough) == (
        "not told apart from match_only"
    )
    assert verdict(row("m", 1.0, 1.0, 1.0), "match_only", 2) == "too few seeds (2) to tell"
    assert verdict(row("m", np.nan, np.nan, np.nan), "match_only", enough) == "—"


def test_an_interval_of_no_width_is_marked_and_explained() -> None:
    from practice_bench.report import POINT_MARK

    same = {("g", "match_only", seed): [3.0] * 10 for seed in range(5)}
    spread = {("g", "extra_matches", seed): [float(seed)] * 10 for seed in range(5)}
    text = format_report(report_table(results_of({**same, **spread}), replicates=200), "md")
    rows = {line.split(" | ")[0]: line for line in text.splitlines() if line.startswith("| ")}
    assert f"3 [3, 3]{POINT_MARK}" in rows["| match_only"]
    assert POINT_MARK not in rows["| extra_matches"]
    assert "an interval of no width: every resample agreed" in text
    # Without such an interval, no mark and no legend.
    text = format_report(report_table(results_of(spread), replicates=200), "md")
    assert POINT_MARK not in text
