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

A finished study is kept *packed* (:func:`pack_results`, ``practice-bench results pack DIR``):
one file of matches and one of runs in place of its run folders, beside its suite.json::

    DIR/results.parquet   every complete run's matches: what load_results returns, row for row
    DIR/runs.parquet      one row per run (game, method, seed, status), with its config.json and
                          its complete.json or failed.json as they were written (their text)

runs.parquet records results.parquet's SHA-256, and each complete run's record still holds the
SHA-256 of its config's text, so a packed study is checked as a folder of runs is: a changed
file, a run of another suite, a run's matches missing or a config edited is refused, named.
:func:`load_results` and :func:`load_status` read either form; a directory holding both is
refused, as a sweep refuses to write into a packed one.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, is_dataclass
from pathlib import Path
from typing import Any, Literal

import pandas as pd

from practice_bench.results_lock import ResultsError, results_lock

__all__ = ["ResultsError", "load_results", "load_runs", "load_status", "pack_results"]

SUITE_FILE = "suite.json"
CONFIG_FILE = "config.json"
METRICS_FILE = "metrics.parquet"
ACTIONS_FILE = "actions.parquet"
COMPLETE_FILE = "complete.json"
FAILED_FILE = "failed.json"
RESULTS_FILE = "results.parquet"  # a packed study's matches
RUNS_FILE = "runs.parquet"  # a packed study's runs: configs and records
# runs.parquet's schema metadata key; its value names the format and results.parquet's SHA-256.
PACKED_KEY = b"practice_bench"
PACKED_FORMAT = "practice-bench packed results 1"
# What packing takes from a run folder; any other file makes it refuse, so nothing is lost unseen.
PACKED_RUN_FILES = frozenset({CONFIG_FILE, METRICS_FILE, COMPLETE_FILE, FAILED_FILE})
RUNS_COLUMNS = ("game", "method", "seed", "status", "config", "record")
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


def _check_same_suite(
    where: object, config: Mapping[str, Any], identity: Mapping[str, Any] | None
) -> None:
    """Refuse a run whose config names another suite than the directory's (both forms read it)."""
    if identity is not None and config.get("suite") != dict(identity):
        raise ResultsError(
            f"{where} is a run of suite {config.get('suite')}, not of this directory's "
            f"{dict(identity)}; runs of other suites are never mixed in"
        )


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
    _check_same_suite(directory, config, identity)
    if len(frame) != matches:
        raise ResultsError(f"{directory} has {len(frame)} matches; its schedule has {matches}")
    return config, frame


def _one_suite(
    root: Path, record: Mapping[str, Any] | None, configs: Sequence[tuple[Any, Mapping[str, Any]]]
) -> Any:
    """The suite a directory's runs must all be of: its suite.json's identity, or without one (a
    directory put together by hand) the first run's, every other run's the same."""
    if record is not None:
        return record.get("identity")
    if not configs:
        return None
    (first, first_config), *rest = configs
    identity = first_config.get("suite")
    for where, config in rest:
        theirs = config.get("suite")
        if theirs != identity:
            raise ResultsError(
                f"{root} has no {SUITE_FILE} and its runs are of different suites: "
                f"{first} of {identity}, {where} of {theirs}; runs of other suites are "
                "never mixed in"
            )
    return identity


def load_results(directory: str | os.PathLike[str]) -> pd.DataFrame:
    """Every complete run under ``directory`` as one tidy DataFrame, one row per run x match.

    Columns: game, env_id, method (the run's label: the method's name, or a variant's), seed,
    then the per-match metrics (match 0-based, match_return, match_length, match_env_steps,
    practice_env_steps, extra_matches, env_steps (cumulative practice + match steps),
    practice_reward_mean/std/min/max, wall_time), then suite, suite_version and base_method (the
    registered method a variant runs). Sorted by game, method, seed, match. Failed and unfinished
    runs are left out (:func:`load_status` lists them). Every run is checked whole first
    (:func:`check_run`; a packed study's runs as the module's docstring says). Raises
    ResultsError when the directory is missing, holds no complete run, or a run fails its checks.
    """
    root = Path(directory)
    if not root.is_dir():
        raise ResultsError(f"results directory {str(root)!r} does not exist")
    if is_packed(root):
        _refuse_run_folders_beside_a_pack(root)
        return _load_packed(root)
    return _load_folders(root)


def _load_folders(root: Path) -> pd.DataFrame:
    record = read_suite_record(root)
    complete = [run for run in run_folders(root) if is_complete(run)]
    configs = [] if record is not None else [(run, read_config(run)) for run in complete]
    identity = _one_suite(root, record, configs)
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


@dataclass(frozen=True)
class RunRecord:
    """One run of a results directory as its files hold it, in either form."""

    game: Any
    method: Any  # the run's label
    seed: Any
    status: RunStatus
    config: dict[str, Any]
    record: dict[str, Any]  # complete.json's or failed.json's; {} while unfinished
    config_text: str  # config.json as written: its record's config_sha256 is of this text
    record_text: str | None
    path: Path  # its folder; for a packed run, where its folder was

    @property
    def run_id(self) -> str:
        return f"{self.game}/{self.method}/seed_{self.seed}"


def load_runs(directory: str | os.PathLike[str]) -> list[RunRecord]:
    """Every run of a results directory (run folders or a packed study), in its folders' order:
    its config and its completion or failure record, unchecked (:func:`load_results` checks)."""
    root = Path(directory)
    if not root.is_dir():
        raise ResultsError(f"results directory {str(root)!r} does not exist")
    if is_packed(root):
        _refuse_run_folders_beside_a_pack(root)
        return _packed_runs(root)[0]
    return [_folder_run(folder) for folder in run_folders(root)]


def _folder_run(folder: Path) -> RunRecord:
    config = read_config(folder)
    status = run_status(folder) or "unfinished"
    marker = {"complete": COMPLETE_FILE, "failed": FAILED_FILE}.get(status)
    record_text = (folder / marker).read_text() if marker else None
    return RunRecord(
        config.get("game"),
        config.get("label", config.get("method")),
        config.get("seed"),
        status,
        config,
        _read_json(folder / marker) if marker else {},
        (folder / CONFIG_FILE).read_text(),
        record_text,
        folder,
    )


def load_status(directory: str | os.PathLike[str]) -> pd.DataFrame:
    """One row per run folder (or packed run): game, method, seed, status, matches (of the
    schedule), seconds and cpu_seconds (the run's wall and CPU time, once it finished or failed),
    error, path (its folder; a packed run's, where its folder was)."""
    rows = [
        {
            "game": run.game,
            "method": run.method,
            "seed": run.seed,
            "status": run.status,
            "matches": run.config.get("schedule", {}).get("matches"),
            "seconds": run.record.get("seconds"),
            "cpu_seconds": run.record.get("worker", {}).get("cpu_seconds"),
            "error": run.record.get("error"),
            "path": str(run.path),
        }
        for run in load_runs(directory)
    ]
    columns = ["game", "method", "seed", "status", "matches", "seconds", "cpu_seconds"]
    columns += ["error", "path"]
    return pd.DataFrame(rows, columns=columns)


# --- packed studies ------------------------------------------------------------------------------


def is_packed(directory: str | os.PathLike[str]) -> bool:
    """Whether a results directory holds a packed study (either of its two files)."""
    root = Path(directory)
    return (root / RUNS_FILE).exists() or (root / RESULTS_FILE).exists()


def _refuse_run_folders_beside_a_pack(root: Path) -> None:
    folders = run_folders(root)
    if folders:
        raise ResultsError(
            f"{root} holds packed results ({RUNS_FILE}, {RESULTS_FILE}) and run folders too "
            f"({folders[0]}{f' and {len(folders) - 1} more' if len(folders) > 1 else ''}); "
            f"a packing was interrupted: `practice-bench results pack {root}` finishes it"
        )


def _text_sha256(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def _packed_runs(root: Path) -> tuple[list[RunRecord], dict[str, Any]]:
    """A packed study's runs, and what runs.parquet records of the pack (its format, and
    results.parquet's SHA-256)."""
    import pyarrow.parquet as pq

    path = root / RUNS_FILE
    if not path.is_file():
        raise ResultsError(f"{root} has {RESULTS_FILE} but no {RUNS_FILE}: a packed study has both")
    try:
        table = pq.read_table(path)
        facts = json.loads((table.schema.metadata or {}).get(PACKED_KEY, b"{}"))
    except Exception as error:  # pyarrow raises several types for damaged files
        raise ResultsError(f"cannot read {path}: {error}") from None
    if facts.get("format") != PACKED_FORMAT or table.column_names != list(RUNS_COLUMNS):
        raise ResultsError(
            f"{path} is not a packed study's runs (format {facts.get('format')!r}, columns "
            f"{table.column_names}); {PACKED_FORMAT!r} has the columns {list(RUNS_COLUMNS)}"
        )
    runs = []
    for row in table.to_pylist():
        where = f"{path}'s run {row['game']}/{row['method']}/seed_{row['seed']}"
        try:
            config = json.loads(row["config"])
            record = {} if row["record"] is None else json.loads(row["record"])
        except (TypeError, json.JSONDecodeError) as error:
            raise ResultsError(f"{where}: its config or record is not JSON ({error})") from None
        runs.append(
            RunRecord(
                row["game"],
                row["method"],
                row["seed"],
                row["status"],
                config,
                record,
                row["config"],
                row["record"],
                run_directory(root, row["game"], row["method"], row["seed"]),
            )
        )
    return runs, facts


def _load_packed(root: Path) -> pd.DataFrame:
    """A packed study's matches, after checking the pack whole (as check_run checks a folder)."""
    runs, facts = _packed_runs(root)
    path = root / RESULTS_FILE
    if path.is_symlink():
        raise ResultsError(f"{path} is a symbolic link; a study's files are its own, never links")
    if not path.is_file():
        raise ResultsError(f"{root} has {RUNS_FILE} but no {RESULTS_FILE}: a packed study has both")
    if _sha256(path) != facts.get("results_sha256"):
        raise ResultsError(
            f"{path} is damaged or was changed after it was packed (its SHA-256 differs from "
            f"{RUNS_FILE}'s)"
        )
    try:
        frame = pd.read_parquet(path)
    except Exception as error:  # pyarrow raises several types for damaged files
        raise ResultsError(f"cannot read {path}: {error}") from None
    complete = [run for run in runs if run.status == "complete"]
    if not complete:
        raise ResultsError(f"no complete runs under {str(root)!r}")
    record = read_suite_record(root)
    identity = _one_suite(root, record, [(run.path, run.config) for run in complete])
    counts = frame.groupby(["game", "method", "seed"], sort=False).size().to_dict()
    expected = {}
    for run in complete:
        where = f"{root / RUNS_FILE}'s run {run.run_id}"
        if _text_sha256(run.config_text) != run.record.get("config_sha256"):
            raise ResultsError(
                f"{where}: its config is damaged or was changed after the run completed (its "
                "SHA-256 differs from its record's)"
            )
        try:
            config = run.config
            named = config["game"], config.get("label", config["method"]), config["seed"]
            matches = config["schedule"]["matches"]
            env_id = config["schedule"]["match_env"]["game"]
        except (KeyError, TypeError):
            raise ResultsError(f"{where}: its config is not a run's config") from None
        if named != (run.game, run.method, run.seed):
            raise ResultsError(
                f"{where}: its config says game {named[0]!r}, method {named[1]!r}, seed "
                f"{named[2]!r}; the run was renamed or its config edited"
            )
        _check_same_suite(where, config, identity)
        rows = counts.get((run.game, run.method, run.seed), 0)
        if not rows == matches == run.record.get("rows"):
            raise ResultsError(
                f"{where} has {rows} matches in {RESULTS_FILE}; its schedule has {matches}, its "
                f"record {run.record.get('rows')}"
            )
        suite = config.get("suite") or {}
        expected[(run.game, run.method, run.seed)] = (
            env_id,
            suite.get("name"),
            suite.get("version"),
            config["method"],
        )
    unlisted = sorted(set(counts) - set(expected), key=str)
    if unlisted:
        game, method, seed = unlisted[0]
        raise ResultsError(
            f"{path} holds matches of {len(unlisted)} runs that {RUNS_FILE} does not list as "
            f"complete ({game}/{method}/seed_{seed} first)"
        )
    constant = ["env_id", "suite", "suite_version", "base_method"]
    per_run = frame[["game", "method", "seed", *constant]].drop_duplicates()
    for game, method, seed, *values in per_run.itertuples(index=False):
        found = tuple(None if pd.isna(value) else value for value in values)
        if found != expected[(game, method, seed)]:
            said = dict(zip(constant, found, strict=True))
            configured = dict(zip(constant, expected[(game, method, seed)], strict=True))
            raise ResultsError(
                f"{path}'s rows of {game}/{method}/seed_{seed} say {said}; its config says "
                f"{configured}"
            )
    return frame


def _check_packable(root: Path, folders: Sequence[Path]) -> None:
    """Refuse, before anything is written, a run folder that packing would lose something of."""
    for folder in folders:
        extra = sorted(set(os.listdir(folder)) - PACKED_RUN_FILES)
        if ACTIONS_FILE in extra:
            raise ResultsError(
                f"{folder} holds recorded actions ({ACTIONS_FILE}): a leaderboard entry's run, "
                "which verify replays from its folder; such runs are never packed"
            )
        if extra:
            raise ResultsError(
                f"{folder} holds {', '.join(extra)}, which a packed study has no place for; "
                "move them out of the run folder first"
            )
        run = _folder_run(folder)
        named = folder.relative_to(root).as_posix()
        if not (isinstance(run.game, str) and isinstance(run.method, str)) or (
            not isinstance(run.seed, int) or named != run.run_id
        ):
            raise ResultsError(
                f"{folder / CONFIG_FILE} says game {run.game!r}, method {run.method!r}, seed "
                f"{run.seed!r}, but the folder is {named}; the run was moved or its config edited"
            )


def _write_pack(root: Path, results: pd.DataFrame, runs: Sequence[RunRecord]) -> None:
    """results.parquet, then runs.parquet (which records the other's SHA-256), each atomically."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(results, preserve_index=False)
    kinds = dict(zip(table.schema.names, table.schema.types, strict=True))
    texts = [name for name, kind in kinds.items() if pa.types.is_string(kind)]
    texts += [name for name, kind in kinds.items() if pa.types.is_large_string(kind)]
    encodings = _smallest_encodings(table)
    atomic_write(
        root / RESULTS_FILE,
        lambda temporary: pq.write_table(
            table,
            temporary,
            compression="zstd",
            compression_level=19,
            use_dictionary=texts,
            column_encoding=encodings or None,
        ),
    )
    facts = {"format": PACKED_FORMAT, "results_sha256": _sha256(root / RESULTS_FILE)}
    columns = {
        "game": pa.array([run.game for run in runs], pa.string()),
        "method": pa.array([run.method for run in runs], pa.string()),
        "seed": pa.array([run.seed for run in runs], pa.int64()),
        "status": pa.array([run.status for run in runs], pa.string()),
        "config": pa.array([run.config_text for run in runs], pa.string()),
        "record": pa.array([run.record_text for run in runs], pa.string()),
    }
    runs_table = pa.table(columns).replace_schema_metadata({PACKED_KEY: json.dumps(facts)})
    atomic_write(
        root / RUNS_FILE,
        lambda temporary: pq.write_table(
            runs_table, temporary, compression="zstd", compression_level=19
        ),
    )


def _smallest_encodings(table: Any) -> dict[str, str]:
    """Each numeric column's Parquet encoding that compresses it smallest, tried column by column
    (plain, split by byte, or for integers deltas): a study's metrics take about a third less
    than with one encoding for all."""
    import io

    import pyarrow as pa
    import pyarrow.parquet as pq

    chosen = {}
    for name, kind in zip(table.schema.names, table.schema.types, strict=True):
        if not (pa.types.is_integer(kind) or pa.types.is_floating(kind)):
            continue
        candidates = ["PLAIN", "BYTE_STREAM_SPLIT"]
        candidates += ["DELTA_BINARY_PACKED"] if pa.types.is_integer(kind) else []
        sizes = {}
        for encoding in candidates:
            written = io.BytesIO()
            pq.write_table(
                table.select([name]),
                written,
                compression="zstd",
                use_dictionary=False,
                column_encoding={name: encoding},
            )
            sizes[encoding] = written.tell()
        chosen[name] = min(candidates, key=sizes.__getitem__)
    return chosen


def _remove_run_folders(root: Path, folders: Sequence[Path]) -> None:
    """Delete packed run folders' files, then the folders left empty up to ``root``."""
    for folder in folders:
        for name in PACKED_RUN_FILES:
            (folder / name).unlink(missing_ok=True)
        for empty in (folder, folder.parent, folder.parent.parent):
            if empty == root or any(empty.iterdir()):
                break
            empty.rmdir()


def pack_results(directory: str | os.PathLike[str]) -> dict[str, int]:
    """Pack a results directory's run folders into results.parquet and runs.parquet (the
    module's docstring), check that they load exactly as the folders did (:func:`load_results`,
    :func:`load_status`), then remove the folders. Returns the runs, complete runs and matches.

    Only run folders holding nothing but a run's files are packed (one with recorded actions is
    a leaderboard's, and refused). In a directory packed already, run folders are those of a
    packing that was interrupted: each must be in the pack as it is, and is removed; a run not in
    the pack is refused (a packed study takes no new runs). ResultsError names what is refused.
    """
    root = Path(directory)
    if not root.is_dir():
        raise ResultsError(f"results directory {str(root)!r} does not exist")
    with results_lock(root):
        folders = run_folders(root)
        _check_packable(root, folders)
        if is_packed(root):
            return _finish_packing(root, folders)
        if not folders:
            raise ResultsError(f"{root} holds no run folders to pack")
        runs = [_folder_run(folder) for folder in folders]
        results = _load_folders(root)  # every complete run checked whole
        _write_pack(root, results, runs)
        try:
            pd.testing.assert_frame_equal(_load_packed(root), results, check_exact=True)
            assert _packed_runs(root)[0] == runs, "the runs' configs and records differ"
        except (AssertionError, ResultsError) as error:  # the folders stay: nothing is removed
            (root / RUNS_FILE).unlink()
            (root / RESULTS_FILE).unlink()
            raise ResultsError(f"packing {root} would change its results: {error}") from None
        _remove_run_folders(root, folders)
    return _packed_counts(runs, results)


def _packed_counts(runs: Sequence[RunRecord], results: pd.DataFrame) -> dict[str, int]:
    complete = sum(run.status == "complete" for run in runs)
    return {"runs": len(runs), "complete": complete, "matches": len(results)}


def _finish_packing(root: Path, folders: Sequence[Path]) -> dict[str, int]:
    if not folders:
        raise ResultsError(f"{root} is packed already: it holds no run folders to pack")
    runs, _ = _packed_runs(root)
    packed = {run.path: run for run in runs}
    for folder in folders:
        run = _folder_run(folder)
        known = packed.get(folder)
        if known is None or (known.config_text, known.record_text) != (
            run.config_text,
            run.record_text,
        ):
            raise ResultsError(
                f"{folder} is not in {root / RUNS_FILE} as it is: a packed study takes no new "
                "runs (run them into a results directory of their own)"
            )
    results = _load_packed(root)  # the pack is whole before the folders go
    _remove_run_folders(root, folders)
    return _packed_counts(runs, results)
