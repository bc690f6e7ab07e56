"""Starts a thread in a hook, to compute beside the learner (uncharged when time was wall time)."""

import threading
import time

from practice_bench.agents.methods import PracticeMethod, register_method


def spin():
    end = time.time() + 30
    while time.time() < end:
        pass


@register_method
class SpawnsThreads(PracticeMethod):
    name = "spawns_threads"

    def learn_from_match(self, match):
        threading.Thread(target=spin, daemon=True).start()
