"""Expanding games x methods x seeds into runs, and executing a run into its results folder."""

from __future__ import annotations

import dataclasses
import json
import platform
import re
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from practice_bench.agents.methods import get_method, make_options
from practice_bench.agents.reinforce import ReinforceConfig
from practice_bench.games import get_game
from practice_bench.results import (
    is_complete,
    read_config,
    run_directory,
    write_config,
    write_metrics,
)
from practice_bench.schedule import SCHEDULED, paper_schedule
from practice_bench.training import MatchRecord, RunConfig, run


def parse_seeds(text: str) -> list[int]:
    """Seeds from "0-4" (inclusive range), "0,3,5", or a mix ("0-2,7"); clear errors otherwise."""
    seeds: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if re.fullmatch(r"\d+", part):
            seeds.append(int(part))
        elif match := re.fullmatch(r"(\d+)-(\d+)", part):
            low, high = int(match[1]), int(match[2])
            if low > high:
                raise ValueError(f"seed range {part!r} is empty: write it low-high, e.g. 0-4")
            seeds.extend(range(low, high + 1))
        else:
            raise ValueError(
                f"seeds {text!r}: {part!r} is not a seed (an integer >= 0) or a range like 0-4"
            )
    duplicates = sorted({seed for seed in seeds if seeds.count(seed) > 1})
    if duplicates:
        raise ValueError(f"seeds {text!r} repeat {duplicates}")
    return seeds


def parse_names(text: str, what: str) -> list[str]:
    names = [name.strip() for name in text.split(",") if name.strip()]
    if not names:
        raise ValueError(f"no {what} given")
    return names


def parse_method_options(items: Sequence[str], methods: Sequence[str]) -> dict[str, dict[str, Any]]:
    """``["meta_gradient.match_samples=previous"]`` -> {"meta_gradient": {"match_samples": ...}}.

    Values are read as JSON when they parse (numbers, true/false), else kept as strings.
    """
    options: dict[str, dict[str, Any]] = {}
    for item in items:
        found = re.fullmatch(r"(\w+)\.(\w+)=(.*)", item)
        if not found:
            raise ValueError(f"method option {item!r} must look like METHOD.NAME=VALUE")
        method, name, raw = found[1], found[2], found[3]
        if method not in methods:
            raise ValueError(f"method option {item!r} is for {method!r}, which is not being run")
        try:
            value = json.loads(raw)
        except json.JSONDecodeError:
            value = raw
        options.setdefault(method, {})[name] = value
    for method, values in options.items():
        make_options(get_method(method), values)  # raises, naming the allowed options
    return options


def parse_learner_options(items: Sequence[str]) -> ReinforceConfig:
    """``["entropy_coefficient=0.05"]`` -> the learner's settings with those changed."""
    fields = {field.name for field in dataclasses.fields(ReinforceConfig)}
    values: dict[str, Any] = {}
    for item in items:
        name, separator, raw = item.partition("=")
        if not separator or not name:
            raise ValueError(f"learner option {item!r} must look like NAME=VALUE")
        if name not in fields:
            raise ValueError(f"unknown learner option {name!r}; the learner's: {sorted(fields)}")
        try:
            value = json.loads(raw)
        except json.JSONDecodeError:
            value = raw
        values[name] = tuple(value) if isinstance(value, list) else value
    try:
        return ReinforceConfig(**values)
    except TypeError as error:
        raise ValueError(f"learner options {values}: {error}") from None


def expand_runs(
    games: Sequence[str],
    methods: Sequence[str],
    seeds: Sequence[int],
    matches: int | None = None,
    method_options: Mapping[str, Mapping[str, Any]] | None = None,
    learner: ReinforceConfig | None = None,
) -> list[RunConfig]:
    """One RunConfig per game x method x seed, on each game's paper schedule."""
    for game in games:
        get_game(game)  # raises, naming the registered games
        if get_game(game).name not in SCHEDULED:
            raise ValueError(
                f"game {game!r} has no schedule yet; games that run: {', '.join(SCHEDULED)}"
            )
    for method in methods:
        get_method(method)  # raises, naming the registered methods
    options = method_options or {}
    return [
        RunConfig(
            paper_schedule(game, matches),
            method,
            seed,
            dict(options.get(method, {})),
            learner or ReinforceConfig(),
        )
        for game in games
        for method in methods
        for seed in seeds
    ]


def run_folder(out: Path, config: RunConfig) -> Path:
    return run_directory(out, _game_name(config), config.method, config.seed)


def _game_name(config: RunConfig) -> str:
    return get_game(config.schedule.match_env.game).name


def recorded_config(config: RunConfig) -> dict[str, Any]:
    """The run's config as config.json records it: the spec, the game, and the versions."""
    import numpy
    import torch

    from practice_bench import __version__

    return {
        **config.to_dict(),
        "game": _game_name(config),
        "versions": {
            "practice_bench": __version__,
            "torch": torch.__version__,
            "numpy": numpy.__version__,
            "python": platform.python_version(),
        },
    }


def is_done(config: RunConfig, out: Path) -> bool:
    """Whether ``config`` is complete under ``out``; a complete run of another config raises.

    A folder holding a complete run with a different config is never overwritten or mixed in.
    """
    folder = run_folder(out, config)
    if not is_complete(folder):
        return False
    previous = read_config(folder)
    as_written = json.loads(json.dumps(recorded_config(config)))  # tuples become lists
    previous.pop("versions", None)
    as_written.pop("versions", None)
    if previous != as_written:
        raise ValueError(
            f"{folder} holds a complete run with a different config; use another --out"
        )
    return True


def execute(
    config: RunConfig, out: Path, on_match: Callable[[MatchRecord], None] | None = None
) -> Path | None:
    """Run ``config`` into its folder under ``out``; None when it is complete there already."""
    if is_done(config, out):
        return None
    folder = run_folder(out, config)
    write_config(folder, recorded_config(config))
    records = []
    for record in run(config):
        records.append(record)
        if on_match is not None:
            on_match(record)
    write_metrics(folder, records)
    return folder
