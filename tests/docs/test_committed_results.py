"""The committed reports and figures are what `practice-bench report` makes from the committed runs.

The docs include notebooks/figures/quick/ (a copy of the current quick suite's study folder) and the
study folders' report.md files, so a report edited by hand, or runs changed without re-making the
report, fail here.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from practice_bench.cli import app
from practice_bench.suites import get_suite

ROOT = Path(__file__).resolve().parents[2]
STUDY = ROOT / "notebooks" / "study"
FIGURES = ROOT / "notebooks" / "figures" / "quick"
STUDY_REPORTS = sorted(STUDY.glob("*/report.md"))

runner = CliRunner()


@pytest.mark.parametrize("committed", STUDY_REPORTS, ids=lambda path: path.parent.name)
def test_a_study_report_is_the_report_of_its_runs(committed: Path) -> None:
    result = runner.invoke(app, ["report", str(committed.parent)])
    assert result.exit_code == 0, result.output
    assert result.stdout == committed.read_text()


def test_the_readme_figures_are_the_current_quick_suite_study(tmp_path: Path) -> None:
    suite = get_suite("quick")
    current = STUDY / f"quick_v{suite.version}"
    assert (current / "report.md").is_file(), f"{current} has no report.md"
    assert (FIGURES / "report.md").read_text() == (current / "report.md").read_text()
    result = runner.invoke(app, ["report", str(current), "--plots", str(tmp_path)])
    assert result.exit_code == 0, result.output
    for game in suite.games:
        made = (tmp_path / f"{game}.png").read_bytes()
        assert made == (current / "plots" / f"{game}.png").read_bytes(), game
        assert made == (FIGURES / f"{game}.png").read_bytes(), game
