"""The messages between the local backend's driver and its worker slots (backends/zygote.py):
length-prefixed pickles over a pipe."""

from __future__ import annotations

import os
import pickle
import struct
from typing import Any, BinaryIO

HEADER = struct.Struct("!Q")  # a message's length
SCRATCH_VARIABLE = "PRACTICE_BENCH_SCRATCH"
# "1": the slot runs every run in its own process, one after another (perf only, see zygote.py).
REUSE_VARIABLE = "PRACTICE_BENCH_REUSE_PROCESS"


def send(stream: BinaryIO, message: Any) -> None:
    data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(HEADER.pack(len(data)) + data)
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


def receive(stream: BinaryIO) -> Any:
    """The next message, or EOFError where the stream ends."""
    return pickle.loads(_read_exactly(stream, HEADER.unpack(_read_exactly(stream, HEADER.size))[0]))


def task_path(task: Any) -> str:
    """``module:name`` of a module-level task function, which the zygote imports."""
    return f"{task.__module__}:{task.__qualname__}"


class Relay:
    """Whole messages from a non-blocking pipe, as they arrive: read from the descriptor itself,
    so that nothing waits in a buffer that select() cannot see."""

    def __init__(self, descriptor: int) -> None:
        self.descriptor = descriptor
        self.buffer = b""

    def messages(self) -> tuple[list[Any], bool]:
        """What arrived since the last call, and whether the pipe has ended."""
        ended = False
        try:
            chunk = os.read(self.descriptor, 1 << 20)
            ended = not chunk
            self.buffer += chunk
        except BlockingIOError:
            pass
        found = []
        while len(self.buffer) >= HEADER.size:
            (size,) = HEADER.unpack(self.buffer[: HEADER.size])
            if len(self.buffer) < HEADER.size + size:
                break
            found.append(pickle.loads(self.buffer[HEADER.size : HEADER.size + size]))
            self.buffer = self.buffer[HEADER.size + size :]
        return found, ended
