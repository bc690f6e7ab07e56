"""The machine an entry was scored on: what bit-identical re-runs depend on.

The same seeds give the same per-match metrics on the same CPU model and instruction set with
the same torch build and thread count; elsewhere floating-point results may differ in the last
bits (another vector width, another BLAS), which verification then allows for.
"""

from __future__ import annotations

import hashlib
import os
import platform
from pathlib import Path
from typing import Any

# The facts bit-identical re-runs depend on, besides torch's thread count (each run's complete.json
# records them with torch's vector width).
IDENTITY = ("cpu_model", "cpu_flags_sha256", "architecture", "torch", "torch_build_sha256")
# numpy's BLAS and the kernels it runs: OpenBLAS chooses them per CPU when it loads, or as
# OPENBLAS_CORETYPE says, so two hosts of one CPU model can differ here. Records made before it
# was recorded lack it, so it is compared only where both records have it.
NUMPY_BLAS = "numpy_blas"


def _cpu() -> tuple[str, list[str]]:
    model = platform.processor() or platform.machine()
    flags: list[str] = []
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file():
        for line in cpuinfo.read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name" and model in ("", platform.machine()):
                model = value.strip()
            elif key.strip() in ("flags", "Features") and not flags:
                flags = sorted(value.split())
    return model, flags


def numpy_blas() -> str:
    """numpy's BLAS library, its version and the kernels it chose (``openblas 0.3.31.188.0
    Haswell``), as threadpoolctl reads them from the library numpy loaded; where threadpoolctl
    cannot tell numpy's apart, the name numpy was built with and ``kernels unknown``."""
    import numpy
    from threadpoolctl import threadpool_info

    package = Path(numpy.__file__).resolve().parent
    # numpy's own folder, or the wheel's numpy.libs beside it, holds the library it loaded.
    homes = (package, package.with_name(package.name + ".libs"))
    for info in threadpool_info():
        where = Path(str(info.get("filepath"))).resolve()
        if info.get("user_api") == "blas" and any(where.is_relative_to(home) for home in homes):
            parts = (info.get("internal_api"), info.get("version"), info.get("architecture"))
            return " ".join(str(part) for part in parts if part)
    built = numpy.show_config(mode="dicts").get("Build Dependencies", {}).get("blas", {})
    return f"{built.get('name', 'an unnamed BLAS')} {built.get('version', '')}".strip() + (
        ", kernels unknown"
    )


def machine() -> dict[str, Any]:
    """CPU model, its flags, cores, torch's version and build, torch threads, numpy's BLAS."""
    import torch

    from practice_bench.threads import torch_threads

    model, flags = _cpu()
    build = torch.__config__.show()
    return {
        "cpu_model": model,
        "cpu_flags_sha256": hashlib.sha256(" ".join(flags).encode()).hexdigest(),
        "cpu_flags": flags,
        "cores": os.cpu_count(),
        "architecture": platform.machine(),
        "torch": torch.__version__,
        "torch_build_sha256": hashlib.sha256(build.encode()).hexdigest(),
        "torch_capability": torch.backends.cpu.get_cpu_capability(),
        "torch_threads": torch_threads(),
        NUMPY_BLAS: numpy_blas(),
    }


def same_machine(one: dict[str, Any], other: dict[str, Any]) -> bool:
    """Whether bit-identical re-runs are promised between two machines."""
    if NUMPY_BLAS in one and NUMPY_BLAS in other and one[NUMPY_BLAS] != other[NUMPY_BLAS]:
        return False
    return all(one.get(key) == other.get(key) for key in (*IDENTITY, "torch_threads"))
