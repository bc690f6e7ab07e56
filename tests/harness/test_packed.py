"""Packed studies (practice-bench results pack): the same results as the run folders, checked as
they are, and nothing lost or packed that should not be."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from typer.testing import CliRunner

from practice_bench import costs, results
from practice_bench.cli import app
from practice_bench.results import (
    PACKED_KEY,
    RESULTS_FILE,
    RUNS_FILE,
    ResultsError,
    load_results,
    load_runs,
    load_status,
    pack_results,
    run_folders,
)
from practice_bench.runner import plan_sweep
from practice_bench.suites import get_suite

runner = CliRunner()


def _with_runs_that_did_not_complete(smoke_results: Path, copy: Path) -> Path:
    """A copy of the smoke results with an unfinished run and a failed one beside the complete."""
    shutil.copytree(smoke_results, copy)
    for seed, failed in ((5, False), (6, True)):
        run = copy / f"corridor/match_only/seed_{seed}"
        shutil.copytree(copy / "corridor/match_only/seed_0", run)
        config = json.loads((run / "config.json").read_text())
        (run / "config.json").write_text(json.dumps({**config, "seed": seed}, indent=2))
        for name in ("metrics.parquet", "complete.json"):
            (run / name).unlink()
        if failed:
            (run / "failed.json").write_text(json.dumps({"error": "boom", "seconds": 1.5}))
    return copy


@pytest.fixture
def packed(smoke_results: Path, tmp_path: Path) -> Path:
    copy = _with_runs_that_did_not_complete(smoke_results, tmp_path / "study")
    pack_results(copy)
    return copy


def test_a_packed_study_loads_as_its_folders_did(smoke_results: Path, tmp_path: Path) -> None:
    copy = _with_runs_that_did_not_complete(smoke_results, tmp_path / "study")
    before = load_results(copy), load_status(copy), load_runs(copy), costs.derive(copy)
    report = runner.invoke(app, ["report", str(copy), "--replicates", "200"])
    result = runner.invoke(app, ["results", "pack", str(copy)])
    assert result.exit_code == 0, result.output
    assert "11 runs (9 complete), 180 matches" in result.output
    assert not run_folders(copy) and not list(copy.glob("corridor"))
    assert sorted(path.name for path in copy.iterdir()) == [
        ".lock",
        RESULTS_FILE,
        RUNS_FILE,
        "suite.json",
    ]
    pd.testing.assert_frame_equal(load_results(copy), before[0], check_exact=True)
    pd.testing.assert_frame_equal(load_status(copy), before[1], check_exact=True)
    assert load_runs(copy) == before[2]
    assert costs.derive(copy) == before[3]
    again = runner.invoke(app, ["report", str(copy), "--replicates", "200"])
    assert again.exit_code == 0 and again.output == report.output
    assert "corridor/match_only/seed_6 is failed: boom" in again.output


def _rewrite_runs(study: Path, change) -> None:  # type: ignore[no-untyped-def]
    """Rewrite runs.parquet with ``change`` applied to its rows, keeping its metadata."""
    table = pq.read_table(study / RUNS_FILE)
    rows = table.to_pylist()
    change(rows)
    changed = pa.Table.from_pylist(rows, schema=table.schema)
    pq.write_table(changed.replace_schema_metadata(table.schema.metadata), study / RUNS_FILE)


def _rewrite_results(study: Path, change) -> None:  # type: ignore[no-untyped-def]
    """Rewrite results.parquet with ``change`` applied, and record its new SHA-256, as a pack of
    other results copied in would."""
    frame = change(pd.read_parquet(study / RESULTS_FILE))
    frame.to_parquet(study / RESULTS_FILE, index=False)
    digest = results._sha256(study / RESULTS_FILE)
    table = pq.read_table(study / RUNS_FILE)
    facts = {**json.loads(table.schema.metadata[PACKED_KEY]), "results_sha256": digest}
    table = table.replace_schema_metadata({PACKED_KEY: json.dumps(facts)})
    pq.write_table(table, study / RUNS_FILE)


def _edit_config(rows: list) -> None:  # type: ignore[type-arg]
    rows[0]["config"] = rows[0]["config"].replace('"seed": 0', '"seed": 9')


def _rename_run(rows: list) -> None:  # type: ignore[type-arg]
    rows[0]["seed"] = 9


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        ("results_changed", "results.parquet is damaged or was changed after it was packed"),
        ("config_edited", "its config is damaged or was changed after the run completed"),
        ("run_renamed", "its config says game 'corridor', method 'match_only', seed 0"),
        ("matches_dropped", "has 19 matches in results.parquet; its schedule has 20"),
        ("rows_relabelled", "'base_method': 'meta_gradient'}; its config says"),
        ("runs_file_gone", "has results.parquet but no runs.parquet"),
        ("results_file_gone", "has runs.parquet but no results.parquet"),
        ("folder_beside", "a packing was interrupted: `practice-bench results pack"),
        ("other_format", "is not a packed study's runs (format 'something else'"),
    ],
)
def test_a_changed_pack_is_refused(packed: Path, damage: str, message: str) -> None:
    if damage == "results_changed":
        frame = pd.read_parquet(packed / RESULTS_FILE)
        frame.loc[0, "match_return"] += 1
        frame.to_parquet(packed / RESULTS_FILE, index=False)
    elif damage == "config_edited":
        _rewrite_runs(packed, _edit_config)
    elif damage == "run_renamed":
        _rewrite_runs(packed, _rename_run)
    elif damage == "matches_dropped":
        _rewrite_results(packed, lambda frame: frame.iloc[1:].reset_index(drop=True))
    elif damage == "rows_relabelled":

        def relabel(frame: pd.DataFrame) -> pd.DataFrame:
            frame.loc[frame["method"] == "random_reward", "base_method"] = "meta_gradient"
            return frame

        _rewrite_results(packed, relabel)
    elif damage == "runs_file_gone":
        (packed / RUNS_FILE).unlink()
    elif damage == "results_file_gone":
        (packed / RESULTS_FILE).unlink()
    elif damage == "folder_beside":
        (packed / "corridor/match_only/seed_0").mkdir(parents=True)
        (packed / "corridor/match_only/seed_0/config.json").write_text("{}")
    else:
        table = pq.read_table(packed / RUNS_FILE)
        facts = {**json.loads(table.schema.metadata[PACKED_KEY]), "format": "something else"}
        table = table.replace_schema_metadata({PACKED_KEY: json.dumps(facts)})
        pq.write_table(table, packed / RUNS_FILE)
    with pytest.raises(ResultsError) as refused:
        load_results(packed)
    assert message in str(refused.value) and "\n" not in str(refused.value)
    result = runner.invoke(app, ["report", str(packed)])
    assert result.exit_code == 2 and message in " ".join(result.output.split())


@pytest.mark.parametrize(
    ("case", "message"),
    [
        ("missing", "does not exist"),
        ("empty", "holds no run folders to pack"),
        ("actions", "holds recorded actions (actions.parquet): a leaderboard entry's run"),
        ("stray_file", "holds notes.txt, which a packed study has no place for"),
        ("moved_run", "but the folder is corridor/match_only/seed_3"),
        ("damaged_run", "config.json is damaged or was changed after the run completed"),
    ],
)
def test_packing_refuses_what_it_would_lose_and_writes_nothing(
    smoke_results: Path, tmp_path: Path, case: str, message: str
) -> None:
    study = tmp_path / "study"
    if case == "empty":
        study.mkdir()
    elif case != "missing":
        shutil.copytree(smoke_results, study)
    run = study / "corridor/match_only/seed_0"
    if case == "actions":
        (run / "actions.parquet").write_bytes(b"")
    elif case == "stray_file":
        (run / "notes.txt").write_text("what the run showed")
    elif case == "moved_run":
        run.rename(study / "corridor/match_only/seed_3")
    elif case == "damaged_run":
        (run / "config.json").write_text((run / "config.json").read_text() + " ")
    result = runner.invoke(app, ["results", "pack", str(study)])
    assert result.exit_code == 2 and message in " ".join(result.output.split()), result.output
    assert not (study / RESULTS_FILE).exists() and not (study / RUNS_FILE).exists()
    if case not in ("missing", "empty"):
        assert len(run_folders(study)) == 9


def test_a_pack_that_would_change_the_results_keeps_the_folders(
    smoke_results: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    study = tmp_path / "study"
    shutil.copytree(smoke_results, study)
    read = results._load_packed
    monkeypatch.setattr(results, "_load_packed", lambda root: read(root).iloc[1:])
    with pytest.raises(ResultsError, match="would change its results"):
        pack_results(study)
    assert len(run_folders(study)) == 9
    assert not (study / RESULTS_FILE).exists() and not (study / RUNS_FILE).exists()
    pd.testing.assert_frame_equal(load_results(study), load_results(smoke_results))


def test_an_interrupted_packing_is_finished_and_a_new_run_refused(
    smoke_results: Path, packed: Path
) -> None:
    expected = load_results(packed)
    left = packed / "corridor/random_reward/seed_1"  # as if the removal had stopped before it
    shutil.copytree(smoke_results / "corridor/random_reward/seed_1", left)
    result = runner.invoke(app, ["results", "pack", str(packed)])
    assert result.exit_code == 0, result.output
    assert not run_folders(packed)
    pd.testing.assert_frame_equal(load_results(packed), expected, check_exact=True)
    result = runner.invoke(app, ["results", "pack", str(packed)])
    assert result.exit_code == 2 and "is packed already" in result.output
    added = packed / "corridor/random_reward/seed_3"  # a run begun after the packing
    added.mkdir(parents=True)
    config = json.loads((smoke_results / "corridor/random_reward/seed_1/config.json").read_text())
    (added / "config.json").write_text(json.dumps({**config, "seed": 3}))
    result = runner.invoke(app, ["results", "pack", str(packed)])
    assert result.exit_code == 2 and "a packed study takes no new runs" in result.output
    assert added.is_dir()


def test_a_sweep_refuses_a_packed_study_as_its_out(packed: Path) -> None:
    suite = get_suite("smoke").with_overrides(matches=20)
    with pytest.raises(ResultsError, match="is a packed study"):
        plan_sweep(suite, packed, ["corridor"], ["match_only"], [3])


@pytest.mark.parametrize("form", ["folders", "packed"])
def test_runs_of_another_suite_than_the_directory_s_are_refused_in_both_forms(
    smoke_results: Path, tmp_path: Path, form: str
) -> None:
    study = tmp_path / "study"
    shutil.copytree(smoke_results, study)
    if form == "packed":
        pack_results(study)
    record = json.loads((study / "suite.json").read_text())
    record["identity"] = {**record["identity"], "version": record["identity"]["version"] + 1}
    (study / "suite.json").write_text(json.dumps(record))
    with pytest.raises(ResultsError, match="runs of other suites are never mixed in"):
        load_results(study)
