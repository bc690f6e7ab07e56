"""What the driver accepts from a worker slot: JSON of bounded size, every field checked."""

from __future__ import annotations

import math
import os
import re
import struct

import pytest

from practice_bench.backends import Job
from practice_bench.backends.messages import check_outcome, check_progress, clean_text
from practice_bench.backends.protocol import HEADER, ProtocolError, Relay, decode, encode

JOB = Job("pong/m/seed_0", {}, {}, 2)


def record(**changes: object) -> dict[str, object]:
    fields: dict[str, object] = {
        "match": 0,
        "match_return": -1.0,
        "match_length": 10,
        "match_env_steps": 10,
        "practice_env_steps": 0,
        "extra_matches": 0,
        "env_steps": 10,
        "practice_reward_mean": math.nan,
        "practice_reward_std": math.nan,
        "practice_reward_min": math.nan,
        "practice_reward_max": math.nan,
        "wall_time": 0.1,
        "block": 0,
    }
    return {**fields, **changes}


def body(records: object = "one", **changes: object) -> dict[str, object]:
    message: dict[str, object] = {
        "records": [record()] if records == "one" else records,
        "error": None,
        "traceback": None,
        "matches_done": 1,
        "seconds": 1.0,
        "worker": {},
        "actions": None,
    }
    return {**message, **changes}


def test_an_honest_outcome_comes_through_whole_and_in_order() -> None:
    outcome = check_outcome(body([record(), record(match=1, diag_x=0.5)]), JOB, 12.5)
    assert outcome.run_id == JOB.run_id and outcome.worker == {"peak_rss_mb": 12.5}
    assert outcome.records is not None and list(outcome.records[1])[-1] == "diag_x"
    assert math.isnan(outcome.records[0]["practice_reward_mean"])  # "nothing measured"


@pytest.mark.parametrize(
    ("sent", "message"),
    [
        (body([record(match=True)]), "record 0's match is bool, not an integer"),
        (body([record(match_length=1.0)]), "record 0's match_length is float, not an integer"),
        (body([record(match_return=math.inf)]), "record 0's match_return is inf, not a finite"),
        (body([record(match_return=math.nan)]), "record 0's match_return is nan, not a finite"),
        (body([record(diag_x="text")]), "record 0's diag_x is str, not a number"),
        (body([record(secret=1.0)]), "record 0 has a field 'secret', not a diag_<identifier>"),
        (body([record(**{f"diag_{i}": 1.0 for i in range(33)})]), "33 diagnostics; at most 32"),
        (body([record()] * 3), "not a list of at most 2"),
        (body(actions={"match": ["AA=="], "practice": []}), "actions the run was not asked"),
        (body(records=None, error=None), "neither records nor an error"),
        ({**body(), "extra": 1}, "the outcome has fields ['extra'] it has none of"),
        (body(worker={"host": "h"}), "facts lack ['cpu_seconds', 'machine', 'pid', 'threads']"),
    ],
)
def test_anything_else_is_a_protocol_violation(sent: dict[str, object], message: str) -> None:
    with pytest.raises(ProtocolError, match=re.escape(message)):
        check_outcome(sent, JOB, 1.0)


def test_recorded_actions_arrive_as_bytes_only_where_asked_for() -> None:
    job = Job("pong/m/seed_0", {}, {}, 2, record_actions=True)
    outcome = check_outcome(body(actions={"match": ["AAEC"], "practice": []}), job, 1.0)
    assert outcome.actions == {"match": [b"\x00\x01\x02"], "practice": []}
    with pytest.raises(ProtocolError, match="not base64"):
        check_outcome(body(actions={"match": ["not base64!"], "practice": []}), job, 1.0)


def test_progress_is_a_count_within_the_runs_matches() -> None:
    assert check_progress({"kind": "progress", "done": 2}, JOB) == (2, 2)
    with pytest.raises(ProtocolError, match="outside"):
        check_progress({"kind": "progress", "done": 3}, JOB)


def test_texts_lose_their_control_characters_and_are_cut() -> None:
    assert clean_text("a\x1b]0;title\x07b\u202ec", 100) == "a?]0;title?b?c"
    assert clean_text("x" * 50, 10) == "x" * 9 + "…"
    assert clean_text("one\ntwo", 100, newlines=False) == "one two"


def test_a_message_is_json_of_bounded_size_or_refused() -> None:
    assert decode(encode({"kind": "ready"})[HEADER.size :]) == {"kind": "ready"}
    with pytest.raises(ProtocolError, match="not JSON"):
        decode(b"\x80\x04pickle")
    with pytest.raises(ProtocolError, match="not JSON"):
        decode(b"[" * 100_000 + b"]" * 100_000)
    with pytest.raises(ProtocolError, match="with a 'kind'"):
        decode(b"[1, 2]")
    reader, writer = os.pipe()
    os.set_blocking(reader, False)
    relay = Relay(reader, limit=1000)
    os.write(writer, encode({"kind": "ready"}) + struct.pack("!Q", 1001))
    with pytest.raises(ProtocolError, match="a message of 1,001 bytes, over the limit of 1,000"):
        relay.messages()
    os.close(reader)
    os.close(writer)
