"""The machine record: numpy's BLAS kernels are in it, read from the library the process loaded,
and two records that name different kernels are not the same machine."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from practice_bench.leaderboard.machine import NUMPY_BLAS, machine, same_machine


def blas_under(coretype: str) -> str:
    """numpy's BLAS as machine() records it in a fresh process told to use ``coretype``."""
    code = "import json; from practice_bench.leaderboard.machine import numpy_blas; "
    code += "print(json.dumps(numpy_blas()))"
    made = subprocess.run(
        [sys.executable, "-c", code],
        env={**os.environ, "OPENBLAS_CORETYPE": coretype},
        capture_output=True,
        text=True,
        check=True,
    )
    return str(json.loads(made.stdout))


def numpy_loaded_openblas() -> bool:
    """Whether threadpoolctl sees an OpenBLAS that numpy's wheel brought (the kernels set)."""
    import numpy  # noqa: F401  (loaded: threadpoolctl reports loaded libraries)
    from threadpoolctl import threadpool_info

    return any(
        info.get("internal_api") == "openblas" and "numpy" in str(info.get("filepath"))
        for info in threadpool_info()
    )


def test_the_record_names_the_kernels_numpy_loaded() -> None:
    if not numpy_loaded_openblas():
        pytest.skip("numpy here did not load an OpenBLAS of its own, whose kernels this sets")
    assert machine()[NUMPY_BLAS].startswith("openblas ")
    # OpenBLAS takes its kernels from OPENBLAS_CORETYPE when set: the record must follow it.
    assert blas_under("Haswell").endswith(" Haswell")
    assert blas_under("Sandybridge").endswith(" Sandybridge")


def test_other_kernels_are_another_machine_and_old_records_still_compare() -> None:
    here = machine()
    assert same_machine(here, dict(here))
    assert not same_machine(here, {**here, NUMPY_BLAS: "openblas 0.3.31 SkylakeX"})
    # A record made before the BLAS was recorded is compared on everything else.
    older = {key: value for key, value in here.items() if key != NUMPY_BLAS}
    assert same_machine(here, older) and same_machine(older, here)
    assert not same_machine(here, {**older, "cpu_model": "another CPU"})
