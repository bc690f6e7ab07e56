"""leaderboard.json's content: every checked entry's scores, normalised, aggregated, ranked
and compared (leaderboard/ranking.py), with its provenance and its failed runs; nothing in it
changes from one build of the same entries to the next.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from practice_bench.suites import Suite

from . import ranking
from .board_files import FORMAT
from .entry import MANIFEST_FILE
from .heldout import PUBLISHED_FILE, held_out_rows, read_commitment, scoring_rows
from .machine import same_machine


class BuildError(ValueError):
    """A leaderboard that cannot be built as it is; the message names the folder or entry."""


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
    bounds = ranking.anchors(suite)
    scored = {name: (record["runs"], scoring_rows(m)) for name, (_, record, m) in entries.items()}
    held = {
        name: (record["held_out"]["runs"], held_out_rows(m))
        for name, (_, record, m) in entries.items()
        if "held_out" in record
    }
    # The runs compared are every entry's on the board: one span per game for all of them.
    horizon, hidden_horizon = ranking.horizons(scored), ranking.horizons(held, "index")
    tables = {
        name: ranking.run_table(runs, metrics, suite, horizon)
        for name, (runs, metrics) in scored.items()
    }
    hidden = {
        name: ranking.run_table(runs, metrics, suite, hidden_horizon, "index")
        for name, (runs, metrics) in held.items()
    }
    reference = tables.get(ranking.REFERENCE)
    reference_machine = (
        entries[ranking.REFERENCE][1].get("machine") if ranking.REFERENCE in entries else None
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
                score: ranking.aggregate(table, f"{score}_normalised", games)
                for score in ranking.SCORES
            },
            "improvement": {
                other: (
                    ranking.improvement(table, tables[other], f"{score}_normalised", games)
                    if other in tables and other != name
                    else None
                )
                for other, score in ranking.IMPROVEMENT.items()
            },
            "held_out": (
                {"final": ranking.aggregate(hidden[name], "final_normalised", games)}
                if name in hidden
                else None
            ),
            "games": {game: ranking.per_game(table, game) for game in games},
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
                ranking.time_per_env_step(table, reference, games) if timed_alike else None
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
    unknown = sorted({row["division"] for row in rows.values()} - set(ranking.DIVISIONS))
    if unknown:
        raise BuildError(f"divisions {unknown} are not {list(ranking.DIVISIONS)}")
    finals = {name: row["aggregate"]["final"] for name, row in rows.items()}
    divisions = ranking.ranked({name: row["division"] for name, row in rows.items()}, finals)
    order = [name for division in ranking.DIVISIONS for name in divisions[division]]
    for names in divisions.values():
        bands = ranking.rank_bands({name: finals[name] for name in names})
        for position, name in enumerate(names, 1):
            rows[name]["rank_band"] = bands[name]
            rows[name]["position"] = position
    commitment = read_commitment(board)
    data = {
        "format": FORMAT,
        "leaderboard": board.name,
        "suite": suite.identity(),
        "scoring": {
            "version": ranking.SCORING_VERSION,
            "definition": ranking.SCORING_DEFINITIONS[ranking.SCORING_VERSION],
            "horizon_env_steps": {
                game: int(horizon[game]) if game in horizon else None for game in games
            },
        },
        "statistics": {
            "scores": dict(ranking.SCORE_NAMES),
            "final_fraction": 0.1,
            "statistic": "interquartile mean (25 % trimmed mean) over seeds; games as strata",
            "interval": "percentile stratified bootstrap",
            "confidence": ranking.CONFIDENCE,
            "replicates": ranking.REPLICATES,
            "seed": ranking.BOOTSTRAP_SEED,
            "normalised": "(score - random_score) / (reference_score - random_score)",
            "failed_run": "scores as the random player (random_score, 0 normalised)",
            "improvement": {
                other: f"{score}_normalised" for other, score in ranking.IMPROVEMENT.items()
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
            "probability": ranking.pairwise(tables, order, games),
        },
    }
    return _json_safe(data)
