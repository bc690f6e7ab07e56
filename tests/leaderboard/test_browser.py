"""index.html in a real browser: headless Chromium opens it from file:// and the tests read the
rendered page against leaderboard.json, sort it, and check its figures and its requests."""

from __future__ import annotations

import json
import struct
from collections.abc import Iterator
from pathlib import Path

import pytest

from practice_bench.leaderboard.browser import WIDTH, Chromium, find_chromium
from practice_bench.leaderboard.build import (
    JSON_FILE,
    PAGE_FILE,
    SCREENSHOT_FILE,
    build,
    cell_text,
    columns,
)
from practice_bench.leaderboard.page import sort_value

from .boards import make_board, suite_file

CHROMIUM, CHROMIUM_NOTE = find_chromium()
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason=CHROMIUM_NOTE)

# Each table's rows as the page shows them: entry, and per cell its key, text and sort value.
ROWS = """
[...document.querySelectorAll("table.board")].map((table) => ({
  division: table.dataset.division,
  rows: [...table.tBodies[0].rows].map((row) => ({
    entry: row.dataset.entry,
    cells: [...row.cells].map((cell) => [cell.dataset.key, cell.innerText, cell.dataset.value]),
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


def shown(browser: Chromium, division: str) -> list[dict]:
    tables = {table["division"]: table["rows"] for table in browser.evaluate(ROWS)}
    return tables[division]


def test_every_row_and_number_is_leaderboard_json_s(board: Path, browser: Chromium) -> None:
    data = json.loads((board / JSON_FILE).read_text())
    table_columns = columns(data)
    tables = {table["division"]: table["rows"] for table in browser.evaluate(ROWS)}
    assert set(tables) == {"general", "open"}
    for division, names in data["divisions"].items():
        assert [row["entry"] for row in tables[division]] == names
    expected_rows = {row["entry"]: row for row in data["entries"]}
    checked = 0
    for rows in tables.values():
        for row in rows:
            source = expected_rows[row["entry"]]
            expected = [
                [column.key, cell_text(column, source), sort_value(column, source)]
                for column in table_columns
            ]
            assert row["cells"] == expected, row["entry"]
            checked += 1
    assert checked == len(data["entries"]) == 5
    # The sort values are the JSON's own numbers, not rounded copies of them.
    strong = next(row for row in tables["general"] if row["entry"] == "strong_test")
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
            "DOM.querySelectorAll", {"nodeId": document, "selector": "table.board tbody tr"}
        )["nodeIds"]
    assert len(rows) == len(entries_of(board))


def test_build_saves_a_screenshot_of_the_page(board: Path) -> None:
    png = (board / SCREENSHOT_FILE).read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", png[16:24])
    assert width == WIDTH and height > 1000
