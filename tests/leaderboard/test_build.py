"""practice-bench leaderboard build on made-up boards (tests/leaderboard/boards.py): what it
writes, that it writes the same bytes again, how it ranks, and what it refuses."""

from __future__ import annotations

import csv
import hashlib
import html
import io
import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from practice_bench import bootstrap
from practice_bench.leaderboard import ranking
from practice_bench.leaderboard.baselines import TRIAL_SUITE
from practice_bench.leaderboard.board_data import BuildError
from practice_bench.leaderboard.board_files import (
    CSV_FILE,
    JSON_FILE,
    PAGE_FILE,
    README_FILE,
    SCREENSHOT_FILE,
)
from practice_bench.leaderboard.build import build
from practice_bench.leaderboard.columns import shown_columns
from practice_bench.leaderboard.entry import ENTRY_FILE, MANIFEST_FILE, METRICS_FILE
from practice_bench.leaderboard.page import render_page
from practice_bench.leaderboard.standing import scoring_said, standing
from practice_bench.leaderboard.submission import LEADERBOARDS
from practice_bench.leaderboard.versions import ClosedLeaderboard
from practice_bench.suites import get_suite

from .boards import HELD_OUT, MADE, Made, make_board, make_entry, suite_file


def quiet(_: str) -> None:
    pass


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """The tests' board built once (no screenshot): the suite file and the board."""
    folder = tmp_path_factory.mktemp("built")
    suite = suite_file(folder)
    board = make_board(folder / "leaderboards", suite)
    build(str(suite), folder / "leaderboards", screenshot=False, say=quiet)
    return suite, board


def data_of(board: Path) -> dict:
    return json.loads((board / JSON_FILE).read_text())


def test_build_writes_the_tables_the_page_and_its_figures(built: tuple[Path, Path]) -> None:
    _, board = built
    for name in (JSON_FILE, CSV_FILE, README_FILE, PAGE_FILE):
        assert (board / name).is_file(), name
    data = data_of(board)
    assert [f["file"] for f in data["figures"]] == [
        "figures/aggregate.svg",
        "figures/improvement.svg",
        "figures/curves-corridor.svg",
        "figures/curves-pong.svg",
    ]
    for figure in data["figures"]:
        assert (board / figure["file"]).read_text().lstrip().startswith("<?xml")
    assert not (board / SCREENSHOT_FILE).exists()  # screenshot=False takes none


def test_a_rebuild_writes_the_same_bytes(built: tuple[Path, Path], tmp_path: Path) -> None:
    suite, board = built
    copy = tmp_path / "leaderboards"
    shutil.copytree(board.parent, copy)
    build(str(suite), copy, screenshot=False, say=quiet)
    for path in sorted(board.rglob("*")):
        if path.is_file():
            relative = path.relative_to(board)
            assert (copy / board.name / relative).read_bytes() == path.read_bytes(), relative


def test_committed_leaderboards_are_what_build_makes(tmp_path: Path) -> None:
    """Every committed file of every board of a shipped suite (the current version's and the
    closed ones', whose pages build makes again) is what build writes from a copy of the
    repository's leaderboards, byte for byte: the JSON, the tables, the page and its figures
    (edited by hand, or left unbuilt after a change, it is not). The screenshot is Chromium's
    and is left out."""
    committed = [
        path
        for path in sorted(LEADERBOARDS.glob(f"*-v*/{JSON_FILE}"))
        if not path.parent.name.startswith(f"{TRIAL_SUITE}-v")  # local trials, never published
    ]
    current = {
        suite["name"]
        for path in committed
        if (suite := json.loads(path.read_text())["suite"])["version"]
        == get_suite(suite["name"]).version
    }
    if not current:
        older = ", ".join(path.parent.name for path in committed) or "none"
        pytest.skip(f"no leaderboard of a shipped suite version is committed (older: {older})")
    copy = tmp_path / "leaderboards"
    shutil.copytree(LEADERBOARDS, copy, ignore=shutil.ignore_patterns(SCREENSHOT_FILE))
    checked = []
    for name in sorted(current):
        build(name, copy, screenshot=False, say=quiet)
        for path in committed:
            if json.loads(path.read_text())["suite"]["name"] != name:
                continue
            made = copy / path.parent.name
            theirs = sorted(p.relative_to(made) for p in made.rglob("*") if p.is_file())
            ours = sorted(
                p.relative_to(path.parent)
                for p in path.parent.rglob("*")
                if p.is_file() and p.name != SCREENSHOT_FILE
            )
            assert theirs == ours, f"{path.parent} holds other files than build writes"
            for relative in ours:
                if relative.parts[0] == "entries":
                    continue
                assert (made / relative).read_bytes() == (path.parent / relative).read_bytes(), (
                    f"{path.parent / relative} is not what build writes"
                )
                checked.append(relative)
    assert checked


def test_entries_are_ranked_in_bands_within_their_division(built: tuple[Path, Path]) -> None:
    data = data_of(built[1])
    assert data["divisions"] == {
        "general": ["strong_test", "extra_matches", "match_only", "weak_test"],
        "open": ["open_test"],
    }
    rows = {row["entry"]: row for row in data["entries"]}
    # extra_matches and match_only play alike (0.35, 0.3): their intervals overlap, one band.
    bands = {name: row["rank_band"] for name, row in rows.items()}
    assert bands == {
        "strong_test": 1,
        "extra_matches": 2,
        "match_only": 2,
        "weak_test": 3,
        "open_test": 1,
    }
    low, high = (
        rows["match_only"]["aggregate"]["final"],
        rows["extra_matches"]["aggregate"]["final"],
    )
    assert low["high"] >= high["low"]
    assert rows["strong_test"]["improvement"]["match_only"]["value"] > 0.8
    assert rows["match_only"]["improvement"]["match_only"] is None  # none over itself
    assert rows["weak_test"]["improvement"]["extra_matches"]["value"] < 0.2


def test_a_failed_run_counts_as_the_random_player(built: tuple[Path, Path]) -> None:
    data = data_of(built[1])
    strong = next(row for row in data["entries"] if row["entry"] == "strong_test")
    assert strong["runs"]["failed"] == 1 and strong["runs"]["total"] == 10
    (failure,) = strong["runs"]["failures"]
    assert failure == {
        "game": "pong",
        "seed": 4,
        "outcome": "failed",
        "error": "RuntimeError: boom",
    }
    assert strong["games"]["pong"]["failed"] == 1 and strong["games"]["pong"]["runs"] == 5
    # The aggregate is the IQM of all ten normalised runs, the failed one at 0 among them.
    expected = bootstrap.iqm(
        [
            [row["final_normalised"] for row in strong_runs(built, game)]
            for game in ("corridor", "pong")
        ]
    )
    assert strong["aggregate"]["final"]["value"] == pytest.approx(expected)
    readme = (built[1] / README_FILE).read_text()
    assert "* strong_test, pong seed 4: failed, RuntimeError: boom" in readme


def strong_runs(built: tuple[Path, Path], game: str) -> list[dict]:
    """strong_test's per-run scores, recomputed from its entry's files."""
    from practice_bench.leaderboard.entry import read_entry
    from practice_bench.suites import get_suite

    suite, board = built
    record, metrics = read_entry(board / "entries" / "strong_test")
    horizon = data_of(board)["scoring"]["horizon_env_steps"]
    table = ranking.run_table(record["runs"], metrics, get_suite(str(suite)), horizon)
    return table[table["game"] == game].to_dict("records")


def _iqm(values: list[float]) -> float:
    return bootstrap.iqm([values])


def test_the_auc_by_env_steps_spans_the_board_s_shortest_run(tmp_path: Path) -> None:
    """Two entries whose runs take different env steps (one practises 40 steps before each
    match): every run's AUC by env steps is taken over the first H env steps of its game, H the
    shortest run of either entry, not over its own."""
    from practice_bench.leaderboard.entry import read_entry

    suite = suite_file(tmp_path)
    entries = {"match_only": MADE["match_only"], "practising_test": Made(level=0.5)}
    board = make_board(tmp_path / "leaderboards", suite, entries)
    build(str(suite), tmp_path / "leaderboards", screenshot=False, say=quiet)
    data = data_of(board)
    rows = {row["entry"]: row for row in data["entries"]}
    runs = {name: read_entry(board / "entries" / name)[1] for name in entries}
    for game in ("corridor", "pong"):
        totals = {
            name: metrics[metrics["game"] == game].groupby("seed")["env_steps"].max()
            for name, metrics in runs.items()
        }
        span = int(min(total.min() for total in totals.values()))
        assert span == int(totals["match_only"].min()) < int(totals["practising_test"].min())
        assert data["scoring"]["horizon_env_steps"][game] == span
        for name, metrics in runs.items():
            mine, own = [], []
            for _, run in metrics[metrics["game"] == game].groupby("seed"):
                steps = run.sort_values("match")["env_steps"].to_numpy(dtype=float)
                returns = run.sort_values("match")["match_return"].to_numpy(dtype=float)
                until = np.diff(np.minimum(steps, span), prepend=0.0)
                mine.append(float((returns * until).sum() / span))
                own.append(float((returns * np.diff(steps, prepend=0.0)).sum() / steps[-1]))
            found = rows[name]["games"][game]["auc_env_steps"]["value"]
            assert found == pytest.approx(_iqm(mine))
            if name == "practising_test":  # its own span is longer: a figure of another span
                assert found != pytest.approx(_iqm(own), rel=1e-3)


def test_the_scoring_version_is_recorded_and_said(built: tuple[Path, Path]) -> None:
    board = built[1]
    scoring = data_of(board)["scoring"]
    assert scoring["version"] == ranking.SCORING_VERSION == 2
    assert scoring["definition"] == ranking.SCORING_DEFINITIONS[2]
    assert set(scoring["horizon_env_steps"]) == {"corridor", "pong"}
    said = (
        "Score definitions version 2: the AUC by env steps takes every run over its game's "
        "common horizon, the env steps of the shortest complete run of that game among all "
        "entries on the board (here, in env steps: corridor "
    )
    assert said in (board / README_FILE).read_text()
    page = (board / PAGE_FILE).read_text()
    assert f'<p class="note" id="scoring" data-version="2">{html.escape(said)}' in page
    assert "boards built now use version" not in page  # this board's version is the current
    # A game whose every run failed has no horizon: said, not printed as a number.
    data = data_of(board)
    data["scoring"]["horizon_env_steps"] = {"corridor": 1234, "pong": None}
    assert scoring_said(data).endswith(
        "(here, in env steps: corridor 1,234, pong none, every run failed)."
    )


def test_a_closed_board_keeps_its_figures_under_its_own_definitions(tmp_path: Path) -> None:
    """A board built before the versions were recorded (no "scoring" in its JSON) is version 1:
    once closed, its page and README.md show the figures its JSON holds and say so, while the
    current board is scored with the current version."""
    root = tmp_path / "leaderboards"
    first = make_board(root, suite_file(tmp_path, version=1), {"match_only": MADE["match_only"]})
    build(str(suite_file(tmp_path, version=1)), root, screenshot=False, say=quiet)
    data = data_of(first)
    del data["scoring"]
    # A figure no definition of today gives: the page must show the JSON's, not recompute it.
    old = {"value": 0.123, "low": 0.111, "high": 0.135}
    data["entries"][0]["aggregate"]["auc_env_steps"] = old
    (first / JSON_FILE).write_text(json.dumps(data, indent=2) + "\n")
    then = (first / JSON_FILE).read_bytes()
    second = make_board(root, suite_file(tmp_path, version=2), {"match_only": MADE["match_only"]})
    build(str(suite_file(tmp_path, version=2)), root, screenshot=False, say=quiet)
    assert (first / JSON_FILE).read_bytes() == then
    readme = (first / README_FILE).read_text()
    assert (
        "Score definitions version 1: the AUC by env steps takes every run over its own env "
        "steps. They are the definitions this board was built with, kept with its figures; "
        "boards built now use version 2: the AUC by env steps takes every run over its game's "
        "common horizon"
    ) in readme
    assert "| 0.123 [0.111, 0.135] |" in readme
    assert 'id="scoring" data-version="1">' in (first / PAGE_FILE).read_text()
    assert 'id="scoring" data-version="2">' in (second / PAGE_FILE).read_text()
    assert data_of(second)["scoring"]["version"] == 2
    data["scoring"] = {"version": 99, "definition": "of a later practice-bench"}
    (first / JSON_FILE).write_text(json.dumps(data))
    with pytest.raises(
        BuildError,
        match=r"update practice-bench to make closed board made-v1's page again: its "
        r"leaderboard\.json was scored with score definitions version 99, and this one knows "
        r"versions 1 to 2",
    ):
        build(str(suite_file(tmp_path, version=2)), root, screenshot=False, say=quiet)


def test_the_csv_and_the_markdown_hold_every_entry(built: tuple[Path, Path]) -> None:
    board = built[1]
    data = data_of(board)
    rows = list(csv.DictReader(io.StringIO((board / CSV_FILE).read_text())))
    assert [row["entry"] for row in rows] == [row["entry"] for row in data["entries"]]
    for row, entry in zip(rows, data["entries"], strict=True):
        final = entry["aggregate"]["final"]
        assert float(row["normalised_iqm"]) == final["value"]
        assert float(row["normalised_iqm_low"]) == final["low"]
        assert float(row["normalised_iqm_high"]) == final["high"]
        assert int(row["failed_runs"]) == entry["runs"]["failed"]
        assert row["entry_sha256"] == entry["provenance"]["entry_sha256"]
    assert {"pong_final", "corridor_final", "env_steps", "time_per_env_step"} <= set(rows[0])
    readme = (board / README_FILE).read_text()
    assert "## General division" in readme and "## Open division" in readme
    for entry in data["entries"]:
        assert f"| {entry['rank_band']} | {entry['entry']} |" in readme
        assert ranking.format_estimate(entry["aggregate"]["final"]) in readme
    assert "* verification: the same for every entry, files verified; sandboxed." in readme
    assert readme.splitlines()[2] == (
        "Scores as of 2026-01-05: the newest entry, strong_test, was scored "
        "2026-01-05T06:07:08+00:00."
    )
    assert "![interval plots" in readme and "(figures/curves-pong.svg)" in readme


def test_time_per_env_step_is_relative_to_match_only(built: tuple[Path, Path]) -> None:
    rows = {row["entry"]: row for row in data_of(built[1])["entries"]}
    assert rows["match_only"]["time_per_env_step_vs_match_only"] == pytest.approx(1.0)
    # The boards' runs take 0.001 x (1 + level) s per env step.
    assert rows["strong_test"]["time_per_env_step_vs_match_only"] == pytest.approx(1.9 / 1.3)


def test_a_write_up_cannot_script_or_fetch(built: tuple[Path, Path]) -> None:
    page = (built[1] / PAGE_FILE).read_text()
    assert "<script>document.title" not in page
    assert "&lt;script&gt;document.title" in page  # shown as text
    # An image becomes a link: nothing is fetched unless a reader follows it.
    assert '<img src="https://example.org/tracker.png"' not in page
    assert '<a href="https://example.org/tracker.png">a remote image</a>' in page
    assert all(src.startswith("figures/") for src in page.split('<img src="')[1:])
    assert page.count("<script>") == 1  # the page's own sorting script


@pytest.mark.parametrize(
    ("file", "edit", "message"),
    [
        (METRICS_FILE, "append", "metrics.parquet differs from its manifest"),
        (ENTRY_FILE, "rewrite", "entry.json differs from its manifest"),
    ],
)
def test_build_refuses_an_entry_that_fails_verify(
    tmp_path: Path, file: str, edit: str, message: str
) -> None:
    suite = suite_file(tmp_path)
    board = make_board(tmp_path / "leaderboards", suite, {"match_only": MADE["match_only"]})
    path = board / "entries" / "match_only" / file
    if edit == "append":
        path.write_bytes(path.read_bytes() + b"\0")
    else:
        path.write_text(path.read_text().replace('"a tester"', '"another tester"'))
    with pytest.raises(BuildError, match=f"build refused.*entry match_only: {message}"):
        build(str(suite), tmp_path / "leaderboards", screenshot=False, say=quiet)
    assert not (board / JSON_FILE).exists() and not (board / PAGE_FILE).exists()


def test_build_refuses_an_entry_of_another_suite_and_an_empty_board(tmp_path: Path) -> None:
    suite = suite_file(tmp_path)
    root = tmp_path / "leaderboards"
    with pytest.raises(BuildError, match="has no entries: score submissions into it first"):
        build(str(suite), root, screenshot=False, say=quiet)
    board = make_board(root, suite, {"match_only": MADE["match_only"]})
    (tmp_path / "other").mkdir()
    other = suite_file(tmp_path / "other")
    data = json.loads(other.read_text())
    data["seeds"] = [0, 1, 2, 3, 4]
    data["games"]["pong"]["schedule"]["matches"] = 9  # another digest, the same name and version
    other.write_text(json.dumps(data))
    with pytest.raises(
        BuildError,
        match=r"entry match_only was scored on suite made v1 \(digest \w+\), not on this",
    ):
        build(str(other), root, screenshot=False, say=quiet)
    assert not (board / JSON_FILE).exists()


def test_an_older_version_is_read_only(tmp_path: Path) -> None:
    root = tmp_path / "leaderboards"
    old = suite_file(tmp_path, version=1)
    make_board(root, old, {"match_only": MADE["match_only"]})
    (root / "made-v2").mkdir()
    with pytest.raises(ClosedLeaderboard, match="made-v1 is read-only: made-v2 is the current"):
        build(str(old), root, screenshot=False, say=quiet)


def test_the_held_out_column_appears_with_a_commitment(tmp_path: Path) -> None:
    suite = suite_file(tmp_path)
    entries = {"match_only": MADE["match_only"], "strong_test": MADE["strong_test"]}
    board = make_board(tmp_path / "leaderboards", suite, entries, held_out=HELD_OUT)
    build(str(suite), tmp_path / "leaderboards", screenshot=False, say=quiet)
    data = data_of(board)
    assert data["held_out"] == {
        "sha256": HELD_OUT.commitment(),
        "seeds": 3,
        "published": False,
    }
    strong = next(row for row in data["entries"] if row["entry"] == "strong_test")
    assert 0.5 < strong["held_out"]["final"]["value"] < 1.0
    assert strong["runs"]["held_out_failed"] == 0
    header = (board / CSV_FILE).read_text().splitlines()[0]
    assert "held_out_iqm" in header
    assert "held-out IQM" in (board / README_FILE).read_text()
    # The held-out rows stay out of the scoring seeds' scores: five runs per game, not eight.
    assert strong["games"]["pong"]["runs"] == 5


def test_an_entry_with_held_out_runs_needs_the_committed_list(tmp_path: Path) -> None:
    suite = suite_file(tmp_path)
    board = make_board(tmp_path / "leaderboards", suite, {"match_only": MADE["match_only"]})
    make_entry(tmp_path / "leaderboards", suite, "late_test", Made(), held_out=HELD_OUT)
    with pytest.raises(BuildError, match="entry late_test: its held-out runs were scored on"):
        build(str(suite), tmp_path / "leaderboards", screenshot=False, say=quiet)
    assert not (board / JSON_FILE).exists()


def test_the_pairwise_matrix_is_every_entry_against_every_other(built: tuple[Path, Path]) -> None:
    data = data_of(built[1])
    pairwise = data["pairwise"]
    names = pairwise["entries"]
    assert names == [row["entry"] for row in data["entries"]]
    matrix = pd.DataFrame(
        [[None if c is None else c["value"] for c in row] for row in pairwise["probability"]]
    )
    for i in range(len(names)):
        assert matrix.iloc[i, i] is None or pd.isna(matrix.iloc[i, i])
        for j in range(len(names)):
            if i != j:  # P(X > Y) + P(Y > X) = 1, ties counting half
                assert matrix.iloc[i, j] + matrix.iloc[j, i] == pytest.approx(1.0)


def test_a_column_that_tells_no_entry_apart_is_said_instead(built: tuple[Path, Path]) -> None:
    data = data_of(built[1])
    for row in data["entries"]:  # every entry but extra_matches itself loses every run to it
        if row["entry"] != "extra_matches":
            row["improvement"]["extra_matches"] = {"value": 0.0, "low": 0.0, "high": 0.0}
        row["aggregate"]["auc_matches"]["low"] = row["aggregate"]["auc_matches"]["value"]
        row["aggregate"]["auc_matches"]["high"] = row["aggregate"]["auc_matches"]["value"]
    main = shown_columns(data, "main")
    keys = [column.key for column in main.columns]
    assert "p_over_extra_matches" not in keys and "verification" not in keys
    assert main.left_out == [
        "P(>\u00a0extra_matches), equal env steps: the same for every entry, 0 [0, 0] (none for "
        "extra_matches).",
        "verification: the same for every entry, files verified; sandboxed.",
    ]
    # Points that differ between entries are kept, marked as intervals of no spread.
    assert "auc_matches_iqm" in keys and main.single_point == ["auc_matches_iqm"]
    page = render_page(data, {}, standing(built[1], data))
    assert 'data-key="auc_matches_iqm" data-type="number" aria-sort="none">AUC by matches, ' in page
    assert 'normalised IQM<span class="mark"> *</span></th>' in page
    assert '<p class="note" id="single-point">* Every interval in this column is a single' in page
    assert "<li>verification: the same for every entry, files verified; sandboxed.</li>" in page
    assert "corridor_final" in [column.key for column in shown_columns(data, "games").columns]
    # One entry alone: its values are kept however they read, a column without any is said.
    data["entries"] = [row for row in data["entries"] if row["entry"] == "match_only"]
    alone = shown_columns(data, "main")
    assert "verification" in [column.key for column in alone.columns]
    assert alone.left_out == [
        "P(>\u00a0match_only): no entry but match_only itself is on this board to compare with it."
    ]


def test_time_per_env_step_compares_runs_of_one_machine(tmp_path: Path) -> None:
    suite = suite_file(tmp_path)
    entries = {
        "match_only": MADE["match_only"],
        "elsewhere_test": Made(level=0.5, machine="another CPU"),
        "here_test": Made(level=0.5),
    }
    board = make_board(tmp_path / "leaderboards", suite, entries)
    build(str(suite), tmp_path / "leaderboards", screenshot=False, say=quiet)
    rows = {row["entry"]: row for row in data_of(board)["entries"]}
    assert rows["elsewhere_test"]["time_per_env_step_vs_match_only"] is None
    assert rows["here_test"]["time_per_env_step_vs_match_only"] == pytest.approx(1.5 / 1.3)


def test_a_suite_s_boards_link_each_other_and_a_closed_one_is_remade_from_its_json(
    tmp_path: Path,
) -> None:
    root = tmp_path / "leaderboards"
    first = make_board(root, suite_file(tmp_path, version=1))
    build(str(suite_file(tmp_path, version=1)), root, screenshot=False, say=quiet)
    scores_then = (first / JSON_FILE).read_bytes()
    assert standing(first, data_of(first))["closed"] is False
    (root / "submissions" / "weak_test" / "README.md").write_text("# weak_test, rewritten\n")
    second = make_board(root, suite_file(tmp_path, version=2), {"match_only": MADE["match_only"]})
    said: list[str] = []
    build(str(suite_file(tmp_path, version=2)), root, screenshot=False, say=said.append)
    assert said[-1] == (
        "made closed board made-v1's leaderboard.csv, README.md, index.html, figures/ (4) "
        "again, from its leaderboard.json as it was"
    )
    assert (first / JSON_FILE).read_bytes() == scores_then  # its scores stay as they were
    new = (second / README_FILE).read_text()
    assert "Boards of suite `made`: [made-v1](../made-v1/README.md) (closed) · **made-v2** " in new
    assert (
        "> **Still being scored: this board holds 1 entry on suite version 2, and 4 of the 5 "
        "entries of [made-v1](../made-v1/README.md) await re-scoring here (extra_matches, "
        "open_test, strong_test, weak_test)"
    ) in new
    assert [Path(f["file"]).name for f in data_of(second)["figures"]] == [
        "aggregate.svg",
        "curves-corridor.svg",
        "curves-pong.svg",
    ]  # one entry: no pairwise figure
    old = (first / README_FILE).read_text()
    assert "> **Closed: scores on suite made version 1" in old
    assert "The current board is [made-v2](../made-v2/README.md).**" in old
    page = (first / PAGE_FILE).read_text()
    assert page.count("write-up has changed since this entry was scored") == 1  # weak_test's
    # A withdrawn submission awaits nothing: its entry stays on the closed board alone.
    shutil.rmtree(root / "submissions" / "open_test")
    assert standing(second, data_of(second))["awaiting"] == [
        "extra_matches",
        "strong_test",
        "weak_test",
    ]
    # The closed board's page is made from the entries its leaderboard.json was built from.
    entry = first / "entries" / "strong_test"
    record = json.loads((entry / ENTRY_FILE).read_text())
    record["seconds"] = 2.0
    (entry / ENTRY_FILE).write_text(json.dumps(record))
    manifest = json.loads((entry / MANIFEST_FILE).read_text())
    manifest["files"][ENTRY_FILE] = hashlib.sha256((entry / ENTRY_FILE).read_bytes()).hexdigest()
    (entry / MANIFEST_FILE).write_text(json.dumps(manifest))
    with pytest.raises(BuildError, match="closed board made-v1: entry strong_test is not the one"):
        build(str(suite_file(tmp_path, version=2)), root, screenshot=False, say=quiet)
