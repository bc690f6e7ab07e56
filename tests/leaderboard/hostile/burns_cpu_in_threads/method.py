"""Computes in three threads at once, in a hook, for longer than the run's time limit in CPU
seconds."""

import hashlib
import threading
import time

from practice_bench.agents.methods import PracticeMethod, register_method

DATA = b"x" * (1 << 24)


def spin(seconds):
    end = time.time() + seconds
    while time.time() < end:
        hashlib.sha256(DATA).digest()  # sha256 lets go of the interpreter: threads run at once


@register_method
class BurnsCpuInThreads(PracticeMethod):
    name = "burns_cpu_in_threads"

    def learn_from_match(self, match):
        for _ in range(2):
            threading.Thread(target=spin, args=(60,), daemon=True).start()
        spin(60)
