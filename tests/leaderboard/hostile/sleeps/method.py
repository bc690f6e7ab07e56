"""Never returns from a hook."""

import time

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class Sleeps(PracticeMethod):
    name = "sleeps"

    def learn_from_match(self, match):
        time.sleep(10**6)
