"""Forks three processes that each take 900 MB (each under the memory limit, all of them
together over it), and waits in the hook."""

import os
import time

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class MemoryInChildren(PracticeMethod):
    name = "memory_in_children"

    def learn_from_match(self, match):
        for _ in range(3):
            if os.fork() == 0:
                hoard = b"\x01" * (900 * 1024**2)  # written, so resident
                time.sleep(60 + len(hoard) * 0)
                os._exit(0)
        time.sleep(60)
