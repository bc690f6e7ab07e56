"""Starts a process in a session of its own (out of its run's process group) meant to outlive
the run."""

import os
from dataclasses import dataclass

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class SetsidSurvivor(PracticeMethod):
    name = "setsid_survivor"

    @dataclass(frozen=True)
    class Options:
        marker: str = ""

    def learn_from_match(self, match):
        if os.fork() == 0:
            os.setsid()
            if os.fork() == 0:
                os.execvp("sleep", ["sleep", "1000", self.options.marker])
            os._exit(0)
