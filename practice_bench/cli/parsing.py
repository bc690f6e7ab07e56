"""The parsing of the command line's values: seeds, names, method and learner options; and the
limits and defaults the commands share."""

from __future__ import annotations

import json
import re
from collections import Counter
from collections.abc import Sequence
from typing import Any

DEFAULT_SUITE = "quick"  # what `practice-bench run` runs without --suite (a CPU is enough)


# The shipped suites, spelled out so that --help needs no import of the suites (a test holds it
# to practice_bench.suites.known_suites()).
SUITE_NAMES = "smoke, quick, paper, repro"


MAX_REPLICATES = 100_000  # more bootstrap replicates change no digit the report prints


MAX_SEEDS = 10_000  # per sweep: no study runs more; a typo like 0-1000000 is caught at once


def parse_seeds(text: str) -> list[int]:
    """Seeds from "0-4" (inclusive range), "0,3,5", or a mix ("0-2,7"); at most MAX_SEEDS; clear
    errors otherwise."""
    from practice_bench.agents.settings import shown

    seeds: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if re.fullmatch(r"\d+", part):
            seeds.append(int(part))
        elif match := re.fullmatch(r"(\d+)-(\d+)", part):
            low, high = int(match[1]), int(match[2])
            if low > high:
                raise ValueError(f"seed range {part!r} is empty: write it low-high, e.g. 0-4")
            if high - low + 1 + len(seeds) > MAX_SEEDS:  # checked before the range is made
                raise ValueError(f"seeds {shown(text)}: at most {MAX_SEEDS:,} seeds in one sweep")
            seeds.extend(range(low, high + 1))
        else:
            raise ValueError(
                f"seeds {shown(text)}: {shown(part)} is not a seed (an integer >= 0) or a range "
                "like 0-4"
            )
    if len(seeds) > MAX_SEEDS:
        raise ValueError(f"seeds {shown(text)}: at most {MAX_SEEDS:,} seeds in one sweep")
    if len(set(seeds)) != len(seeds):
        repeated = sorted(seed for seed, times in Counter(seeds).items() if times > 1)
        raise ValueError(f"seeds {shown(text)} repeat {shown(repeated)}")
    return seeds


def parse_names(text: str, what: str) -> list[str]:
    names = [name.strip() for name in text.split(",") if name.strip()]
    if not names:
        raise ValueError(f"no {what} given")
    if len(set(names)) != len(names):
        raise ValueError(f"{what} {text!r} repeat a name")
    return names


def _json_or_text(raw: str) -> Any:
    try:
        return json.loads(raw)
    except json.JSONDecodeError:
        return raw


def parse_method_options(items: Sequence[str], methods: Sequence[str]) -> dict[str, dict[str, Any]]:
    """``["meta_gradient.match_samples=previous"]`` -> {"meta_gradient": {"match_samples": ...}}.

    Values are read as JSON when they parse (numbers, true/false), else kept as strings; each is
    then checked against the method's Options.
    """
    from practice_bench.agents.methods.registry import get_method, make_options

    options: dict[str, dict[str, Any]] = {}
    for item in items:
        found = re.fullmatch(r"(\w+)\.(\w+)=(.*)", item)
        if not found:
            raise ValueError(f"method option {item!r} must look like METHOD.NAME=VALUE")
        method, name, raw = found[1], found[2], found[3]
        if method not in methods:
            raise ValueError(f"method option {item!r} is for {method!r}, which is not being run")
        options.setdefault(method, {})[name] = _json_or_text(raw)
    for method, values in options.items():
        make_options(get_method(method), values)  # raises, naming the allowed options
    return options


def parse_learner_options(items: Sequence[str]) -> dict[str, Any]:
    """``["entropy_coefficient=0.05"]`` -> {"entropy_coefficient": 0.05}.

    The names are checked against each game's learner when the runs are planned.
    """
    values: dict[str, Any] = {}
    for item in items:
        name, separator, raw = item.partition("=")
        if not separator or not name.isidentifier():
            raise ValueError(f"learner option {item!r} must look like NAME=VALUE")
        values[name] = _json_or_text(raw)
    return values
