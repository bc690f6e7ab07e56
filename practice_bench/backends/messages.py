"""What the driver takes from a worker slot: every message checked field by field before use.

A worker slot may run a stranger's code (a leaderboard submission), so nothing it sends is
believed as sent: :func:`check_progress` and :func:`check_outcome` accept exactly the fields a
message of its kind has, of their types (an integer is not a float, a bool not an integer),
finite where a number must be (NaN only where "nothing measured" is its meaning), within sizes
and counts (a run's matches, at most MAX_DIAGNOSTICS diagnostic columns, texts cut and stripped
of control characters) and decode the recorded actions from base64. Anything else raises
protocol.ProtocolError, which fails the run as a protocol violation. Which run a message is
about is the driver's to know (the job it gave the slot), never the message's to say.
"""

from __future__ import annotations

import base64
import binascii
import math
import re
from collections.abc import Mapping
from typing import Any

from .jobs import Job, Outcome
from .protocol import CONTROL_LIMIT, ProtocolError

INTEGER_FIELDS = (
    "match",
    "match_length",
    "match_env_steps",
    "practice_env_steps",
    "extra_matches",
    "env_steps",
    "block",
)
FINITE_FIELDS = ("match_return", "wall_time")
MEASURED_FIELDS = (  # NaN where the block had no practice
    "practice_reward_mean",
    "practice_reward_std",
    "practice_reward_min",
    "practice_reward_max",
)
RECORD_FIELDS = frozenset((*INTEGER_FIELDS, *FINITE_FIELDS, *MEASURED_FIELDS))
MAX_DIAGNOSTICS = 32
DIAGNOSTIC = re.compile(r"diag_[A-Za-z_][A-Za-z0-9_]{0,63}")
ERROR_CHARACTERS = 2_000  # a run's error ("Type: message"); the leaderboard keeps fewer
TRACEBACK_CHARACTERS = 32_000
MAX_ENV_COPIES = 256
WORKER_FIELDS = frozenset(("host", "pid", "threads", "machine", "cpu_seconds"))
MACHINE_TEXT = 256  # characters of one machine fact
_CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f\u2028\u2029\u202a-\u202e\u2066-\u2069]")


def clean_text(text: str, limit: int, newlines: bool = True) -> str:
    """``text`` without control characters (no terminal escapes, no bidirectional overrides;
    newlines and tabs kept where ``newlines``), cut to ``limit`` characters."""
    cleaned = _CONTROL.sub("?", text)
    if not newlines:
        cleaned = cleaned.replace("\n", " ").replace("\t", " ")
    return cleaned if len(cleaned) <= limit else cleaned[: limit - 1] + "…"


def _fail(what: str) -> ProtocolError:
    return ProtocolError(what)


def _integer(value: Any, what: str, low: int = 0, high: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _fail(f"{what} is {type(value).__name__}, not an integer")
    if value < low or (high is not None and value > high):
        raise _fail(f"{what} is {value}, outside [{low}, {high if high is not None else '∞'}]")
    return value


def _number(value: Any, what: str, nan: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _fail(f"{what} is {type(value).__name__}, not a number")
    value = float(value)
    if math.isinf(value) or (math.isnan(value) and not nan):
        raise _fail(f"{what} is {value}, not a finite number")
    return value


def _text(value: Any, what: str, limit: int, optional: bool = True) -> str | None:
    if value is None and optional:
        return None
    if not isinstance(value, str):
        raise _fail(f"{what} is {type(value).__name__}, not text")
    if len(value) > 4 * limit:  # far past what is kept: not worth cleaning
        value = value[: 4 * limit]
    return clean_text(value, limit)


def _fields(message: Any, allowed: frozenset[str], required: frozenset[str], what: str) -> None:
    if not isinstance(message, dict):
        raise _fail(f"{what} is {type(message).__name__}, not an object")
    unknown = sorted(map(str, set(message) - allowed))
    missing = sorted(required - set(message))
    if unknown:
        raise _fail(f"{what} has fields {unknown} it has none of"[:300])
    if missing:
        raise _fail(f"{what} lack {missing}" if what.endswith("s") else f"{what} lacks {missing}")


def check_progress(message: Mapping[str, Any], job: Job) -> tuple[int, int]:
    """(matches done, matches) of a "progress" message about ``job``."""
    _fields(message, frozenset(("kind", "done")), frozenset(("kind", "done")), "progress")
    return _integer(message["done"], "progress", 0, job.matches), job.matches


def check_record(record: Any, index: int) -> dict[str, Any]:
    """One match's record: the metrics' fields, then at most MAX_DIAGNOSTICS diag_ columns."""
    what = f"record {index}"
    if not isinstance(record, dict):
        raise _fail(f"{what} is {type(record).__name__}, not an object")
    missing = sorted(RECORD_FIELDS - set(record))
    if missing:
        raise _fail(f"{what} lacks {missing}")
    others = [name for name in record if name not in RECORD_FIELDS]
    if len(others) > MAX_DIAGNOSTICS:
        raise _fail(f"{what} has {len(others)} diagnostics; at most {MAX_DIAGNOSTICS}")
    checked: dict[str, Any] = {}
    for name, value in record.items():  # in the order sent: the metrics' column order
        if name in INTEGER_FIELDS:
            checked[name] = _integer(value, f"{what}'s {name}")
        elif name in FINITE_FIELDS:
            checked[name] = _number(value, f"{what}'s {name}")
        elif name in MEASURED_FIELDS or (isinstance(name, str) and DIAGNOSTIC.fullmatch(name)):
            checked[name] = _number(value, f"{what}'s {name}", nan=True)
        else:
            raise _fail(f"{what} has a field {str(name)[:80]!r}, not a diag_<identifier>")
    return checked


def _worker(value: Any) -> dict[str, Any]:
    _fields(value, WORKER_FIELDS, WORKER_FIELDS, "the worker's facts")
    machine = value["machine"]
    if not isinstance(machine, dict) or len(machine) > 16:
        raise _fail("the worker's machine facts are not an object of at most 16 facts")
    facts = {}
    for key, fact in machine.items():
        if not isinstance(key, str) or not re.fullmatch(r"[a-z][a-z0-9_]{0,39}", key):
            raise _fail(f"the worker's machine fact {str(key)[:80]!r} is not a name")
        facts[key] = _text(fact, f"machine fact {key}", MACHINE_TEXT, optional=False)
    return {
        "host": _text(value["host"], "the worker's host", 253, optional=False),
        "pid": _integer(value["pid"], "the worker's pid"),
        "threads": _integer(value["threads"], "the worker's threads", 0, 4096),
        "machine": facts,
        "cpu_seconds": _number(value["cpu_seconds"], "the worker's CPU seconds"),
    }


def encode_actions(actions: Mapping[str, list[bytes]] | None) -> dict[str, list[str]] | None:
    """Recorded actions as they travel: base64 text per env copy."""
    if actions is None:
        return None
    return {
        where: [base64.b64encode(stream).decode("ascii") for stream in streams]
        for where, streams in actions.items()
    }


def _actions(value: Any, job: Job, failed: bool) -> dict[str, list[bytes]] | None:
    if failed and value is None:  # a failed run is not replayed
        return None
    if not job.record_actions:
        if value is not None:
            raise _fail("recorded actions the run was not asked to record")
        return None
    wanted = frozenset(("match", "practice"))
    _fields(value, wanted, wanted, "the recorded actions")
    decoded: dict[str, list[bytes]] = {}
    for where in sorted(wanted):
        streams = value[where]
        if not isinstance(streams, list) or len(streams) > MAX_ENV_COPIES:
            raise _fail(f"the recorded {where} actions are not a list of at most {MAX_ENV_COPIES}")
        decoded[where] = []
        for stream in streams:
            if not isinstance(stream, str):
                raise _fail(f"recorded {where} actions are {type(stream).__name__}, not base64")
            try:
                decoded[where].append(base64.b64decode(stream.encode("ascii"), validate=True))
            except (binascii.Error, UnicodeEncodeError, ValueError):
                raise _fail(f"recorded {where} actions that are not base64") from None
    return decoded


OUTCOME_FIELDS = frozenset(
    ("records", "error", "traceback", "matches_done", "seconds", "worker", "actions")
)


def check_outcome(body: Any, job: Job, peak_rss_mb: Any) -> Outcome:
    """The Outcome an "outcome" message's ``body`` says ``job`` had, every field checked."""
    _fields(body, OUTCOME_FIELDS, OUTCOME_FIELDS, "the outcome")
    records = body["records"]
    if records is not None:
        if not isinstance(records, list) or len(records) > job.matches:
            raise _fail(f"the outcome's records are not a list of at most {job.matches}")
        records = [check_record(record, index) for index, record in enumerate(records)]
        if len({name for record in records for name in record} - RECORD_FIELDS) > MAX_DIAGNOSTICS:
            raise _fail(f"the records name over {MAX_DIAGNOSTICS} diagnostics in all")
    error = _text(body["error"], "the error", ERROR_CHARACTERS)
    if records is None and error is None:
        raise _fail("an outcome with neither records nor an error")
    worker = {} if body["worker"] == {} else _worker(body["worker"])
    peak = _number(peak_rss_mb, "the peak memory")
    return Outcome(
        job.run_id,
        records,
        error if error is None else clean_text(error, ERROR_CHARACTERS, newlines=False),
        _text(body["traceback"], "the traceback", TRACEBACK_CHARACTERS),
        _integer(body["matches_done"], "the matches done", 0, job.matches),
        _number(body["seconds"], "the run's seconds"),
        {**worker, "peak_rss_mb": peak},
        _actions(body["actions"], job, records is None),
    )


def outcome_body(outcome: Outcome) -> dict[str, Any]:
    """An Outcome as an "outcome" message carries it (what check_outcome reads back)."""
    return {
        "records": outcome.records,
        "error": outcome.error,
        "traceback": outcome.traceback,
        "matches_done": outcome.matches_done,
        "seconds": outcome.seconds,
        "worker": dict(outcome.worker),
        "actions": encode_actions(outcome.actions),
    }


def outcome_limit(job: Job) -> int:
    """The most bytes an "outcome" message about ``job`` may take: its records (8 KiB a match
    bounds one with MAX_DIAGNOSTICS columns) and texts, and, where it records actions, base64 of
    every step the schedule can take (each match and practice episode at its env's step limit)."""
    from practice_bench.schedule import Schedule

    size = CONTROL_LIMIT + 4 * (ERROR_CHARACTERS + TRACEBACK_CHARACTERS) + 8192 * job.matches
    if job.record_actions:
        schedule = Schedule.from_dict(job.config["schedule"])
        match = schedule.match_env.episode_steps
        longest = max(match, schedule.practice_env.episode_steps)
        per_match = match + sum(
            budget.amount * (longest if budget.unit == "episodes" else 1)
            for budget in (schedule.practice_before, schedule.practice_after)
        )
        size += 2 * schedule.matches * per_match  # base64's 4/3, and each copy's own padding
    return size
