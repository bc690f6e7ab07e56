"""The baselines shipped for local trials (leaderboards/baselines/): what `practice-bench
leaderboard baselines` makes, and a smoke board that gets them from build, so that a trial is
compared with match_only at once; only where they pass verify's file checks, and never over an
entry of the board's own."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

from practice_bench.backends.sandbox import find_sandbox
from practice_bench.leaderboard.baselines import (
    BASELINES,
    TRIAL_SUITE,
    make_baselines,
    shipped_manifests,
)
from practice_bench.leaderboard.board_files import JSON_FILE, PAGE_FILE
from practice_bench.leaderboard.browser import Chromium, find_chromium
from practice_bench.leaderboard.build import build
from practice_bench.leaderboard.entry import ACTIONS_FILE, ENTRY_FILE, METRICS_FILE
from practice_bench.leaderboard.machine import same_machine
from practice_bench.leaderboard.submission import BUILTINS, LEADERBOARDS
from practice_bench.leaderboard.verify import RELATIVE_TOLERANCE, first_difference
from practice_bench.suites import get_suite

from .boards import Made, make_entry
from .pages import assert_fits

# End to end (fresh processes, sandboxes, kernels, installs): `make test-integration`; CI runs it.
pytestmark = pytest.mark.integration

SANDBOX, SANDBOX_NOTE = find_sandbox()
CHROMIUM, CHROMIUM_NOTE = find_chromium()
SHIPPED = BASELINES / f"{TRIAL_SUITE}-v{get_suite(TRIAL_SUITE).version}"
# What a scoring records of the moment and the machine: the rest of an entry is its results.
OF_THE_MOMENT = ("scored", "seconds", "machine", "versions", "sandbox", "runs")
RUN_OF_THE_MOMENT = ("seconds", "peak_rss_mb", "replay_seconds", "timeout_s")


def quiet(_: str) -> None:
    pass


def test_the_trial_suite_has_every_built_in_baseline_shipped() -> None:
    shipped = sorted(path.name for path in SHIPPED.iterdir() if path.is_dir())
    assert shipped == sorted(BUILTINS), (
        f"{SHIPPED} is not the built-ins' entries on the {TRIAL_SUITE} suite's current version: "
        "run `practice-bench leaderboard baselines`"
    )
    assert set(shipped_manifests(BASELINES, SHIPPED.name)) == set(BUILTINS)


@pytest.mark.skipif(SANDBOX is None, reason=SANDBOX_NOTE)
def test_the_shipped_baselines_are_what_the_command_makes(tmp_path: Path) -> None:
    """Made again into a folder of the test's own, every shipped entry has the same results:
    its record but for the moment and the machine, each run's outcome, and its metrics and
    actions (bit for bit on the machine they were scored on; elsewhere as verify allows)."""
    made = make_baselines(baselines=tmp_path, workers=2, say=quiet)
    assert made == tmp_path / SHIPPED.name
    assert sorted(p.name for p in made.iterdir()) == sorted(p.name for p in SHIPPED.iterdir())
    for ours in sorted(made.iterdir()):
        theirs = SHIPPED / ours.name
        mine, shipped = (json.loads((f / ENTRY_FILE).read_text()) for f in (ours, theirs))
        for record in (mine, shipped):  # where the checkout lies is the maintainer's, not the run's
            record["method_source"].pop("path", None)
        for key in set(mine) | set(shipped):
            if key not in OF_THE_MOMENT:
                assert mine.get(key) == shipped.get(key), f"{ours.name}: {key} differs"
        runs = [
            [{k: v for k, v in run.items() if k not in RUN_OF_THE_MOMENT} for run in e["runs"]]
            for e in (mine, shipped)
        ]
        assert runs[0] == runs[1], f"{ours.name}: its runs' outcomes differ"
        alike = same_machine(mine["machine"], shipped["machine"])
        metrics = [pd.read_parquet(f / METRICS_FILE) for f in (ours, theirs)]
        for (game, seed), again in metrics[0].groupby(["game", "seed"]):
            before = metrics[1][(metrics[1]["game"] == game) & (metrics[1]["seed"] == seed)]
            difference = first_difference(
                before.reset_index(drop=True),
                again.reset_index(drop=True),
                0.0 if alike else RELATIVE_TOLERANCE,
            )
            assert difference is None, f"{ours.name} {game} seed {seed}: {difference}"
        if alike:
            actions = [pd.read_parquet(f / ACTIONS_FILE) for f in (ours, theirs)]
            pd.testing.assert_frame_equal(actions[0], actions[1])


def trial_root(tmp_path: Path) -> Path:
    """A leaderboards folder with the built-in submissions and a trial's made-up smoke entry."""
    root = tmp_path / "leaderboards"
    (root / "submissions").mkdir(parents=True)
    shutil.copy(LEADERBOARDS / "submission.schema.json", root)
    for name in BUILTINS:
        shutil.copytree(LEADERBOARDS / "submissions" / name, root / "submissions" / name)
    make_entry(root, Path(TRIAL_SUITE), "trial_test", Made(level=0.8))
    return root


def rows_of(root: Path) -> dict[str, dict]:
    board = root / SHIPPED.name / JSON_FILE
    return {row["entry"]: row for row in json.loads(board.read_text())["entries"]}


def test_a_smoke_trial_is_compared_with_the_shipped_match_only_at_once(tmp_path: Path) -> None:
    root = trial_root(tmp_path)
    said: list[str] = []
    build(TRIAL_SUITE, root, screenshot=False, say=said.append)
    rows = rows_of(root)
    assert sorted(rows) == sorted([*BUILTINS, "trial_test"])
    assert rows["trial_test"]["improvement"]["match_only"] is not None
    assert rows["trial_test"]["improvement"]["extra_matches"] is not None
    assert rows["match_only"]["verification"] == (
        "files verified; sandboxed; a baseline shipped with practice-bench"
    )
    assert rows["trial_test"]["verification"] == "files verified; sandboxed"
    # Its time was another machine's than the shipped match_only's: compared with none.
    assert rows["trial_test"]["time_per_env_step_vs_match_only"] is None
    assert any(line.startswith("added the baselines shipped with practice-bench") for line in said)
    # Without shipped baselines the trial stands alone.
    alone = trial_root(tmp_path / "alone")
    build(TRIAL_SUITE, alone, screenshot=False, say=quiet, baselines=tmp_path / "none")
    assert sorted(rows_of(alone)) == ["trial_test"]
    assert rows_of(alone)["trial_test"]["improvement"]["match_only"] is None


def test_a_shipped_baseline_never_replaces_the_board_s_own_nor_comes_unchecked(
    tmp_path: Path,
) -> None:
    root = trial_root(tmp_path)
    make_entry(root, Path(TRIAL_SUITE), "match_only", Made(level=0.3, practice_steps=0))
    own = (root / SHIPPED.name / "entries" / "match_only" / ENTRY_FILE).read_bytes()
    changed = root / "submissions" / "meta_gradient" / "README.md"
    changed.write_text(changed.read_text() + "\nEdited since the baseline was scored.\n")
    said: list[str] = []
    build(TRIAL_SUITE, root, screenshot=False, say=said.append)
    rows = rows_of(root)
    assert (
        "meta_gradient" not in rows and not (root / SHIPPED.name / "entries/meta_gradient").exists()
    )
    (refused,) = [line for line in said if line.startswith("shipped baseline meta_gradient")]
    assert "not added to smoke-v3: entry meta_gradient:" in refused
    assert "is not the file scored" in refused
    assert (root / SHIPPED.name / "entries" / "match_only" / ENTRY_FILE).read_bytes() == own
    assert rows["match_only"]["verification"] == "files verified; sandboxed"


@pytest.mark.skipif(CHROMIUM is None, reason=CHROMIUM_NOTE)
def test_a_trial_board_with_its_verification_column_fits_1280_px(tmp_path: Path) -> None:
    """The shipped baselines say so in the verification column, which the trial's board then
    shows: its main table still fits the window."""
    root = trial_root(tmp_path)
    build(TRIAL_SUITE, root, screenshot=False, say=quiet)
    assert CHROMIUM is not None
    with Chromium(CHROMIUM) as opened:
        opened.open((root / SHIPPED.name / PAGE_FILE).resolve().as_uri())
        headings = opened.evaluate(
            '[...document.querySelectorAll("#board-general th")].map((h) => h.dataset.key)'
        )
        assert "verification" in headings
        assert assert_fits(opened) == ["board-general"]
