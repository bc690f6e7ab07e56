"""index.html in a real browser: headless Chromium opens it from file:// and the tests read the
rendered page against leaderboard.json, sort it, and check its figures and its requests; that
the main table fits a 1,280 px window with the per-game scores a click away, the failed runs
are shown in the table, in a section and in the curves, the date at the top is the newest
entry's, a board still being scored says so and links its suite's other versions, a single
entry draws no pairwise figure, and a column that tells no entry apart is said, not shown."""

from __future__ import annotations

import json
import struct
from collections.abc import Iterator
from pathlib import Path

import pytest

from practice_bench.leaderboard.board_files import JSON_FILE, PAGE_FILE, SCREENSHOT_FILE
from practice_bench.leaderboard.browser import WIDTH, Chromium, find_chromium
from practice_bench.leaderboard.build import build
from practice_bench.leaderboard.columns import cell_text, columns, shown_columns
from practice_bench.leaderboard.page import sort_value
from practice_bench.leaderboard.standing import as_of

from .boards import HELD_OUT, MADE, make_board, suite_file
from .pages import assert_fits

CHROMIUM, CHROMIUM_NOTE = find_chromium()
# End to end (fresh processes, sandboxes, kernels, installs): `make test-integration`; CI runs it.
pytestmark = [pytest.mark.integration, pytest.mark.skipif(CHROMIUM is None, reason=CHROMIUM_NOTE)]

# Each table's rows as the page shows them: entry, and per cell its key, text and sort value.
ROWS = """
[...document.querySelectorAll("table.board")].map((table) => ({
  division: table.dataset.division,
  perGame: table.classList.contains("per-game"),
  rows: [...table.tBodies[0].rows].map((row) => ({
    entry: row.dataset.entry,
    cells: [...row.cells].map((cell) => [cell.dataset.key, cell.textContent, cell.dataset.value]),
  })),
}))
"""


@pytest.fixture(scope="module")
def board(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("page")
    suite = suite_file(folder)
    board = make_board(folder / "leaderboards", suite)
    build(str(suite), folder / "leaderboards", screenshot=True, say=lambda _: None)
    return board


@pytest.fixture(scope="module")
def browser(board: Path) -> Iterator[Chromium]:
    assert CHROMIUM is not None
    with Chromium(CHROMIUM) as opened:
        opened.open((board / PAGE_FILE).resolve().as_uri())
        yield opened


def entries_of(board: Path) -> list[dict]:
    return json.loads((board / JSON_FILE).read_text())["entries"]


def shown(browser: Chromium, division: str, per_game: bool = False) -> list[dict]:
    tables = {
        table["division"]: table["rows"]
        for table in browser.evaluate(ROWS)
        if table["perGame"] == per_game
    }
    return tables[division]


def test_every_row_and_number_is_leaderboard_json_s(board: Path, browser: Chromium) -> None:
    data = json.loads((board / JSON_FILE).read_text())
    entry_column = next(column for column in columns(data) if column.key == "entry")
    kept = {
        False: shown_columns(data, "main").columns,
        True: [entry_column, *shown_columns(data, "games").columns],
    }
    every = {column.key for column in columns(data) if column.place != "csv"}
    # Every column is on the page: in the main table, the per-game one, or said (below).
    assert every - {column.key for columns_ in kept.values() for column in columns_} == {
        "verification"
    }
    expected_rows = {row["entry"]: row for row in data["entries"]}
    checked = 0
    for per_game, table_columns in kept.items():
        tables = {
            table["division"]: table["rows"]
            for table in browser.evaluate(ROWS)
            if table["perGame"] == per_game
        }
        assert set(tables) == {"general", "open"}
        for division, names in data["divisions"].items():
            assert [row["entry"] for row in tables[division]] == names
        for rows in tables.values():
            for row in rows:
                source = expected_rows[row["entry"]]
                expected = [
                    [column.key, cell_text(column, source), sort_value(column, source)]
                    for column in table_columns
                ]
                assert row["cells"] == expected, row["entry"]
                checked += 1
    assert checked == 2 * len(data["entries"]) == 10
    # The sort values are the JSON's own numbers, not rounded copies of them.
    strong = next(row for row in shown(browser, "general") if row["entry"] == "strong_test")
    value = {key: sort for key, _, sort in strong["cells"]}["normalised_iqm"]
    assert float(value) == expected_rows["strong_test"]["aggregate"]["final"]["value"]


def click(browser: Chromium, division: str, key: str) -> None:
    browser.evaluate(f"document.querySelector('#board-{division} th[data-key=\"{key}\"]').click()")


def test_clicking_a_heading_sorts_the_rows(board: Path, browser: Chromium) -> None:
    ranked = json.loads((board / JSON_FILE).read_text())["divisions"]["general"]
    click(browser, "general", "entry")
    assert [row["entry"] for row in shown(browser, "general")] == sorted(ranked)
    click(browser, "general", "entry")
    assert [row["entry"] for row in shown(browser, "general")] == sorted(ranked, reverse=True)
    click(browser, "general", "normalised_iqm")  # numbers: lowest first, then highest first
    assert [row["entry"] for row in shown(browser, "general")] == ranked[::-1]
    click(browser, "general", "normalised_iqm")
    assert [row["entry"] for row in shown(browser, "general")] == ranked
    # match_only has no P(> match_only): sorted by it, its empty cell goes last either way.
    for _ in range(2):
        click(browser, "general", "p_over_match_only")
        assert shown(browser, "general")[-1]["entry"] == "match_only"
    state = browser.evaluate(
        '[...document.querySelectorAll("#board-general th")].map((h) => h.ariaSort)'
    )
    assert state.count("descending") == 1 and set(state) == {"none", "descending"}


def test_every_figure_has_loaded(board: Path, browser: Chromium) -> None:
    figures = json.loads((board / JSON_FILE).read_text())["figures"]
    images = browser.evaluate(
        '[...document.images].map((i) => [i.getAttribute("src"), i.complete, i.naturalWidth])'
    )
    assert [src for src, _, _ in images] == [figure["file"] for figure in figures]
    for src, complete, width in images:
        assert complete and width > 100, src


def test_no_request_leaves_the_machine(board: Path, browser: Chromium) -> None:
    requested = browser.requests()
    page = (board / PAGE_FILE).resolve().as_uri()
    figures = json.loads((board / JSON_FILE).read_text())["figures"]
    expected = [page] + [(board / figure["file"]).resolve().as_uri() for figure in figures]
    assert sorted(requested) == sorted(expected)
    assert all(url.startswith("file://") for url in requested)


def test_the_table_is_readable_without_javascript(board: Path) -> None:
    """The rows are HTML, not made by the script: with scripts off the page shows them all."""
    assert CHROMIUM is not None
    with Chromium(CHROMIUM) as opened:
        opened.call("Emulation.setScriptExecutionDisabled", {"value": True})
        opened.open((board / PAGE_FILE).resolve().as_uri())
        document = opened.call("DOM.getDocument", {"depth": 0})["root"]["nodeId"]
        rows = opened.call(
            "DOM.querySelectorAll",
            {"nodeId": document, "selector": "table.board:not(.per-game) tbody tr"},
        )["nodeIds"]
    assert len(rows) == len(entries_of(board))


def test_build_saves_a_screenshot_of_the_page(board: Path) -> None:
    png = (board / SCREENSHOT_FILE).read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", png[16:24])
    assert width == WIDTH and height > 1000


def test_the_main_table_fits_1280_px_and_per_game_scores_are_a_click_away(
    board: Path, browser: Chromium, tmp_path: Path
) -> None:
    data = json.loads((board / JSON_FILE).read_text())
    assert assert_fits(browser) == ["board-general", "board-open"]
    visible = 'document.querySelector("#games-general-table").checkVisibility()'
    assert browser.evaluate(visible) is False, "the per-game table waits behind its summary"
    browser.evaluate('document.querySelector("#games-general summary").click()')
    assert browser.evaluate(visible) is True
    first = shown(browser, "general", per_game=True)[0]
    cells = {key: text for key, text, _ in first["cells"]}
    source = next(row for row in data["entries"] if row["entry"] == first["entry"])
    for game in data["games"]:
        final = next(column for column in columns(data) if column.key == f"{game}_final")
        assert cells[f"{game}_final"] == cell_text(final, source)
    assert "games-general-table" in assert_fits(browser)
    browser.evaluate('document.querySelector("#games-general summary").click()')
    # A held-out column is one more in the main table, which still fits.
    suite = suite_file(tmp_path)
    held = make_board(tmp_path / "leaderboards", suite, held_out=HELD_OUT)
    build(str(suite), tmp_path / "leaderboards", screenshot=False, say=lambda _: None)
    assert CHROMIUM is not None
    with Chromium(CHROMIUM) as opened:
        opened.open((held / PAGE_FILE).resolve().as_uri())
        headings = opened.evaluate(
            '[...document.querySelectorAll("#board-general th")].map((h) => h.dataset.key)'
        )
        assert "held_out_iqm" in headings
        assert assert_fits(opened) == ["board-general", "board-open"]


FAILURES = """
[...document.querySelectorAll("#failed-runs + p + table.failures tbody tr")].map(
  (row) => [...row.cells].map((cell) => cell.textContent))
"""


def test_failed_runs_show_in_the_table_in_a_section_and_in_the_curves(
    board: Path, browser: Chromium
) -> None:
    general = {row["entry"]: row for row in shown(browser, "general")}
    cells = {key: text for key, text, _ in general["strong_test"]["cells"]}
    assert cells["failed_runs"] == "1"
    link = 'document.querySelector(\'tr[data-entry="strong_test"] td[data-key="failed_runs"] a\')'
    assert browser.evaluate(f"{link}.getAttribute('href')") == "#failed-runs"
    assert {key: text for key, text, _ in general["match_only"]["cells"]}["failed_runs"] == "0"
    assert browser.evaluate(FAILURES) == [
        ["strong_test", "pong", "4", "failed", "RuntimeError: boom"]
    ]
    caption = browser.evaluate(
        'document.querySelector("#figure-curves-pong figcaption").textContent'
    )
    assert caption.endswith("strong_test 4 of 5 seeds; 1 failed."), caption
    corridor = 'document.querySelector("#figure-curves-corridor figcaption").textContent'
    assert browser.evaluate(corridor) == "Learning curves: corridor"
    legend = (board / "figures" / "curves-pong.svg").read_text()  # its text, as comments
    assert "<!-- strong_test (4 of 5 seeds; 1 failed) -->" in legend
    assert "<!-- weak_test (5 seeds) -->" in legend


def test_the_date_at_the_top_is_the_newest_entry_s_scoring(board: Path, browser: Chromium) -> None:
    data = json.loads((board / JSON_FILE).read_text())
    top = browser.evaluate('document.querySelector("h1 + p").textContent')
    assert top == as_of(data)
    assert top == (
        "Scores as of 2026-01-05: the newest entry, strong_test, was scored "
        "2026-01-05T06:07:08+00:00."
    )
    assert MADE["strong_test"].scored == "2026-01-05T06:07:08+00:00"


def test_a_column_that_tells_no_entry_apart_is_said_not_shown(
    board: Path, browser: Chromium
) -> None:
    headings = browser.evaluate(
        '[...document.querySelectorAll("#board-general th")].map((h) => h.dataset.key)'
    )
    assert "verification" not in headings and "failed_runs" in headings
    said = browser.evaluate(
        '[...document.querySelectorAll("#left-out li")].map((li) => li.textContent)'
    )
    assert said == ["verification: the same for every entry, files verified; sandboxed."]
    assert browser.evaluate('document.querySelector("#banner")') is None  # nothing awaited


@pytest.fixture(scope="module")
def versions(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """Version 1 of the tests' suite built with every entry of MADE, then version 2 with
    match_only alone: the boards of both versions (the first closed, the second scoring)."""
    folder = tmp_path_factory.mktemp("versions")
    root = folder / "leaderboards"
    first = make_board(root, suite_file(folder, version=1))
    build(str(suite_file(folder, version=1)), root, screenshot=False, say=lambda _: None)
    second = make_board(root, suite_file(folder, version=2), {"match_only": MADE["match_only"]})
    build(str(suite_file(folder, version=2)), root, screenshot=True, say=lambda _: None)
    return first, second


def test_a_board_still_being_scored_says_so_and_links_its_versions(
    versions: tuple[Path, Path],
) -> None:
    first, second = versions
    assert CHROMIUM is not None
    with Chromium(CHROMIUM) as opened:
        opened.open((second / PAGE_FILE).resolve().as_uri())
        banner = opened.evaluate('document.querySelector("#banner").textContent')
        assert opened.evaluate('document.querySelector("#banner").dataset.state') == "scoring"
        assert "this board holds 1 entry on suite version 2, and 4 of the 5 entries of made-v1" in (
            banner
        )
        assert "(extra_matches, open_test, strong_test, weak_test)" in banner
        links = opened.evaluate(
            '[...document.querySelectorAll("#banner a, #versions a")].map((a) => a.href)'
        )
        assert links == [(first / PAGE_FILE).resolve().as_uri()] * 3
        nav = opened.evaluate('document.querySelector("#versions").textContent')
        assert nav == "Boards of suite made: made-v1 (closed) · made-v2 (current, this board)."
        opened.open(links[0])  # the link leads to the closed board, which links back
        assert opened.evaluate("document.title") == "Leaderboard made-v1"
        assert opened.evaluate('document.querySelector("#banner").dataset.state') == "closed"
        back = opened.evaluate('[...document.querySelectorAll("#banner a")].map((a) => a.href)')
        assert back == [(second / PAGE_FILE).resolve().as_uri()]


def test_a_single_entry_draws_no_pairwise_figure(versions: tuple[Path, Path]) -> None:
    _, second = versions
    data = json.loads((second / JSON_FILE).read_text())
    assert [Path(figure["file"]).name for figure in data["figures"]] == [
        "aggregate.svg",
        "curves-corridor.svg",
        "curves-pong.svg",
    ]
    assert not (second / "figures" / "improvement.svg").exists()
    assert CHROMIUM is not None
    with Chromium(CHROMIUM) as opened:
        opened.open((second / PAGE_FILE).resolve().as_uri())
        images = opened.evaluate('[...document.images].map((i) => i.getAttribute("src"))')
        assert "figures/improvement.svg" not in images and len(images) == 3
        said = opened.evaluate(
            '[...document.querySelectorAll("#left-out li")].map((li) => li.textContent)'
        )
    assert said == [
        "P(>\u00a0match_only): no entry but match_only itself is on this board to compare with it.",
        "P(>\u00a0extra_matches), equal env steps: no extra_matches entry is on this board to "
        "compare with.",
    ]
