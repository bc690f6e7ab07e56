"""The published leaderboard, generated from verified entries only.

``practice-bench leaderboard build [--suite quick]`` checks every entry of the suite's current
leaderboard with verify's file checks (and refuses to build if any fails), scores them
(leaderboard/scores.py) and writes into the leaderboard's folder:

* ``leaderboard.json``: the source of truth, generated, never edited by hand; it holds nothing
  that changes from one build to the next (no build time), so a rebuild of the same entries
  gives the same file;
* ``leaderboard.csv`` and ``README.md``: the table, one row per entry (a Markdown table per
  division);
* ``index.html`` with ``figures/``: the static page (leaderboard/page.py), and
  ``screenshot.png``, the page as headless Chromium renders it, where Chromium is installed.

The page and README.md say where the board stands among the suite's versions (``standing``):
every version's board is linked; a board with a newer version is *closed*; the current board
is *still being scored* while an entry of the previous version's board has a submission under
``<root>/submissions`` but no entry on it yet (the entries awaiting re-scoring are named). After
the current board, the page, tables and figures of each closed board of the suite are made again
from its own ``leaderboard.json``, which stays as it was (its scores are of a suite version no
longer shipped), so that every version links the others. Their date is the newest entry's
scoring time, taken from the entries: never the clock, so a fresh clone builds the same bytes.

leaderboard.json records under ``scoring`` the version of the score definitions it was built
with (scores.SCORING_VERSION) and each game's common horizon, and the page and README.md say
which definitions the board's figures follow (``scoring_said``). The current board is scored
with the current version at every build; a closed board keeps its JSON's figures under the
version they were computed with (version 1 where its JSON records none, as before the versions
were recorded).

A suite with baselines shipped under ``leaderboards/baselines/`` (leaderboard/baselines.py: the
built-in methods on the smoke suite) gets them added to its board first, each where no entry of
its name is there, and only where it passes verify's file checks there like any entry.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

import pandas as pd

from practice_bench.results import atomic_write
from practice_bench.suites import Suite, get_suite

from . import scores
from .baselines import BASELINES, add_baselines, shipped_manifests
from .entry import MANIFEST_FILE, EntryError, entry_folders, read_entry, sha256
from .heldout import PUBLISHED_FILE, held_out_rows, read_commitment, scoring_rows
from .machine import same_machine
from .submission import LEADERBOARDS
from .verify import check_board, check_files
from .versions import board_versions, check_writable

# leaderboard.json's layout, bumped when a key changes meaning; what the scores mean is versioned
# apart, under "scoring", so a closed board of an older definition is still read.
FORMAT = 1
JSON_FILE, CSV_FILE, README_FILE = "leaderboard.json", "leaderboard.csv", "README.md"
PAGE_FILE, SCREENSHOT_FILE, FIGURES = "index.html", "screenshot.png", "figures"


class BuildError(ValueError):
    """A leaderboard that cannot be built as it is; the message names the folder or entry."""


@dataclass(frozen=True)
class Column:
    """A column of the table: its key in the CSV, its heading and how a cell is read.

    ``kind`` is "estimate" (a point estimate with its interval), "number" or "text". ``place``
    is where the page and README.md show it: "main" (the table), "games" (the per-game table a
    click away) or "csv" (the CSV alone). A ``pinned`` column is shown even where it says the
    same for every entry; ``absent`` says why no entry has a value in it."""

    key: str
    title: str
    kind: str
    value: Callable[[Mapping[str, Any]], Any]
    show: Callable[[Any], str] = str
    place: str = "main"
    pinned: bool = False
    absent: str = "no entry has one"


@dataclass(frozen=True)
class Shown:
    """What a table shows of its columns (``shown_columns``): the columns kept, a sentence for
    each one left out, and the keys of the kept estimates whose every interval is one point."""

    columns: list[Column]
    left_out: list[str]
    single_point: list[str]


def submission_digest(files: Mapping[str, str]) -> str:
    """One SHA-256 for a submission: of its files' names and SHA-256, sorted, as JSON."""
    text = json.dumps(dict(sorted(files.items())), separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def _json_safe(value: Any) -> Any:
    """Floats that JSON can hold: NaN (no data) becomes None."""
    if isinstance(value, float) and value != value:
        return None
    if isinstance(value, dict):
        return {key: _json_safe(item) for key, item in value.items()}
    if isinstance(value, list):
        return [_json_safe(item) for item in value]
    return value


def _provenance(folder: Path, record: Mapping[str, Any]) -> dict[str, Any]:
    versions, machine = record.get("versions", {}), record.get("machine", {})
    return {
        "submission_sha256": submission_digest(record["submission"]["files"]),
        "files": dict(sorted(record["submission"]["files"].items())),
        "method_sha256": record.get("method_source", {}).get("sha256"),
        "entry_sha256": hashlib.sha256((folder / MANIFEST_FILE).read_bytes()).hexdigest(),
        "commit": versions.get("git_commit"),
        "dirty": versions.get("git_dirty"),
        "source_digest": versions.get("source_digest"),
        "practice_bench": versions.get("practice_bench"),
        "versions": {k: v for k, v in sorted(versions.items()) if k not in ("git_commit",)},
        "machine": {
            key: machine.get(key)
            for key in ("cpu_model", "cores", "architecture", "torch", "torch_capability")
        }
        | {"torch_threads": machine.get("torch_threads")},
        "sandboxed": bool(record.get("sandboxed")),
        "sandbox": record.get("sandbox"),
        "scored": record.get("scored"),
        "seconds": record.get("seconds"),
        "limits": record.get("limits"),
    }


def _failures(runs: Sequence[Mapping[str, Any]], key: str) -> list[dict[str, Any]]:
    return [
        {"game": run["game"], key: run[key], "outcome": run["outcome"], "error": run["error"]}
        for run in runs
        if run["outcome"] != "complete"
    ]


def leaderboard_data(
    board: Path,
    suite: Suite,
    entries: Mapping[str, tuple[Path, dict[str, Any], pd.DataFrame]],
    shipped: Mapping[str, str] | None = None,
) -> dict[str, Any]:
    """leaderboard.json's content from checked entries (name -> folder, record, metrics);
    ``shipped``: the entry digest of each baseline shipped with practice-bench, which an entry
    of that name and digest is said to be."""
    shipped = shipped or {}
    games = list(suite.games)
    bounds = scores.anchors(suite)
    scored = {name: (record["runs"], scoring_rows(m)) for name, (_, record, m) in entries.items()}
    held = {
        name: (record["held_out"]["runs"], held_out_rows(m))
        for name, (_, record, m) in entries.items()
        if "held_out" in record
    }
    # The runs compared are every entry's on the board: one span per game for all of them.
    horizon, hidden_horizon = scores.horizons(scored), scores.horizons(held, "index")
    tables = {
        name: scores.run_table(runs, metrics, suite, horizon)
        for name, (runs, metrics) in scored.items()
    }
    hidden = {
        name: scores.run_table(runs, metrics, suite, hidden_horizon, "index")
        for name, (runs, metrics) in held.items()
    }
    reference = tables.get(scores.REFERENCE)
    reference_machine = (
        entries[scores.REFERENCE][1].get("machine") if scores.REFERENCE in entries else None
    )
    rows: dict[str, dict[str, Any]] = {}
    for name, (folder, record, _) in entries.items():
        table = tables[name]
        # Times compare only between runs on the same machine (a shipped baseline's is not).
        timed_alike = reference_machine is not None and same_machine(
            record.get("machine", {}), reference_machine
        )
        provenance = _provenance(folder, record)
        verification = "files verified" + (
            "; sandboxed" if record.get("sandboxed") else "; NOT sandboxed"
        )
        if shipped.get(name) == provenance["entry_sha256"]:
            verification += "; a baseline shipped with practice-bench"
        row: dict[str, Any] = {
            "entry": name,
            "division": record["division"],
            "method": record["submission"]["method"],
            "aggregate": {
                score: scores.aggregate(table, f"{score}_normalised", games)
                for score in scores.SCORES
            },
            "improvement": {
                other: (
                    scores.improvement(table, tables[other], f"{score}_normalised", games)
                    if other in tables and other != name
                    else None
                )
                for other, score in scores.IMPROVEMENT.items()
            },
            "held_out": (
                {"final": scores.aggregate(hidden[name], "final_normalised", games)}
                if name in hidden
                else None
            ),
            "games": {game: scores.per_game(table, game) for game in games},
            "runs": {
                "total": len(table),
                "failed": int((table["outcome"] != "complete").sum()),
                "failures": _failures(record["runs"], "seed"),
                "held_out_failed": (
                    len(_failures(record["held_out"]["runs"], "index")) if name in hidden else None
                ),
            },
            "env_steps": int(table["env_steps"].sum()),
            "time_per_env_step_vs_match_only": (
                scores.time_per_env_step(table, reference, games) if timed_alike else None
            ),
            "peak_rss_mb": (
                float(table["peak_rss_mb"].dropna().max())
                if table["peak_rss_mb"].notna().any()
                else None
            ),
            "verification": verification,
            "provenance": provenance,
            "submission": {
                key: record["submission"].get(key)
                for key in ("authors", "contact", "license", "description", "link")
            }
            | {
                "options": record.get("options"),
                "tuning_seeds": record["submission"].get("tuning_seeds"),
            },
        }
        rows[name] = row
    unknown = sorted({row["division"] for row in rows.values()} - set(scores.DIVISIONS))
    if unknown:
        raise BuildError(f"divisions {unknown} are not {list(scores.DIVISIONS)}")
    finals = {name: row["aggregate"]["final"] for name, row in rows.items()}
    divisions = scores.ranked({name: row["division"] for name, row in rows.items()}, finals)
    order = [name for division in scores.DIVISIONS for name in divisions[division]]
    for names in divisions.values():
        bands = scores.rank_bands({name: finals[name] for name in names})
        for position, name in enumerate(names, 1):
            rows[name]["rank_band"] = bands[name]
            rows[name]["position"] = position
    commitment = read_commitment(board)
    data = {
        "format": FORMAT,
        "leaderboard": board.name,
        "suite": suite.identity(),
        "scoring": {
            "version": scores.SCORING_VERSION,
            "definition": scores.SCORING_DEFINITIONS[scores.SCORING_VERSION],
            "horizon_env_steps": {
                game: int(horizon[game]) if game in horizon else None for game in games
            },
        },
        "statistics": {
            "scores": dict(scores.SCORE_NAMES),
            "final_fraction": 0.1,
            "statistic": "interquartile mean (25 % trimmed mean) over seeds; games as strata",
            "interval": "percentile stratified bootstrap",
            "confidence": scores.CONFIDENCE,
            "replicates": scores.REPLICATES,
            "seed": scores.BOOTSTRAP_SEED,
            "normalised": "(score - random_score) / (reference_score - random_score)",
            "failed_run": "scores as the random player (random_score, 0 normalised)",
            "improvement": {
                other: f"{score}_normalised" for other, score in scores.IMPROVEMENT.items()
            },
            "rank_bands": "entries whose aggregate final-score intervals overlap share a band",
        },
        "games": {
            game: {
                "match_env": entry.schedule.match_env.game,
                "matches": entry.schedule.matches,
                "random_score": bounds[game][0],
                "reference_score": bounds[game][1],
            }
            for game, entry in suite.games.items()
        },
        "seeds": list(suite.seeds),
        "held_out": (
            {
                "sha256": commitment["sha256"],
                "seeds": commitment["seeds"],
                "published": (board / PUBLISHED_FILE).is_file(),
            }
            if commitment
            else None
        ),
        "divisions": divisions,
        "entries": [rows[name] for name in order],
        "pairwise": {
            "score": "final_normalised",
            "entries": order,
            "probability": scores.pairwise(tables, order, games),
        },
    }
    return _json_safe(data)


def scoring_of(data: Mapping[str, Any]) -> dict[str, Any]:
    """The score definitions a board's figures follow: as its leaderboard.json records them, or
    version 1 where it records none (built before the versions were recorded)."""
    recorded = data.get("scoring")
    if recorded is None:
        return {
            "version": 1,
            "definition": scores.SCORING_DEFINITIONS[1],
            "horizon_env_steps": None,
        }
    return dict(recorded)


def scoring_said(data: Mapping[str, Any]) -> str:
    """Which score definitions the board's figures follow, in a sentence or two for the page and
    README.md: the version, what it says, each game's horizon, and the current version where the
    board's is older."""
    scoring = scoring_of(data)
    text = f"Score definitions version {scoring['version']}: {scoring['definition']}"
    steps = scoring.get("horizon_env_steps")
    if steps:
        spans = ", ".join(
            f"{game} none, every run failed" if n is None else f"{game} {n:,}"
            for game, n in steps.items()
        )
        text += f" (here, in env steps: {spans})"
    text += "."
    if scoring["version"] != scores.SCORING_VERSION:
        current = scores.SCORING_VERSION
        text += (
            f" They are the definitions this board was built with, kept with its figures; boards "
            f"built now use version {current}: {scores.SCORING_DEFINITIONS[current]}."
        )
    return text


def _compared_with(data: Mapping[str, Any], other: str) -> str:
    """Why no entry has a P(> ``other``): there is no other entry, or no entry ``other``."""
    names = [row["entry"] for row in data["entries"]]
    if other in names:
        return f"no entry but {other} itself is on this board to compare with it"
    return f"no {other} entry is on this board to compare with"


def _game_final(game: str) -> Callable[[Mapping[str, Any]], Any]:
    return lambda row: row["games"][game]["final"]


def columns(data: Mapping[str, Any]) -> list[Column]:
    """The table's columns (README.md, leaderboard.csv and index.html share them)."""
    est = scores.format_estimate
    runs = len(data["games"]) * len(data["seeds"])
    found = [
        Column("rank_band", "band", "number", lambda r: r["rank_band"], pinned=True),
        Column("entry", "entry", "text", lambda r: r["entry"], pinned=True),
        Column("division", "division", "text", lambda r: r["division"], place="csv"),
        Column(
            "normalised_iqm",
            "normalised IQM",
            "estimate",
            lambda r: r["aggregate"]["final"],
            est,
            pinned=True,
        ),
        Column(
            "p_over_match_only",
            "P(>\u00a0match_only)",
            "estimate",
            lambda r: r["improvement"][scores.REFERENCE],
            est,
            absent=_compared_with(data, scores.REFERENCE),
        ),
        Column(
            "p_over_extra_matches",
            "P(>\u00a0extra_matches), equal env steps",
            "estimate",
            lambda r: r["improvement"][scores.EQUAL_STEPS],
            est,
            absent=_compared_with(data, scores.EQUAL_STEPS),
        ),
    ]
    if data["held_out"] is not None:
        found.append(
            Column(
                "held_out_iqm",
                "held-out IQM",
                "estimate",
                lambda r: r["held_out"]["final"] if r["held_out"] else None,
                est,
                absent="no entry was scored on the held-out seeds yet",
            )
        )
    found += [
        Column(
            "auc_matches_iqm",
            "AUC by matches, normalised IQM",
            "estimate",
            lambda r: r["aggregate"]["auc_matches"],
            est,
        ),
        Column(
            "auc_env_steps_iqm",
            "AUC by env steps, normalised IQM",
            "estimate",
            lambda r: r["aggregate"]["auc_env_steps"],
            est,
        ),
    ]
    for game in data["games"]:
        found.append(
            Column(
                f"{game}_final",
                f"{game} final",
                "estimate",
                _game_final(game),
                est,
                place="games",
            )
        )
    found += [
        Column(
            "env_steps",
            "env steps",
            "number",
            lambda r: r["env_steps"],
            lambda v: f"{v:,}",
            place="games",
        ),
        Column(
            "time_per_env_step",
            "time per env step vs match_only",
            "number",
            lambda r: r["time_per_env_step_vs_match_only"],
            lambda v: "—" if v is None else f"{v:.2f}×",
            absent="no entry was timed on the machine match_only's entry was scored on",
        ),
        Column(
            "peak_rss_mb",
            "peak memory",
            "number",
            lambda r: r["peak_rss_mb"],
            lambda v: "—" if v is None else f"{v:,.0f} MB",
            absent="no run recorded it",
        ),
        Column(
            "failed_runs",
            f"failed runs (of {runs})",
            "number",
            lambda r: r["runs"]["failed"],
            lambda v: str(v),
            pinned=True,
        ),
        Column("verification", "verification", "text", lambda r: r["verification"]),
        Column(
            "submission_sha256",
            "submission digest",
            "text",
            lambda r: r["provenance"]["submission_sha256"],
            lambda v: v[:12],
            place="games",
        ),
        Column(
            "entry_sha256",
            "entry digest",
            "text",
            lambda r: r["provenance"]["entry_sha256"],
            lambda v: v[:12],
            place="games",
        ),
    ]
    return found


def shown_columns(data: Mapping[str, Any], place: str) -> Shown:
    """The columns of ``place`` that a table shows, judged over every entry of the board: one
    that no entry has a value in is left out, and so is one whose value reads the same for every
    entry that has one (two or more): each is said in a sentence instead. An estimate column
    kept whose every interval is a single point is marked (its runs' scores coincide: no
    spread, not certainty)."""
    rows = data["entries"]
    kept, left_out, single_point = [], [], []
    for column in columns(data):
        if column.place != place:
            continue
        if column.pinned:
            kept.append(column)
            continue
        values = [(row, column.value(row)) for row in rows]
        present = [(row, value) for row, value in values if value is not None]
        if not present:
            left_out.append(f"{column.title}: {column.absent}.")
            continue
        texts = {cell_text(column, row) for row, _ in present}
        if len(present) >= 2 and len(texts) == 1:
            missing = [row["entry"] for row, value in values if value is None]
            but = f" (none for {', '.join(missing)})" if missing else ""
            left_out.append(f"{column.title}: the same for every entry, {texts.pop()}{but}.")
            continue
        if column.kind == "estimate" and all(v["low"] == v["high"] for _, v in present):
            single_point.append(column.key)
        kept.append(column)
    return Shown(kept, left_out, single_point)


SINGLE_POINT = "every interval in this column is a single point: its runs' scores coincide"


def cell_text(column: Column, row: Mapping[str, Any]) -> str:
    value = column.value(row)
    if column.kind == "number" and value is None:
        return "—"
    return column.show(value)


def to_csv(data: Mapping[str, Any]) -> str:
    """One row per entry; an estimate is three columns (value, _low, _high)."""
    records = []
    for row in data["entries"]:
        record: dict[str, Any] = {}
        for column in columns(data):
            value = column.value(row)
            if column.kind == "estimate":
                for part, suffix in (("value", ""), ("low", "_low"), ("high", "_high")):
                    record[column.key + suffix] = None if value is None else value[part]
            else:
                record[column.key] = value
        records.append(record)
    return pd.DataFrame(records).to_csv(index=False, lineterminator="\n")


def newest_scoring(data: Mapping[str, Any]) -> tuple[str, str] | None:
    """The newest entry's scoring time (as its entry records it) and name: the board's date."""
    scored = [
        (datetime.fromisoformat(row["provenance"]["scored"]), row["provenance"]["scored"], row)
        for row in data["entries"]
        if row["provenance"].get("scored")
    ]
    if not scored:
        return None
    _, stamp, row = max(scored, key=lambda item: (item[0], item[2]["entry"]))
    return stamp, row["entry"]


def as_of(data: Mapping[str, Any]) -> str:
    """The board's date in words (module docstring)."""
    newest = newest_scoring(data)
    if newest is None:
        return "No entry records when it was scored."
    stamp, name = newest
    return f"Scores as of {stamp[:10]}: the newest entry, {name}, was scored {stamp}."


def standing(board: Path, data: Mapping[str, Any]) -> dict[str, Any]:
    """Where the board stands among its suite's versions (module docstring): every version's
    board (and whether it has been built), the current one, the previous one and the entries of
    the previous one that await re-scoring here."""
    root, name, version = board.parent, data["suite"]["name"], data["suite"]["version"]
    versions = sorted(set(board_versions(root, name)) | {version})
    found: dict[str, Any] = {
        "this": board.name,
        "versions": [
            {
                "board": f"{name}-v{number}",
                "built": number == version or (root / f"{name}-v{number}" / JSON_FILE).is_file(),
            }
            for number in versions
        ],
        "current": f"{name}-v{versions[-1]}",
        "closed": versions[-1] > version,
        "previous": None,
        "previous_entries": 0,
        "awaiting": [],
    }
    older = [number for number in versions if number < version]
    if older and not found["closed"]:
        previous = root / f"{name}-v{older[-1]}"
        here = {row["entry"] for row in data["entries"]}
        theirs = [folder.name for folder in entry_folders(previous)]
        found["previous"] = previous.name
        found["previous_entries"] = len(theirs)
        found["awaiting"] = [
            entry
            for entry in theirs
            if entry not in here and (root / "submissions" / entry / "submission.toml").is_file()
        ]
    return found


def banner(data: Mapping[str, Any], where: Mapping[str, Any]) -> list[tuple[str, str]] | None:
    """The board's banner as (kind, text) pieces, kind "text" or "board" (a board's name, which
    the page and README.md link), or None for a current board with nothing awaited."""
    suite = data["suite"]
    if where["closed"]:
        return [
            ("text", f"Closed: scores on suite {suite['name']} version {suite['version']}, "),
            ("text", "which a newer version replaced; they no longer change. The current board "),
            ("text", "is "),
            ("board", where["current"]),
            ("text", "."),
        ]
    awaiting = where["awaiting"]
    if not awaiting:
        return None
    held = len(data["entries"])
    return [
        ("text", f"Still being scored: this board holds {held} "),
        ("text", f"entr{'y' if held == 1 else 'ies'} on suite version {suite['version']}, and "),
        ("text", f"{len(awaiting)} of the {where['previous_entries']} entries of "),
        ("board", where["previous"]),
        ("text", f" await re-scoring here ({', '.join(awaiting)}): their submissions are in "),
        ("text", "submissions/ and `practice-bench leaderboard rescore --all` scores them. "),
        ("text", "Until then their scores on the previous version are on "),
        ("board", where["previous"]),
        ("text", "."),
    ]


def seeds_note(counts: Mapping[str, Any]) -> str:
    """An entry's seeds on a game, its failed runs said: "3 of 5 seeds; 2 failed"."""
    runs, failed = counts["runs"], counts["failed"]
    return f"{runs - failed} of {runs} seeds; {failed} failed" if failed else f"{runs} seeds"


def curve_failures(data: Mapping[str, Any], game: str) -> str:
    """The entries with failed runs on ``game``, for its curves' caption ("" where none)."""
    failing = [
        f"{row['entry']} {seeds_note(row['games'][game])}"
        for row in data["entries"]
        if row["games"][game]["failed"]
    ]
    if not failing:
        return ""
    return (
        "Failed runs have no curve (each scores as the random player in the tables): "
        + ", ".join(failing)
        + "."
    )


def _markdown_board(name: str, where: Mapping[str, Any]) -> str:
    built = {version["board"]: version["built"] for version in where["versions"]}
    if name == where["this"]:
        return f"**{name}**"
    return f"[{name}](../{name}/{README_FILE})" if built.get(name) else name


def _markdown_table(rows: Sequence[Any], shown: Shown) -> list[str]:
    titles = [
        column.title + (" \\*" if column.key in shown.single_point else "")
        for column in shown.columns
    ]
    lines = ["| " + " | ".join(titles) + " |", "|" + " --- |" * len(titles)]
    for row in rows:
        cells = [cell_text(column, row).replace("|", "\\|") for column in shown.columns]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def versions_said(where: Mapping[str, Any]) -> list[tuple[str, str]]:
    """The suite's boards, each with its state, as banner-like pieces."""
    pieces: list[tuple[str, str]] = []
    for position, version in enumerate(where["versions"]):
        state = "current" if version["board"] == where["current"] else "closed"
        if not version["built"]:
            state += ", not built yet"
        if version["board"] == where["this"]:
            state += ", this board"
        pieces += [("text", " · " if position else ""), ("board", version["board"])]
        pieces.append(("text", f" ({state})"))
    return pieces


def to_markdown(
    data: Mapping[str, Any], figures: Sequence[Mapping[str, str]], where: Mapping[str, Any]
) -> str:
    """README.md: the board's date and standing, what the numbers are, a table per division with
    the per-game scores after it, the columns left out, the failed runs, the figures."""
    suite = data["suite"]
    games = ", ".join(
        f"{game} (random {spec['random_score']:g}, reference {spec['reference_score']:g})"
        for game, spec in data["games"].items()
    )

    def said(pieces: Sequence[tuple[str, str]]) -> str:
        return "".join(
            _markdown_board(text, where) if kind == "board" else text for kind, text in pieces
        )

    lines = [f"# Leaderboard {data['leaderboard']}", "", as_of(data), ""]
    lines += [f"Boards of suite `{suite['name']}`: " + said(versions_said(where)) + ".", ""]
    pieces = banner(data, where)
    if pieces is not None:
        lines += ["> **" + said(pieces) + "**", ""]
    lines += [
        "Generated by `practice-bench leaderboard build` from verified entries; do not edit "
        f"(`{JSON_FILE}` is the source of truth, `{PAGE_FILE}` the page). Suite "
        f"`{suite['name']}` version {suite['version']} (digest `{suite['digest']}`), scoring "
        f"seeds {', '.join(map(str, data['seeds']))}; games and anchors: {games}.",
        "",
        "Each score is the interquartile mean over seeds with its 95 % stratified-bootstrap "
        "interval. *Normalised IQM*: the IQM of the normalised final scores, (score − random) / "
        "(reference − random), over all games × seeds; a failed run scores as the random "
        "player. *P(> match_only)*: the probability that a run of the entry beats a run of "
        "match_only on a random game (normalised final score); *P(> extra_matches)*: the same "
        "against extra_matches on the AUC by env steps, at equal env steps. Entries whose "
        "normalised-IQM intervals overlap share a rank band; the divisions are ranked apart.",
        "",
        scoring_said(data),
    ]
    if data["held_out"] is not None:
        state = "published" if data["held_out"]["published"] else "secret until the version closes"
        lines += [
            "",
            f"*Held-out IQM*: the normalised IQM on {data['held_out']['seeds']} held-out seeds "
            f"({state}; committed SHA-256 `{data['held_out']['sha256']}`).",
        ]
    main, per_game = shown_columns(data, "main"), shown_columns(data, "games")
    entry_column = next(column for column in columns(data) if column.key == "entry")
    per_game = Shown([entry_column, *per_game.columns], per_game.left_out, per_game.single_point)
    for division in data["divisions"]:
        rows = [row for row in data["entries"] if row["division"] == division]
        if not rows:
            continue
        lines += ["", f"## {division.capitalize()} division", ""]
        lines += _markdown_table(rows, main)
        lines += ["", "Per-game final scores, env steps and digests:", ""]
        lines += _markdown_table(rows, per_game)
    if main.single_point or per_game.single_point:
        lines += ["", f"\\* {SINGLE_POINT.capitalize()}."]
    left_out = main.left_out + per_game.left_out
    if left_out:
        lines += ["", "Left out of the tables, as they tell no entry from another:", ""]
        lines += [f"* {sentence}" for sentence in left_out]
    failures = [(row["entry"], f) for row in data["entries"] for f in row["runs"]["failures"]]
    lines += ["", "## Failed runs", ""]
    if not failures:
        lines.append("None: every run of every entry completed.")
    for name, failure in failures:
        lines.append(
            f"* {name}, {failure['game']} seed {failure['seed']}: {failure['outcome']}, "
            f"{failure['error']}"
        )
    lines += ["", "## Figures", ""]
    for figure in figures:
        lines += [f"![{figure['alt']}]({figure['file']})", ""]
        game = figure.get("game")
        note = curve_failures(data, game) if game else ""
        if note:
            lines += [f"*{note}*", ""]
    return "\n".join(lines).rstrip("\n") + "\n"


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
    if version not in scores.SCORING_DEFINITIONS:
        raise BuildError(
            f"update practice-bench to make closed board {board.name}'s page again: its "
            f"{JSON_FILE} was scored with score definitions version {version}, and this one "
            f"knows versions 1 to {scores.SCORING_VERSION}"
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
