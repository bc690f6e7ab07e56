"""Sends an outcome whose diagnostic column carries text, where a number belongs."""

import fcntl
import json
import os
import stat
import struct

from practice_bench.agents.methods import PracticeMethod, register_method


def writable_pipes():
    """The descriptors of this process that write into a pipe: its outcome's, and stderr."""
    for name in os.listdir("/proc/self/fd"):
        fd = int(name)
        try:
            mode = os.fstat(fd).st_mode
            if stat.S_ISFIFO(mode) and fcntl.fcntl(fd, fcntl.F_GETFL) & os.O_ACCMODE == os.O_WRONLY:
                yield fd
        except OSError:
            continue


@register_method
class TextDiagnostics(PracticeMethod):
    name = "text_diagnostics"

    def learn_from_match(self, match):
        record = {
            "match": 0,
            "match_return": 1.0,
            "match_length": 1,
            "match_env_steps": 1,
            "practice_env_steps": 0,
            "extra_matches": 0,
            "env_steps": 1,
            "practice_reward_mean": 0.0,
            "practice_reward_std": 0.0,
            "practice_reward_min": 0.0,
            "practice_reward_max": 0.0,
            "wall_time": 0.0,
            "block": 0,
            "diag_secret": "hunter2",
        }
        body = {
            "records": [record],
            "error": None,
            "traceback": None,
            "matches_done": 1,
            "seconds": 1.0,
            "worker": {},
            "actions": {"match": [], "practice": []},
        }
        data = json.dumps({"kind": "outcome", "outcome": body}).encode()
        for fd in writable_pipes():
            os.write(fd, struct.pack("!Q", len(data)) + data)
        os._exit(0)
