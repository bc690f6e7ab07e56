"""What a board says of itself in words: its date, where it stands among its suite's versions
(closed, current, still being scored), which score definitions its figures follow, and its
failed runs; the page and README.md both say these.
"""

from __future__ import annotations

from collections.abc import Mapping
from datetime import datetime
from pathlib import Path
from typing import Any

from . import ranking
from .board_files import JSON_FILE
from .entry import entry_folders
from .versions import board_versions


def scoring_of(data: Mapping[str, Any]) -> dict[str, Any]:
    """The score definitions a board's figures follow: as its leaderboard.json records them, or
    version 1 where it records none (built before the versions were recorded)."""
    recorded = data.get("scoring")
    if recorded is None:
        return {
            "version": 1,
            "definition": ranking.SCORING_DEFINITIONS[1],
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
    if scoring["version"] != ranking.SCORING_VERSION:
        current = ranking.SCORING_VERSION
        text += (
            f" They are the definitions this board was built with, kept with its figures; boards "
            f"built now use version {current}: {ranking.SCORING_DEFINITIONS[current]}."
        )
    return text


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
