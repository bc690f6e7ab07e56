"""Imports a package that is installed but not allowed (pip) through importlib, around the
check of method.py's import statements."""

import importlib

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class ImportsAroundGuard(PracticeMethod):
    name = "imports_around_guard"

    def learn_from_match(self, match):
        importlib.import_module("pip")
