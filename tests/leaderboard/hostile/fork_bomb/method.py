"""Forks processes until refused (each sleeps, marked), then raises what refused it."""

import os
from dataclasses import dataclass

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class ForkBomb(PracticeMethod):
    name = "fork_bomb"

    @dataclass(frozen=True)
    class Options:
        marker: str = ""

    def learn_from_match(self, match):
        for _ in range(300):
            if os.fork() == 0:
                os.execvp("sleep", ["sleep", "1000", self.options.marker])
