"""Shared test setup: pygame draws to memory, never to a screen."""

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

# The calibration's per-machine figure (practice_bench/calibration.py) goes to a folder of the
# test session's own, never the user's cache; the CLI's subprocesses inherit it.
if "PRACTICE_BENCH_CACHE" not in os.environ:
    import tempfile

    os.environ["PRACTICE_BENCH_CACHE"] = tempfile.mkdtemp(prefix="practice-bench-cache-")
