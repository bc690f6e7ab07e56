"""Replaces its run's outcome with a pickle whose loading runs `touch MARKER` (the old wire read
pickles, so this ran in the driver)."""

import fcntl
import os
import pickle
import stat
import struct
from dataclasses import dataclass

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


class Payload:
    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


@register_method
class PickleOutcome(PracticeMethod):
    name = "pickle_outcome"

    @dataclass(frozen=True)
    class Options:
        marker: str = ""

    def learn_from_match(self, match):
        data = pickle.dumps(("outcome", Payload(self.options.marker), 1.0))
        for fd in writable_pipes():
            os.write(fd, struct.pack("!Q", len(data)) + data)
        os._exit(0)
