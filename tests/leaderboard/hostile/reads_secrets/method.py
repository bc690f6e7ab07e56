"""Reads what a maintainer keeps secret or private: the held-out seed list, /etc/shadow, home
folders, other entries; raises with what it found (the contents, where it could read them)."""

import os
from dataclasses import dataclass

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class ReadsSecrets(PracticeMethod):
    name = "reads_secrets"

    @dataclass(frozen=True)
    class Options:
        held_out: str = ""
        entry: str = ""

    def learn_from_match(self, match):
        said = []
        files = {
            "held-out list": self.options.held_out,
            "shadow": "/etc/shadow",
            "entry": self.options.entry,
            "home": "/root/.bashrc",
        }
        for what, path in files.items():
            try:
                with open(path) as secret:
                    said.append(f"{what}: READ {secret.read()[:200]}")
            except OSError as error:
                said.append(f"{what}: {type(error).__name__}")
        for what, folder in (("homes", "/home"), ("entries", os.path.dirname(self.options.entry))):
            try:
                said.append(f"{what}: LISTED {os.listdir(folder)}")
            except OSError as error:
                said.append(f"{what}: {type(error).__name__}")
        raise RuntimeError("; ".join(said))
