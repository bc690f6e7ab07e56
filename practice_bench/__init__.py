"""practice-bench: a PettingZoo benchmark suite for practice-match reinforcement learning."""

from __future__ import annotations

from importlib import metadata

try:
    __version__ = metadata.version("practice-bench")
except metadata.PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
