"""Writes 2 GiB to its scratch folder (TMPDIR), which lived on the host's /tmp."""

import os
import tempfile

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class FillsTmp(PracticeMethod):
    name = "fills_tmp"

    def learn_from_match(self, match):
        block = b"x" * (1 << 20)
        with open(os.path.join(tempfile.gettempdir(), "filler"), "wb") as filler:
            for _ in range(2048):
                filler.write(block)
                filler.flush()
