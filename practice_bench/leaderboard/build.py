"""The published leaderboard, generated from verified entries only.

``practice-bench leaderboard build [--suite quick]`` checks every entry of the suite's current
leaderboard with verify's file checks (and refuses to build if any fails), scores them
(leaderboard/board_data.py, leaderboard/ranking.py) and writes into the leaderboard's folder:

* ``leaderboard.json``: the source of truth, generated, never edited by hand; it holds nothing
  that changes from one build to the next (no build time), so a rebuild of the same entries
  gives the same file;
* ``leaderboard.csv`` and ``README.md``: the table, one row per entry (a Markdown table per
  division);
* ``index.html`` with ``figures/``: the static page (leaderboard/page.py), and
  ``screenshot.png``, the page as headless Chromium renders it, where Chromium is installed.

The page and README.md say where the board stands among the suite's versions
(``standing.standing``):
every version's board is linked; a board with a newer version is *closed*; the current board
is *still being scored* while an entry of the previous version's board has a submission under
``<root>/submissions`` but no entry on it yet (the entries awaiting re-scoring are named). After
the current board, the page, tables and figures of each closed board of the suite are made again
from its own ``leaderboard.json``, which stays as it was (its scores are of a suite version no
longer shipped), so that every version links the others. Their date is the newest entry's
scoring time, taken from the entries: never the clock, so a fresh clone builds the same bytes.

leaderboard.json records under ``scoring`` the version of the score definitions it was built
with (ranking.SCORING_VERSION) and each game's common horizon, and the page and README.md say
which definitions the board's figures follow (``standing.scoring_said``). The current board is
scored with the current version at every build; a closed board keeps its JSON's figures under the
version they were computed with (version 1 where its JSON records none, as before the versions
were recorded).

A suite with baselines shipped under ``leaderboards/baselines/`` (leaderboard/baselines.py: the
built-in methods on the smoke suite) gets them added to its board first, each where no entry of
its name is there, and only where it passes verify's file checks there like any entry.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from practice_bench.results import atomic_write
from practice_bench.suites import get_suite

from . import ranking
from .baselines import BASELINES, add_baselines, shipped_manifests
from .board_data import BuildError, leaderboard_data
from .board_files import (
    CSV_FILE,
    FIGURES,
    FORMAT,
    JSON_FILE,
    PAGE_FILE,
    README_FILE,
    SCREENSHOT_FILE,
)
from .entry import MANIFEST_FILE, EntryError, entry_folders, read_entry, sha256
from .heldout import PUBLISHED_FILE, scoring_rows
from .standing import scoring_of, standing
from .submission import LEADERBOARDS
from .tables import to_csv, to_markdown
from .verify import check_board, check_files
from .versions import board_versions, check_writable


def _write_text(path: Path, text: str) -> None:
    atomic_write(path, lambda temporary: temporary.write_text(text))


def _curves(entries: Mapping[str, tuple[Path, dict[str, Any], pd.DataFrame]]) -> pd.DataFrame:
    """Every entry's scoring-seed metrics, the entry's name as the method (plots' shape)."""
    frames = []
    for name, (_, _, metrics) in entries.items():
        rows = scoring_rows(metrics)
        if len(rows):
            frames.append(rows.assign(method=name))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


WRITEUP_BYTES = 1 << 20


def read_writeup(path: Path) -> str:
    """A submission's README.md, a regular file of its own (never a link to another file) of
    at most WRITEUP_BYTES, as UTF-8."""
    import stat

    info = path.lstat()
    if not stat.S_ISREG(info.st_mode) or info.st_size > WRITEUP_BYTES:
        raise BuildError(f"build refused: {path} is not a regular file of at most 1 MB")
    try:
        return path.read_bytes().decode("utf-8")
    except UnicodeDecodeError:
        raise BuildError(f"build refused: {path} is not UTF-8") from None


def _write_pages(
    board: Path,
    data: Mapping[str, Any],
    writeups: Mapping[str, str | None],
    chromium: str | None,
) -> list[str]:
    """The CSV, README.md, the page and (with ``chromium``) its screenshot, from ``data`` with
    its figures drawn; the files written."""
    from .page import write_page

    where = standing(board, data)
    _write_text(board / CSV_FILE, to_csv(data))
    _write_text(board / README_FILE, to_markdown(data, data["figures"], where))
    page = write_page(board / PAGE_FILE, data, writeups, where)
    written = [CSV_FILE, README_FILE, PAGE_FILE, f"{FIGURES}/ ({len(data['figures'])})"]
    if chromium is None:
        (board / SCREENSHOT_FILE).unlink(missing_ok=True)  # never one of another build's page
    else:
        from .browser import screenshot as take

        take(chromium, page, board / SCREENSHOT_FILE)
        written.append(SCREENSHOT_FILE)
    return written


def remake_closed(board: Path, chromium: str | None) -> list[str]:
    """A closed board's page, tables and figures made again from its own leaderboard.json (left
    as it was) and its entries' metrics, each entry checked against its manifest and against
    the digest leaderboard.json gives it; the files written. A write-up is shown only while the
    submission's README.md is still the one scored."""
    from .figures import draw_figures

    data = json.loads((board / JSON_FILE).read_text())
    if data.get("format") != FORMAT:
        raise BuildError(
            f"{board / JSON_FILE} is of format {data.get('format')}, not {FORMAT}: this "
            "version of practice-bench cannot make its page again"
        )
    version = scoring_of(data)["version"]
    if version not in ranking.SCORING_DEFINITIONS:
        raise BuildError(
            f"update practice-bench to make closed board {board.name}'s page again: its "
            f"{JSON_FILE} was scored with score definitions version {version}, and this one "
            f"knows versions 1 to {ranking.SCORING_VERSION}"
        )
    entries = {}
    for row in data["entries"]:
        folder = board / "entries" / row["entry"]
        try:
            record, metrics = read_entry(folder)
        except EntryError as error:
            raise BuildError(f"closed board {board.name}: {error}") from None
        if sha256(folder / MANIFEST_FILE) != row["provenance"]["entry_sha256"]:
            raise BuildError(
                f"closed board {board.name}: entry {row['entry']} is not the one its "
                f"{JSON_FILE} was built from (its {MANIFEST_FILE} differs)"
            )
        entries[row["entry"]] = (folder, record, metrics)
    if data["held_out"] is not None:  # published once the version closed, after its last build
        data["held_out"]["published"] = (board / PUBLISHED_FILE).is_file()
    data["figures"] = draw_figures(board / FIGURES, data, _curves(entries))
    writeups: dict[str, str | None] = {}
    for row in data["entries"]:
        path = board.parent / "submissions" / row["entry"] / "README.md"
        scored = row["provenance"]["files"].get("README.md")
        same = path.is_file() and not path.is_symlink() and sha256(path) == scored
        writeups[row["entry"]] = read_writeup(path) if same else None
    return _write_pages(board, data, writeups, chromium)


def build(
    suite_name: str = "quick",
    root: Path = LEADERBOARDS,
    screenshot: bool | None = None,
    say: Callable[[str], None] = print,
    baselines: Path = BASELINES,
) -> Path:
    """Build the suite's current leaderboard and make its closed ones' pages again (module
    docstring); its folder. ``screenshot``: True needs Chromium, False takes none, None takes
    one where Chromium is installed. ``baselines``: the shipped baselines' folder."""
    from .browser import find_chromium
    from .figures import draw_figures

    suite = get_suite(suite_name)
    board = check_writable(root, suite)
    chromium, note = find_chromium()
    if screenshot and chromium is None:
        raise BuildError(f"--screenshot needs Chromium: {note}")
    if screenshot is False:
        chromium = None
    elif chromium is None:
        say(f"no screenshot: {note}")
    add_baselines(board, baselines, say)
    folders = entry_folders(board)
    if not folders:
        raise BuildError(f"{board} has no entries: score submissions into it first")
    check_board(board)
    entries = {}
    for folder in folders:
        try:
            record, metrics = check_files(folder)
        except EntryError as error:
            raise BuildError(
                f"build refused, an entry fails verify's file checks: {error}"
            ) from None
        if record.get("sandboxed") is not True:
            raise BuildError(
                f"build refused: entry {folder.name} was scored without the sandbox (a local "
                "trial with --unsandboxed); score it sandboxed to publish it"
            )
        if record["suite"] != suite.identity():
            theirs, ours = record["suite"], suite.identity()
            raise BuildError(
                f"build refused: entry {folder.name} was scored on suite {theirs.get('name')} "
                f"v{theirs.get('version')} (digest {theirs.get('digest')}), not on this "
                f"leaderboard's {ours['name']} v{ours['version']} (digest {ours['digest']})"
            )
        entries[folder.name] = (folder, record, metrics)
    data = leaderboard_data(board, suite, entries, shipped_manifests(baselines, board.name))
    data["figures"] = draw_figures(board / FIGURES, data, _curves(entries))
    _write_text(board / JSON_FILE, json.dumps(data, indent=2, sort_keys=False) + "\n")
    submissions = board.parent / "submissions"
    writeups: dict[str, str | None] = {
        name: read_writeup(submissions / name / "README.md") for name in entries
    }
    written = [JSON_FILE, *_write_pages(board, data, writeups, chromium)]
    say(
        f"built {board.name} from {len(entries)} verified entries "
        f"({', '.join(f'{d}: {len(n)}' for d, n in data['divisions'].items())}): "
        f"wrote {', '.join(written)} in {board}"
    )
    for version in board_versions(root, suite.name):
        closed = root / f"{suite.name}-v{version}"
        if version < suite.version and (closed / JSON_FILE).is_file():
            again = remake_closed(closed, chromium)
            say(
                f"made closed board {closed.name}'s {', '.join(again)} again, from its "
                f"{JSON_FILE} as it was"
            )
    return board
