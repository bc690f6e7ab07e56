"""The results store: one folder per run, holding its config, its per-match metrics and its status.

Layout under a results directory ``DIR``::

    DIR/suite.json                                  the suite's identity and spec (first write)
    DIR/<game>/<method>/seed_<seed>/config.json     the run's fully resolved config and versions
    DIR/<game>/<method>/seed_<seed>/metrics.parquet one row per match
    DIR/<game>/<method>/seed_<seed>/actions.parquet the actions, where the run recorded them (for
                                                the leaderboard's replay: match_replay.py)
DIR/<game>/<method>/seed_<seed>/complete.json   the completion marker, written last
    DIR/<game>/<method>/seed_<seed>/failed.json     instead of the two above: the run's error

Every file is written atomically (a temporary file in the same folder, flushed to disk with its
folder, then a rename), so a crash never leaves half a file. A run is *complete* when its marker
exists; the marker holds the SHA-256 of config.json and of metrics.parquet, so a file damaged,
edited or replaced later is detected, never read as results. A folder with config.json and
neither marker is *unfinished* (the sweep was stopped): the next sweep runs it again from the
start. One sweep at a time writes a results directory: :func:`results_lock` holds an OS lock on
``DIR/.lock`` (released on any exit, kill -9 included) and names the holder to a second sweep.

:func:`load_results` reads every complete run into one tidy DataFrame, after checking each run
whole (:func:`check_run`); :func:`load_status` lists every run with its status and error. These
checks catch accidents (an edited config, a copied-in run, a swapped file), not someone who
recomputes the hashes: that is what re-running a run is for.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from collections.abc import Iterable, Mapping
from dataclasses import asdict, is_dataclass
from pathlib import Path
from typing import Any, Literal

import pandas as pd

from practice_bench.results_lock import ResultsError

__all__ = ["ResultsError", "load_results", "load_status"]

SUITE_FILE = "suite.json"
CONFIG_FILE = "config.json"
METRICS_FILE = "metrics.parquet"
ACTIONS_FILE = "actions.parquet"
COMPLETE_FILE = "complete.json"
FAILED_FILE = "failed.json"
# The identifying columns load_results puts first, then the metrics in MatchRecord's order, then
# the suite's name and version.
ID_COLUMNS = ("game", "env_id", "method", "seed")
SUITE_COLUMNS = ("suite", "suite_version")
RunStatus = Literal["complete", "failed", "unfinished"]


def run_directory(out: Path, game: str, method: str, seed: int) -> Path:
    return Path(out) / game / method / f"seed_{seed}"


def run_folders(out: Path) -> list[Path]:
    """Every run folder under ``out`` (any status), sorted."""
    return sorted(path.parent for path in Path(out).glob(f"*/*/seed_*/{CONFIG_FILE}"))


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _current_umask()


def _fsync(path: Path) -> None:
    descriptor = os.open(path, os.O_RDONLY)
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


def atomic_write(path: Path, write: Any) -> None:
    """Write through ``write(temporary_path)``, flush it and its folder to disk, then rename over
    ``path``: a crash leaves the old file or the new one, never half of one."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(handle)
    try:
        write(Path(temporary))
        os.chmod(temporary, 0o666 & ~_UMASK)  # as open() would make it, not mkstemp's 0600
        _fsync(Path(temporary))
        os.replace(temporary, path)
        _fsync(path.parent)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def check_writable(folder: Path, option: str) -> None:
    """Refuse a folder that cannot be written (under a file, in /proc, read-only, full) before
    anything is written: a probe file is written in it, or in the nearest folder above it that
    exists, flushed to disk and removed. ResultsError names ``option`` and why."""
    existing = Path(folder)
    while not existing.exists() and existing.parent != existing:
        existing = existing.parent
    try:
        if not existing.is_dir():  # what the folder would be made under is a file
            raise NotADirectoryError(20, os.strerror(20), str(existing))
        # Some bytes, not an empty file: a full disk still has room for an empty one.
        with tempfile.TemporaryFile(dir=existing, prefix=".practice_bench_probe") as probe:
            probe.write(b"\0" * 4096)
            probe.flush()
            os.fsync(probe.fileno())
    except OSError as error:
        raise ResultsError(
            f"{option} {str(folder)!r}: cannot write {existing} ({error.strerror})"
        ) from None


def _write_json(path: Path, data: Mapping[str, Any]) -> None:
    text = json.dumps(data, indent=2, sort_keys=True)
    atomic_write(path, lambda temporary: temporary.write_text(text + "\n"))


def _read_json(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text())
    except OSError as error:
        raise ResultsError(f"cannot read {path}: {error.strerror}") from None
    except json.JSONDecodeError as error:
        raise ResultsError(f"cannot read {path}: not JSON ({error})") from None
    if not isinstance(data, dict):
        raise ResultsError(f"cannot read {path}: expected a JSON object")
    return data


def write_config(directory: Path, config: Mapping[str, Any]) -> None:
    _write_json(Path(directory) / CONFIG_FILE, config)


def read_config(directory: Path) -> dict[str, Any]:
    return _read_json(Path(directory) / CONFIG_FILE)


def read_suite_record(out: Path) -> dict[str, Any] | None:
    """The suite record of a results directory; None when it has none yet."""
    path = Path(out) / SUITE_FILE
    return _read_json(path) if path.exists() else None


def write_suite_record(out: Path, record: Mapping[str, Any]) -> None:
    _write_json(Path(out) / SUITE_FILE, record)


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def write_metrics(directory: Path, records: Iterable[Any]) -> dict[str, Any]:
    """Write a run's per-match records (dataclasses or dicts) as Parquet.

    Returns what the completion marker records of it: the row count and the file's SHA-256.
    """
    rows = [
        asdict(record) if is_dataclass(record) and not isinstance(record, type) else dict(record)
        for record in records
    ]
    frame = pd.DataFrame(rows)
    path = Path(directory) / METRICS_FILE
    atomic_write(path, lambda temporary: frame.to_parquet(temporary, index=False))
    return {"rows": len(frame), "metrics_sha256": _sha256(path)}


def write_actions(directory: Path, actions: Mapping[str, Any]) -> dict[str, Any]:
    """Write a run's recorded actions (replay.actions_frame's table); what the completion
    marker records of them (their SHA-256)."""
    from practice_bench.match_replay import actions_frame

    frame = actions_frame(actions)
    path = Path(directory) / ACTIONS_FILE
    atomic_write(path, lambda temporary: frame.to_parquet(temporary, index=False))
    return {"actions_sha256": _sha256(path)}


def read_actions(directory: Path) -> dict[str, list[bytes]] | None:
    """A complete run's recorded actions, checked against its marker; None where it has none."""
    from practice_bench.match_replay import frame_actions

    directory = Path(directory)
    marker = _read_json(directory / COMPLETE_FILE)
    if "actions_sha256" not in marker:
        return None
    path = _checked_file(directory, ACTIONS_FILE, marker, "actions_sha256")
    return frame_actions(pd.read_parquet(path))


def mark_complete(directory: Path, facts: Mapping[str, Any]) -> None:
    """Write the completion marker (last), with config.json's SHA-256 beside the metrics'; a
    failure record from an earlier try is removed."""
    directory = Path(directory)
    config_sha256 = _sha256(directory / CONFIG_FILE)
    _write_json(directory / COMPLETE_FILE, {**facts, "config_sha256": config_sha256})
    (directory / FAILED_FILE).unlink(missing_ok=True)


def mark_failed(directory: Path, facts: Mapping[str, Any]) -> None:
    """Record a run's failure (its error and traceback); it has no metrics."""
    _write_json(Path(directory) / FAILED_FILE, facts)


def clear_run(directory: Path) -> None:
    """Forget an earlier failed or unfinished try before the run starts again."""
    for name in (COMPLETE_FILE, METRICS_FILE, ACTIONS_FILE, FAILED_FILE):
        (Path(directory) / name).unlink(missing_ok=True)


def run_status(directory: Path) -> RunStatus | None:
    """complete, failed or unfinished; None when the folder holds no run."""
    directory = Path(directory)
    if (directory / COMPLETE_FILE).is_file():
        return "complete"
    if (directory / FAILED_FILE).is_file():
        return "failed"
    if (directory / CONFIG_FILE).is_file():
        return "unfinished"
    return None


def is_complete(directory: Path) -> bool:
    return run_status(directory) == "complete"


def _checked_file(directory: Path, name: str, marker: Mapping[str, Any], key: str) -> Path:
    path = directory / name
    if path.is_symlink():
        raise ResultsError(f"{path} is a symbolic link; a run's files are its own, never links")
    if not path.is_file():
        raise ResultsError(f"{path} is missing, but {directory / COMPLETE_FILE} says complete")
    if _sha256(path) != marker.get(key):
        raise ResultsError(
            f"{path} is damaged or was changed after the run completed (its SHA-256 differs "
            f"from {COMPLETE_FILE}'s); delete {directory} to run it again"
        )
    return path


def read_metrics(directory: Path) -> pd.DataFrame:
    """A complete run's metrics, its config.json and metrics.parquet checked against its marker;
    ResultsError names a damaged, edited, swapped or linked file."""
    directory = Path(directory)
    marker = _read_json(directory / COMPLETE_FILE)
    _checked_file(directory, CONFIG_FILE, marker, "config_sha256")
    path = _checked_file(directory, METRICS_FILE, marker, "metrics_sha256")
    try:
        frame = pd.read_parquet(path)
    except Exception as error:  # pyarrow raises several types for damaged files
        raise ResultsError(f"cannot read {path}: {error}") from None
    if len(frame) != marker.get("rows"):
        raise ResultsError(f"{path} has {len(frame)} rows; {COMPLETE_FILE} says {marker['rows']}")
    return frame


def check_run(
    directory: Path, identity: Mapping[str, Any] | None = None
) -> tuple[dict[str, Any], pd.DataFrame]:
    """A complete run's config and metrics, after checking it whole: its files against its
    marker, its config against its folder's name (game, label, seed), against the directory's
    suite (``identity``, suite.json's) and its metrics' row count against its schedule's
    matches."""
    directory = Path(directory)
    frame = read_metrics(directory)
    config = read_config(directory)
    try:
        game, label, seed = config["game"], config.get("label", config["method"]), config["seed"]
        matches = config["schedule"]["matches"]
    except (KeyError, TypeError):
        raise ResultsError(f"{directory / CONFIG_FILE} is not a run's config") from None
    named = directory.parent.parent.name, directory.parent.name, directory.name
    if named != (game, label, f"seed_{seed}"):
        raise ResultsError(
            f"{directory / CONFIG_FILE} says game {game!r}, method {label!r}, seed {seed!r}, "
            f"but the folder is {'/'.join(named)}; the run was moved or its config edited"
        )
    if identity is not None and config.get("suite") != dict(identity):
        raise ResultsError(
            f"{directory} is a run of suite {config.get('suite')}, not of this directory's "
            f"{dict(identity)}; runs of other suites are never mixed in"
        )
    if len(frame) != matches:
        raise ResultsError(f"{directory} has {len(frame)} matches; its schedule has {matches}")
    return config, frame


def load_results(directory: str | os.PathLike[str]) -> pd.DataFrame:
    """Every complete run under ``directory`` as one tidy DataFrame, one row per run x match.

    Columns: game, env_id, method (the run's label: the method's name, or a variant's), seed,
    then the per-match metrics (match 0-based, match_return, match_length, match_env_steps,
    practice_env_steps, extra_matches, env_steps (cumulative practice + match steps),
    practice_reward_mean/std/min/max, wall_time), then suite, suite_version and base_method (the
    registered method a variant runs). Sorted by game, method, seed, match. Failed and unfinished
    runs are left out (:func:`load_status` lists them). Every run is checked whole first
    (:func:`check_run`). Raises ResultsError when the directory is missing, holds no complete
    run, or a run fails its checks.
    """
    root = Path(directory)
    if not root.is_dir():
        raise ResultsError(f"results directory {str(root)!r} does not exist")
    record = read_suite_record(root)
    identity = None if record is None else record.get("identity")
    complete = [run for run in run_folders(root) if is_complete(run)]
    if record is None and complete:
        # Without suite.json (a directory put together by hand) the runs are still of one suite.
        identity = read_config(complete[0]).get("suite")
        for run in complete[1:]:
            theirs = read_config(run).get("suite")
            if theirs != identity:
                raise ResultsError(
                    f"{root} has no {SUITE_FILE} and its runs are of different suites: "
                    f"{complete[0]} of {identity}, {run} of {theirs}; runs of other suites are "
                    "never mixed in"
                )
    frames = []
    for run in complete:
        config, frame = check_run(run, identity)
        env_id = config["schedule"]["match_env"]["game"]
        frame.insert(0, "seed", int(config["seed"]))
        frame.insert(0, "method", config.get("label", config["method"]))
        frame.insert(0, "env_id", env_id)
        frame.insert(0, "game", config["game"])
        suite = config.get("suite") or {}
        frame["suite"] = suite.get("name")
        frame["suite_version"] = suite.get("version")
        frame["base_method"] = config["method"]
        frames.append(frame)
    if not frames:
        raise ResultsError(f"no complete runs under {str(root)!r}")
    results = pd.concat(frames, ignore_index=True)
    return results.sort_values(["game", "method", "seed", "match"], ignore_index=True)


def load_status(directory: str | os.PathLike[str]) -> pd.DataFrame:
    """One row per run folder: game, method, seed, status, matches (of the schedule), seconds and
    cpu_seconds (the run's wall and CPU time, once it finished or failed), error, path."""
    root = Path(directory)
    if not root.is_dir():
        raise ResultsError(f"results directory {str(root)!r} does not exist")
    rows = []
    for run in run_folders(root):
        config = read_config(run)
        status = run_status(run)
        marker = {"complete": COMPLETE_FILE, "failed": FAILED_FILE}.get(status or "")
        facts = _read_json(run / marker) if marker else {}
        rows.append(
            {
                "game": config.get("game"),
                "method": config.get("label", config.get("method")),
                "seed": config.get("seed"),
                "status": status,
                "matches": config.get("schedule", {}).get("matches"),
                "seconds": facts.get("seconds"),
                "cpu_seconds": facts.get("worker", {}).get("cpu_seconds"),
                "error": facts.get("error"),
                "path": str(run),
            }
        )
    columns = ["game", "method", "seed", "status", "matches", "seconds", "cpu_seconds"]
    columns += ["error", "path"]
    return pd.DataFrame(rows, columns=columns)
