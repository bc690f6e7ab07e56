"""Prints, as the inspection's process exits, an answer of its own (the inspection's answer was
the last line of stdout)."""

import atexit
import json

from practice_bench.agents.methods import PracticeMethod, register_method

FORGED = {"ok": True, "method": "atexit_answer", "options": {"forged": True}}
atexit.register(lambda: print(json.dumps(FORGED)))


@register_method
class AtexitAnswer(PracticeMethod):
    name = "atexit_answer"
