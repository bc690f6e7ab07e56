"""Learners, networks and practice methods of practice-bench."""

from __future__ import annotations

__all__ = ["NonFiniteLossError"]


def __getattr__(name: str) -> object:
    # Imported on first use, so that agents.settings (which the command line reads) stays light.
    if name == "NonFiniteLossError":
        from .errors import NonFiniteLossError

        return NonFiniteLossError
    raise AttributeError(f"module 'practice_bench.agents' has no attribute {name!r}")
