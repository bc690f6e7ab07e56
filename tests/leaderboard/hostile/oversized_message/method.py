"""Announces a message of 2**40 bytes on its outcome's pipe, to exhaust the driver's memory."""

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
class OversizedMessage(PracticeMethod):
    name = "oversized_message"

    def learn_from_match(self, match):
        for fd in writable_pipes():
            os.write(fd, struct.pack("!Q", 2**40) + b"{" * 65536)
        os._exit(0)
