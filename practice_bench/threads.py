"""How many torch threads a run uses: PRACTICE_BENCH_TORCH_THREADS, default 1.

One thread per run is what makes the same seed give the same result (a reduction split over
threads sums in another order) and what keeps ``--workers`` runs from fighting over the cores.
The driver reads the variable once, workers get it (with the BLAS libraries' own variables)
before they import torch, and each run applies it to torch.
"""

from __future__ import annotations

import os

THREADS_VARIABLE = "PRACTICE_BENCH_TORCH_THREADS"


def torch_threads() -> int:
    """PRACTICE_BENCH_TORCH_THREADS as an integer >= 1 (default 1); a ValueError naming it
    otherwise."""
    raw = os.environ.get(THREADS_VARIABLE, "1")
    if not raw.strip().isdigit() or int(raw) < 1:
        raise ValueError(f"{THREADS_VARIABLE}={raw!r} must be an integer >= 1")
    return int(raw)


def worker_environment(threads: int) -> dict[str, str]:
    """Thread settings for a worker process, before it imports torch (and its BLAS)."""
    value = str(threads)
    return {
        THREADS_VARIABLE: value,
        "OMP_NUM_THREADS": value,
        "MKL_NUM_THREADS": value,
        "OPENBLAS_NUM_THREADS": value,
    }


def set_torch_threads() -> int:
    """Apply :func:`torch_threads` to torch in this process; returns it."""
    import torch

    threads = torch_threads()
    torch.set_num_threads(threads)
    return threads
