"""The results store: one folder per run, holding its config and its per-match metrics.

Layout under a results directory ``DIR``::

    DIR/<game>/<method>/seed_<seed>/config.json     the run's full config, written first
    DIR/<game>/<method>/seed_<seed>/metrics.parquet one row per match, written last

Both files are written atomically (a temporary file in the same folder, then a rename), so a
folder with ``metrics.parquet`` holds a complete run and a crash never leaves half a file.
:func:`load_results` reads every complete run into one tidy DataFrame.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Iterable, Mapping
from dataclasses import asdict
from pathlib import Path
from typing import Any

import pandas as pd

CONFIG_FILE = "config.json"
METRICS_FILE = "metrics.parquet"
# The identifying columns load_results puts first, then the metrics in MatchRecord's order.
ID_COLUMNS = ("game", "env_id", "method", "seed")


class ResultsError(ValueError):
    """A results directory that cannot be read as results (missing, empty or corrupted)."""


def run_directory(out: Path, game: str, method: str, seed: int) -> Path:
    return Path(out) / game / method / f"seed_{seed}"


def _atomic_write(path: Path, write: Any) -> None:
    """Write through ``write(temporary_path)``, then rename over ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(handle)
    try:
        write(Path(temporary))
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def write_config(directory: Path, config: Mapping[str, Any]) -> None:
    text = json.dumps(config, indent=2, sort_keys=True)
    _atomic_write(directory / CONFIG_FILE, lambda path: path.write_text(text + "\n"))


def read_config(directory: Path) -> dict[str, Any]:
    path = Path(directory) / CONFIG_FILE
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as error:
        raise ResultsError(f"cannot read {path}: {error}") from None


def write_metrics(directory: Path, records: Iterable[Any]) -> None:
    """Write a run's per-match records (dataclasses) as Parquet; the run is complete after this."""
    frame = pd.DataFrame([asdict(record) for record in records])
    _atomic_write(directory / METRICS_FILE, lambda path: frame.to_parquet(path, index=False))


def is_complete(directory: Path) -> bool:
    return (Path(directory) / METRICS_FILE).is_file()


def load_results(directory: str | os.PathLike[str]) -> pd.DataFrame:
    """Every complete run under ``directory`` as one tidy DataFrame, one row per run x match.

    Columns: game, env_id, method, seed, then the per-match metrics (match 0-based, match_return,
    match_length, match_env_steps, practice_env_steps, extra_matches, env_steps (cumulative
    practice + match steps), practice_reward_mean/std/min/max, wall_time). Sorted by game, method,
    seed, match. Raises ResultsError when the directory is missing, holds no complete run, or a
    file cannot be read.
    """
    root = Path(directory)
    if not root.is_dir():
        raise ResultsError(f"results directory {str(root)!r} does not exist")
    frames = []
    for metrics_path in sorted(root.glob(f"*/*/seed_*/{METRICS_FILE}")):
        run = metrics_path.parent
        config = read_config(run)
        try:
            frame = pd.read_parquet(metrics_path)
        except Exception as error:  # pyarrow raises several types for damaged files
            raise ResultsError(f"cannot read {metrics_path}: {error}") from None
        env_id = config["schedule"]["match_env"]["game"]
        frame.insert(0, "seed", int(config["seed"]))
        frame.insert(0, "method", config["method"])
        frame.insert(0, "env_id", env_id)
        frame.insert(0, "game", config.get("game", env_id.rsplit("_v", 1)[0]))
        frames.append(frame)
    if not frames:
        raise ResultsError(f"no complete runs under {str(root)!r} (no */*/seed_*/{METRICS_FILE})")
    results = pd.concat(frames, ignore_index=True)
    return results.sort_values(["game", "method", "seed", "match"], ignore_index=True)
