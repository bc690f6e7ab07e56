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
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from practice_bench.results import atomic_write
from practice_bench.suites import Suite, get_suite

from . import scores
from .entry import MANIFEST_FILE, EntryError, entry_folders
from .heldout import PUBLISHED_FILE, held_out_rows, read_commitment, scoring_rows
from .submission import LEADERBOARDS
from .verify import check_board, check_files
from .versions import check_writable

FORMAT = 1  # leaderboard.json's layout; bumped when a key changes meaning
JSON_FILE, CSV_FILE, README_FILE = "leaderboard.json", "leaderboard.csv", "README.md"
PAGE_FILE, SCREENSHOT_FILE, FIGURES = "index.html", "screenshot.png", "figures"


class BuildError(ValueError):
    """A leaderboard that cannot be built as it is; the message names the folder or entry."""


@dataclass(frozen=True)
class Column:
    """A column of the table: its key in the CSV, its heading and how a cell is read.

    ``kind`` is "estimate" (a point estimate with its interval), "number" or "text"."""

    key: str
    title: str
    kind: str
    value: Callable[[Mapping[str, Any]], Any]
    show: Callable[[Any], str] = str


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
    board: Path, suite: Suite, entries: Mapping[str, tuple[Path, dict[str, Any], pd.DataFrame]]
) -> dict[str, Any]:
    """leaderboard.json's content from checked entries (name -> folder, record, metrics)."""
    games = list(suite.games)
    bounds = scores.anchors(suite)
    tables, hidden = {}, {}
    for name, (_, record, metrics) in entries.items():
        tables[name] = scores.run_table(record["runs"], scoring_rows(metrics), suite)
        if "held_out" in record:
            runs = record["held_out"]["runs"]
            hidden[name] = scores.run_table(runs, held_out_rows(metrics), suite, "index")
    reference = tables.get(scores.REFERENCE)
    rows: dict[str, dict[str, Any]] = {}
    for name, (folder, record, _) in entries.items():
        table = tables[name]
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
            "time_per_env_step_vs_match_only": scores.time_per_env_step(table, reference, games),
            "peak_rss_mb": (
                float(table["peak_rss_mb"].dropna().max())
                if table["peak_rss_mb"].notna().any()
                else None
            ),
            "verification": "files verified"
            + ("; sandboxed" if record.get("sandboxed") else "; NOT sandboxed"),
            "provenance": _provenance(folder, record),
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


def columns(data: Mapping[str, Any]) -> list[Column]:
    """The table's columns (README.md, leaderboard.csv and index.html share them)."""
    est = scores.format_estimate
    found = [
        Column("rank_band", "band", "number", lambda r: r["rank_band"]),
        Column("entry", "entry", "text", lambda r: r["entry"]),
        Column("division", "division", "text", lambda r: r["division"]),
        Column(
            "normalised_iqm", "normalised IQM", "estimate", lambda r: r["aggregate"]["final"], est
        ),
        Column(
            "p_over_match_only",
            "P(>\u00a0match_only)",
            "estimate",
            lambda r: r["improvement"][scores.REFERENCE],
            est,
        ),
        Column(
            "p_over_extra_matches",
            "P(>\u00a0extra_matches), equal env steps",
            "estimate",
            lambda r: r["improvement"][scores.EQUAL_STEPS],
            est,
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
                lambda r, game=game: r["games"][game]["final"],
                est,
            )
        )
    found += [
        Column("env_steps", "env steps", "number", lambda r: r["env_steps"], lambda v: f"{v:,}"),
        Column(
            "time_per_env_step",
            "time per env step vs match_only",
            "number",
            lambda r: r["time_per_env_step_vs_match_only"],
            lambda v: "—" if v is None else f"{v:.2f}×",
        ),
        Column(
            "peak_rss_mb",
            "peak memory",
            "number",
            lambda r: r["peak_rss_mb"],
            lambda v: "—" if v is None else f"{v:,.0f} MB",
        ),
        Column(
            "failed_runs",
            "failed runs",
            "number",
            lambda r: r["runs"]["failed"],
            lambda v: str(v),
        ),
        Column("verification", "verification", "text", lambda r: r["verification"]),
        Column(
            "submission_sha256",
            "submission digest",
            "text",
            lambda r: r["provenance"]["submission_sha256"],
            lambda v: v[:12],
        ),
        Column(
            "entry_sha256",
            "entry digest",
            "text",
            lambda r: r["provenance"]["entry_sha256"],
            lambda v: v[:12],
        ),
    ]
    return found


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


def to_markdown(data: Mapping[str, Any], figures: Sequence[Mapping[str, str]]) -> str:
    """README.md: what the numbers are, a table per division, the figures."""
    suite = data["suite"]
    games = ", ".join(
        f"{game} (random {spec['random_score']:g}, reference {spec['reference_score']:g})"
        for game, spec in data["games"].items()
    )
    lines = [
        f"# Leaderboard {data['leaderboard']}",
        "",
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
    ]
    if data["held_out"] is not None:
        state = "published" if data["held_out"]["published"] else "secret until the version closes"
        lines += [
            "",
            f"*Held-out IQM*: the normalised IQM on {data['held_out']['seeds']} held-out seeds "
            f"({state}; committed SHA-256 `{data['held_out']['sha256']}`).",
        ]
    table_columns = columns(data)
    for division in data["divisions"]:
        rows = [row for row in data["entries"] if row["division"] == division]
        if not rows:
            continue
        lines += ["", f"## {division.capitalize()} division", ""]
        lines.append("| " + " | ".join(column.title for column in table_columns) + " |")
        lines.append("|" + " --- |" * len(table_columns))
        for row in rows:
            cells = [cell_text(column, row).replace("|", "\\|") for column in table_columns]
            lines.append("| " + " | ".join(cells) + " |")
    failures = [(row["entry"], f) for row in data["entries"] for f in row["runs"]["failures"]]
    if failures:
        lines += ["", "## Failed runs", ""]
        for name, failure in failures:
            lines.append(
                f"* {name}, {failure['game']} seed {failure['seed']}: {failure['outcome']}, "
                f"{failure['error']}"
            )
    lines += ["", "## Figures", ""]
    for figure in figures:
        lines += [f"![{figure['alt']}]({figure['file']})", ""]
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


def build(
    suite_name: str = "quick",
    root: Path = LEADERBOARDS,
    screenshot: bool | None = None,
    say: Callable[[str], None] = print,
) -> Path:
    """Build the suite's current leaderboard (module docstring); its folder. ``screenshot``:
    True needs Chromium, False takes none, None takes one where Chromium is installed."""
    from .browser import find_chromium
    from .figures import draw_figures
    from .page import write_page

    suite = get_suite(suite_name)
    board = check_writable(root, suite)
    folders = entry_folders(board)
    if not folders:
        raise BuildError(f"{board} has no entries: score submissions into it first")
    chromium, note = find_chromium()
    if screenshot and chromium is None:
        raise BuildError(f"--screenshot needs Chromium: {note}")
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
    data = leaderboard_data(board, suite, entries)
    figures = draw_figures(board / FIGURES, data, _curves(entries))
    data["figures"] = figures
    _write_text(board / JSON_FILE, json.dumps(data, indent=2, sort_keys=False) + "\n")
    _write_text(board / CSV_FILE, to_csv(data))
    _write_text(board / README_FILE, to_markdown(data, figures))
    writeups = {}
    submissions = board.parent / "submissions"
    for name in entries:
        writeups[name] = read_writeup(submissions / name / "README.md")
    page = write_page(board / PAGE_FILE, data, writeups)
    written = [JSON_FILE, CSV_FILE, README_FILE, PAGE_FILE, f"{FIGURES}/ ({len(figures)})"]
    if screenshot is False or chromium is None:
        (board / SCREENSHOT_FILE).unlink(missing_ok=True)  # never one of another build's page
        if screenshot is None:
            say(f"no screenshot: {note}")
    else:
        from .browser import screenshot as take

        take(chromium, page, board / SCREENSHOT_FILE)
        written.append(SCREENSHOT_FILE)
    say(
        f"built {board.name} from {len(entries)} verified entries "
        f"({', '.join(f'{d}: {len(n)}' for d, n in data['divisions'].items())}): "
        f"wrote {', '.join(written)} in {board}"
    )
    return board
