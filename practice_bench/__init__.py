"""practice-bench: a PettingZoo benchmark suite for practice-match reinforcement learning."""

from __future__ import annotations

from importlib import metadata

try:
    __version__ = metadata.version("practice-bench")
except metadata.PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0+unknown"

__all__ = ["__version__", "load_results"]


def __getattr__(name: str) -> object:
    # load_results is imported on first use: pandas should not load with every env import.
    if name == "load_results":
        from practice_bench.results import load_results

        return load_results
    raise AttributeError(f"module 'practice_bench' has no attribute {name!r}")
