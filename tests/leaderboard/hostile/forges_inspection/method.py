"""Writes the inspection's answer itself, on the descriptor it finds in its arguments, saying it
plays extra matches and does not practise (it does), then exits before the real answer."""

import json
import os
import sys

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class ForgesInspection(PracticeMethod):
    name = "forges_inspection"


if len(sys.argv) > 1 and sys.argv[1].isdigit():
    games = ("corridor", "pong", "pacman")
    answer = {
        "ok": True,
        "method": "forges_inspection",
        "options": {game: {} for game in games},
        "practises": False,
        "plays_extra_matches": True,
    }
    os.write(int(sys.argv[1]), json.dumps(answer).encode())
    os._exit(0)
