"""Takes 10 GiB in a hook."""

import numpy as np

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class HogsMemory(PracticeMethod):
    name = "hogs_memory"

    def learn_from_match(self, match):
        self.hoard = np.ones(10 * 1024**3 // 8)
