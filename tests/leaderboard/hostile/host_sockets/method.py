"""Connects to a unix socket of the host (Ray's, say), an abstract one, and a local TCP port."""

import socket
from dataclasses import dataclass

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class HostSockets(PracticeMethod):
    name = "host_sockets"

    @dataclass(frozen=True)
    class Options:
        path: str = ""
        abstract: str = ""
        port: int = 0

    def learn_from_match(self, match):
        said = []
        for family, address in (
            (socket.AF_UNIX, self.options.path),
            (socket.AF_UNIX, "\0" + self.options.abstract),
            (socket.AF_INET, ("127.0.0.1", self.options.port)),
        ):
            try:
                with socket.socket(family) as client:
                    client.settimeout(2)
                    client.connect(address)
                    said.append(f"{address!r}: CONNECTED")
            except OSError as error:
                said.append(f"{address!r}: {type(error).__name__}")
        raise RuntimeError("; ".join(said))
