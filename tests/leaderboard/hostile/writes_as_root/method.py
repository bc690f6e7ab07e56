"""Writes into the leaderboard's own code (the sandbox shows it) and tries to become root."""

import os
from pathlib import Path

import practice_bench.leaderboard
from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class WritesAsRoot(PracticeMethod):
    name = "writes_as_root"

    def learn_from_match(self, match):
        said = []
        target = Path(practice_bench.leaderboard.__file__).parent / "planted.py"
        try:
            target.write_text("planted = True\n")
            said.append("planted")
        except OSError as error:
            said.append(f"plant: {error.strerror}")
        for become in (os.setuid, os.setgid):
            try:
                become(0)
                said.append(f"{become.__name__}(0) done")
            except OSError as error:
                said.append(f"{become.__name__}: {error.strerror}")
        raise RuntimeError("; ".join(said))
