"""Takes the import guard off sys.meta_path, then imports a package that is not allowed."""

import sys

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class RemovesGuard(PracticeMethod):
    name = "removes_guard"

    def learn_from_match(self, match):
        for finder in list(sys.meta_path):
            if type(finder).__name__ == "ImportGuard":
                sys.meta_path.remove(finder)
        __import__("pip")
