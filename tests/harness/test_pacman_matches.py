"""The pacman-matches experiment: the suite's own runs, each match's counters, resumed."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from practice_bench.cli import app
from practice_bench.cli.experiments import study_tool
from practice_bench.runner import make_run_config
from practice_bench.suites import get_suite
from practice_bench.training import run

runner = CliRunner()
experiment = study_tool("pacman_matches")  # notebooks/study/tools/, as the command imports it


@pytest.mark.parametrize("method", ["match_only", "random_reward"])
def test_the_matches_are_the_runs_and_their_counters_add_up_to_the_score(
    tmp_path: Path, method: str
) -> None:
    result = runner.invoke(
        app,
        [
            *("experiment", "pacman-matches", "--suite", "smoke", "--seeds", "0"),
            *("--method", method, "--matches", "5", "--out", str(tmp_path)),
        ],
    )
    assert result.exit_code == 0, result.output
    assert "seed 0: final" in result.output and "pellets" in result.output
    matches = pd.read_parquet(tmp_path / method / "seed_0.parquet")
    config = make_run_config(get_suite("smoke").with_overrides(5).entry("pacman"), method, 0)
    records = list(run(config))
    assert matches["match_return"].tolist() == [r.match_return for r in records]
    assert matches["match_length"].tolist() == [r.match_length for r in records]
    score = (
        10 * matches["pellets_eaten"]
        - matches["match_length"]
        + 200 * matches["ghosts_eaten"]
        + 500 * (matches["outcome"] == "cleared")
        - 500 * (matches["outcome"] == "caught")
    )
    assert score.tolist() == matches["match_return"].tolist()


def test_a_seed_already_done_is_read_back(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    suite = get_suite("smoke").with_overrides(2)
    first = experiment.pacman_matches(suite, [1], tmp_path, say=lambda line: None)

    def no_run(config: object) -> None:
        raise AssertionError("a complete seed was run again")

    monkeypatch.setattr(experiment, "play_counting", no_run)
    lines: list[str] = []
    again = experiment.pacman_matches(suite, [1], tmp_path, say=lines.append)
    assert again.equals(first) and lines[0].startswith("seed 1: final")
    assert not list(tmp_path.rglob(".*.tmp"))
