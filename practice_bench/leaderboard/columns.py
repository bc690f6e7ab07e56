"""The leaderboard's table columns: what each holds, its heading, and which a table shows.

README.md, leaderboard.csv and index.html share one list of columns (``columns``), read from
leaderboard.json's rows; ``shown_columns`` says which of them a table keeps (a column no entry
has a value in, or one that reads the same for every entry, is said in a sentence instead).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from . import ranking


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
    est = ranking.format_estimate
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
            lambda r: r["improvement"][ranking.REFERENCE],
            est,
            absent=_compared_with(data, ranking.REFERENCE),
        ),
        Column(
            "p_over_extra_matches",
            "P(>\u00a0extra_matches), equal env steps",
            "estimate",
            lambda r: r["improvement"][ranking.EQUAL_STEPS],
            est,
            absent=_compared_with(data, ranking.EQUAL_STEPS),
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
