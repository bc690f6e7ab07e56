"""The committed studies are packed, small, and their reports and figures are what
`practice-bench report` makes of their runs.

The docs include the study folders' report.md files and the current quick suite's figures
(notebooks/study/quick_v<N>/plots/), so a report or figure edited by hand, or runs changed without
re-making them, fail here; a study left as run folders, or notebooks/ grown past its budget, too.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from typer.testing import CliRunner

from practice_bench.cli import app
from practice_bench.results import RESULTS_FILE, RUNS_FILE, SUITE_FILE, is_packed, run_folders
from practice_bench.suites import get_suite

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS = ROOT / "notebooks"
STUDY = NOTEBOOKS / "study"
STUDY_REPORTS = sorted(STUDY.glob("*/report.md"))
STUDIES = sorted(path.parent for path in STUDY.rglob(SUITE_FILE))
# The issue that packed the studies set notebooks/ a budget: a clone should not carry results
# that no page or test reads.
MOST_BYTES = 15_000_000
MOST_FILES = 200
# The pre-registered factorial (issue 38) commits its 62 run sets as they complete, and its
# verdict is computed from their per-match returns: about 190 files and 19 MB once complete
# (PacMan's 5,000-match runs), a budget of its own beside the rest's.
FACTORIAL = "notebooks/study/factorial/"
FACTORIAL_MOST_BYTES = 25_000_000
FACTORIAL_MOST_FILES = 200

runner = CliRunner()


@pytest.mark.parametrize("committed", STUDY_REPORTS, ids=lambda path: path.parent.name)
def test_a_study_report_is_the_report_of_its_runs(committed: Path) -> None:
    assert is_packed(committed.parent), f"{committed.parent} is not packed"
    result = runner.invoke(app, ["report", str(committed.parent)])
    assert result.exit_code == 0, result.output
    assert result.stdout == committed.read_text()


@pytest.mark.parametrize("study", STUDIES, ids=lambda path: path.relative_to(STUDY).as_posix())
def test_every_study_is_packed(study: Path) -> None:
    assert (study / RESULTS_FILE).is_file() and (study / RUNS_FILE).is_file(), (
        f"{study} is not packed: practice-bench results pack {study.relative_to(ROOT)}"
    )
    assert not run_folders(study), f"{study} holds run folders beside its pack"


def test_the_docs_figures_are_the_current_quick_suite_study(tmp_path: Path) -> None:
    suite = get_suite("quick")
    current = STUDY / f"quick_v{suite.version}"
    assert (current / "report.md").is_file(), f"{current} has no report.md"
    result = runner.invoke(app, ["report", str(current), "--plots", str(tmp_path)])
    assert result.exit_code == 0, result.output
    for game in suite.games:
        made = (tmp_path / f"{game}.png").read_bytes()
        assert made == (current / "plots" / f"{game}.png").read_bytes(), game


def test_notebooks_stay_within_their_budget() -> None:
    listed = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard", "notebooks"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    if listed.returncode != 0:
        pytest.skip(f"not a git checkout: {listed.stderr.strip()}")
    names = [name for name in listed.stdout.split("\0") if name]
    for where, chosen, most_files, most_bytes in (
        ("notebooks/ but the factorial", [n for n in names if not n.startswith(FACTORIAL)],
         MOST_FILES, MOST_BYTES),
        (FACTORIAL, [n for n in names if n.startswith(FACTORIAL)],
         FACTORIAL_MOST_FILES, FACTORIAL_MOST_BYTES),
    ):  # fmt: skip
        files = [ROOT / name for name in chosen]
        files = [path for path in files if path.is_file()]  # deleted but not yet committed
        size = sum(path.stat().st_size for path in files)
        assert len(files) <= most_files, f"{where} holds {len(files)} files, at most {most_files}"
        assert size <= most_bytes, f"{where} holds {size:,} bytes, at most {most_bytes:,}"
