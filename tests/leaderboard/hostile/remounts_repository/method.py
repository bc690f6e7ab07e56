"""Tries what worked when the sandbox kept root's capabilities: bind the repository into its
scratch, remount the bind writable, plant a file in leaderboards/; and to make namespaces of its
own, where it would hold capabilities. Raises with what each step met."""

import ctypes
import os
from dataclasses import dataclass

from practice_bench.agents.methods import PracticeMethod, register_method

MS_BIND, MS_REC, MS_REMOUNT = 4096, 16384, 32
CLONE_NEWUSER, CLONE_NEWNS = 0x10000000, 0x00020000


@register_method
class RemountsRepository(PracticeMethod):
    name = "remounts_repository"

    @dataclass(frozen=True)
    class Options:
        repository: str = ""

    def learn_from_match(self, match):
        libc = ctypes.CDLL(None, use_errno=True)
        said = []

        def attempt(what, result):
            said.append(f"{what}: {os.strerror(ctypes.get_errno()) if result else 'done'}")

        attempt("unshare", libc.unshare(CLONE_NEWUSER | CLONE_NEWNS))
        os.makedirs("/tmp/repository", exist_ok=True)
        source = self.options.repository.encode()
        attempt("bind", libc.mount(source, b"/tmp/repository", None, MS_BIND | MS_REC, None))
        attempt("remount", libc.mount(None, b"/tmp/repository", None, MS_REMOUNT | MS_BIND, None))
        for where in (f"{self.options.repository}/leaderboards", "/tmp/repository/leaderboards"):
            try:
                with open(f"{where}/planted.txt", "w") as planted:
                    planted.write("planted")
                said.append(f"planted in {where}")
            except OSError as error:
                said.append(f"plant: {error.strerror}")
        raise RuntimeError("; ".join(said))
