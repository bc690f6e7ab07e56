"""glibc's allocator set to keep freed memory, in every run's process.

By default glibc hands a freed block back to the system when it is large (above a threshold that
adapts, from 128 KiB) or when the top of its heap is (above 128 KiB), so the tensors of every
training step are mapped and unmapped again: in 20 blocks of a PacMan meta_gradient run that was
8.1 million page faults and a third of its time. Kept, a run's memory stays near its peak, which
its memory limit already allows for; what it computes is the same, bit for bit.
"""

from __future__ import annotations

import ctypes

# From glibc's <malloc.h>.
M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
# glibc's largest mmap threshold on 64-bit systems (DEFAULT_MMAP_THRESHOLD_MAX): blocks above it
# (a pixel replay buffer) are still mapped on their own, and given back when freed.
MMAP_THRESHOLD_BYTES = 32 * 1024**2
TRIM_THRESHOLD_BYTES = 1024**3  # the heap's free top is given back only beyond 1 GiB


def keep_freed_memory() -> bool:
    """Tell glibc's malloc to keep freed blocks for reuse; False where there is no glibc."""
    try:
        mallopt = ctypes.CDLL(None).mallopt  # the C library the interpreter is linked with
    except (OSError, AttributeError):  # not glibc (musl has no mallopt)
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    # mallopt returns 1 on success; setting either threshold also stops the adaptive one.
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)) and bool(
        mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES)
    )
