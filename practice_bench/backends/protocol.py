"""The messages between the local backend's driver and its worker slots (backends/zygote.py):
length-prefixed JSON objects.

Nothing that crosses from a worker slot (a sandbox, when scoring) can execute as it is read: a
message is one JSON object of at most a stated number of bytes, which :mod:`json` turns into
dicts, lists, strings and numbers only; backends/messages.py then checks every field before the
driver uses any of it. A message over its size, or one that is not a JSON object, raises
:class:`ProtocolError` before more than its header is buffered.
"""

from __future__ import annotations

import json
import os
import struct
from collections.abc import Mapping
from typing import IO, Any, BinaryIO

HEADER = struct.Struct("!Q")  # a message's length
CONTROL_LIMIT = 1 << 16  # bytes: a "ready", "progress" or "stop" message, and the default
SCRATCH_VARIABLE = "PRACTICE_BENCH_SCRATCH"
# "1": the slot runs every run in its own process, one after another (perf only, see zygote.py).
REUSE_VARIABLE = "PRACTICE_BENCH_REUSE_PROCESS"
# "1": each run gets namespaces and limits of its own inside the slot (backends/isolation.py).
ISOLATE_VARIABLE = "PRACTICE_BENCH_ISOLATE_RUNS"


class ProtocolError(ValueError):
    """A message that breaks the protocol: too large, not JSON, not an object, or (in
    backends/messages.py) a field of the wrong kind. The sender is not to be believed again."""


def encode(message: Mapping[str, Any]) -> bytes:
    """One message, framed: its length, then its UTF-8 JSON (NaN as JSON's NaN extension)."""
    data = json.dumps(message, separators=(",", ":")).encode()
    return HEADER.pack(len(data)) + data


def decode(data: bytes) -> dict[str, Any]:
    """A message's body as a dict; ProtocolError for anything else."""
    try:
        message = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as error:
        raise ProtocolError(f"a message that is not JSON ({type(error).__name__})") from None
    if not isinstance(message, dict) or not isinstance(message.get("kind"), str):
        raise ProtocolError("a message that is not a JSON object with a 'kind'")
    return message


def send(stream: IO[bytes], message: Mapping[str, Any]) -> None:
    stream.write(encode(message))
    stream.flush()


def _read_exactly(stream: BinaryIO, size: int) -> bytes:
    chunks, left = [], size
    while left:
        chunk = stream.read(left)
        if not chunk:
            raise EOFError("the stream ended inside a message")
        chunks.append(chunk)
        left -= len(chunk)
    return b"".join(chunks)


def receive(stream: BinaryIO, limit: int = CONTROL_LIMIT) -> dict[str, Any]:
    """The next message, or EOFError where the stream ends."""
    (size,) = HEADER.unpack(_read_exactly(stream, HEADER.size))
    if size > limit:
        raise ProtocolError(f"a message of {size:,} bytes, over the limit of {limit:,}")
    return decode(_read_exactly(stream, size))


def task_path(task: Any) -> str:
    """``module:name`` of a module-level task function, which the zygote imports."""
    return f"{task.__module__}:{task.__qualname__}"


class Relay:
    """Whole messages from a non-blocking pipe, as they arrive: read from the descriptor itself,
    so that nothing waits in a buffer that select() cannot see. ``limit`` bounds one message's
    bytes (what the reader buffers); the reader may change it between messages."""

    def __init__(self, descriptor: int, limit: int = CONTROL_LIMIT) -> None:
        self.descriptor = descriptor
        self.limit = limit
        self.buffer = bytearray()

    def messages(self) -> tuple[list[dict[str, Any]], bool]:
        """What arrived since the last call, and whether the pipe has ended; ProtocolError at
        the first message over the limit or not JSON (the messages before it are lost with it:
        the sender is not to be believed)."""
        ended = False
        try:
            chunk = os.read(self.descriptor, 1 << 20)
            ended = not chunk
            self.buffer += chunk
        except BlockingIOError:
            pass
        found = []
        while len(self.buffer) >= HEADER.size:
            (size,) = HEADER.unpack_from(self.buffer)
            if size > self.limit:
                raise ProtocolError(
                    f"a message of {size:,} bytes, over the limit of {self.limit:,}"
                )
            if len(self.buffer) < HEADER.size + size:
                break
            found.append(decode(bytes(self.buffer[HEADER.size : HEADER.size + size])))
            del self.buffer[: HEADER.size + size]
        return found, ended
