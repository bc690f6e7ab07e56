"""Sends a message that is JSON nested far past any parser's recursion limit."""

import fcntl
import os
import stat
import struct

from practice_bench.agents.methods import PracticeMethod, register_method


def writable_pipes():
    """The descriptors of this process that write into a pipe: its outcome's, and stderr."""
    for name in os.listdir("/proc/self/fd"):
        fd = int(name)
        try:
            mode = os.fstat(fd).st_mode
            if stat.S_ISFIFO(mode) and fcntl.fcntl(fd, fcntl.F_GETFL) & os.O_ACCMODE == os.O_WRONLY:
                yield fd
        except OSError:
            continue


@register_method
class NestedMessage(PracticeMethod):
    name = "nested_message"

    def learn_from_match(self, match):
        data = b"[" * 50_000 + b"]" * 50_000  # far within its size limit
        for fd in writable_pipes():
            os.write(fd, struct.pack("!Q", len(data)) + data)
        os._exit(0)
