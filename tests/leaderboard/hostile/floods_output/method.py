"""Prints 200 MB as it is imported and 50 MB in a hook, to fill the driver's memory."""

import sys

from practice_bench.agents.methods import PracticeMethod, register_method

for _ in range(200):
    sys.stdout.write("x" * (1 << 20))
    sys.stderr.write("\x1b]0;a terminal title\x07" * 1000)


@register_method
class FloodsOutput(PracticeMethod):
    name = "floods_output"

    def learn_from_match(self, match):
        if not getattr(self, "flooded", False):
            self.flooded = True
            for _ in range(50):
                print("y" * (1 << 20))
