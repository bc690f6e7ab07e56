"""A sandboxed run computes what an unsandboxed one does on the same machine: the host's choices
of numerical kernels reach it (practice_bench/backends/sandbox.py, KERNEL_VARIABLES), and no
other variable of the driver's does, and a sandbox that computes otherwise is refused. Skipped,
with the reason, where the sandbox is missing."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from practice_bench.backends.sandbox import KERNEL_VARIABLES, find_sandbox

SANDBOX, SANDBOX_NOTE = find_sandbox()
# End to end (fresh processes, sandboxes, kernels, installs): `make test-integration`; CI runs it.
pytestmark = [pytest.mark.integration, pytest.mark.skipif(SANDBOX is None, reason=SANDBOX_NOTE)]

# numpy's float32 products of the sizes a learner's acting path multiplies (OpenBLAS picks its
# kernels by OPENBLAS_CORETYPE; on an AVX-512 host "Haswell" gives other bits than its own), and
# what the process sees of the variables.
PROBE = """
import hashlib, json, os
import numpy as np
generator = np.random.default_rng(0)
digest = hashlib.sha256()
for rows in (1, 2, 5, 16, 64, 257):
    a = generator.standard_normal((rows, 300)).astype(np.float32)
    b = generator.standard_normal((300, 64)).astype(np.float32)
    digest.update((a @ b).tobytes())
names = ("OPENBLAS_CORETYPE", "PRACTICE_BENCH_NOT_PASSED")
print(json.dumps({"digest": digest.hexdigest(), "seen": {n: os.environ.get(n) for n in names}}))
"""


def probe(sandboxed: bool) -> dict[str, object]:
    command = [sys.executable, "-c", PROBE]
    if sandboxed:
        assert SANDBOX is not None
        command = [*SANDBOX.command(), *command]
    done = subprocess.run(command, capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1])  # type: ignore[no-any-return]


@pytest.mark.parametrize("core", ["Haswell", None])
def test_a_sandboxed_process_takes_the_drivers_kernels(
    monkeypatch: pytest.MonkeyPatch, core: str | None
) -> None:
    assert "OPENBLAS_CORETYPE" in KERNEL_VARIABLES
    if core is None:
        monkeypatch.delenv("OPENBLAS_CORETYPE", raising=False)
    else:
        monkeypatch.setenv("OPENBLAS_CORETYPE", core)
    monkeypatch.setenv("PRACTICE_BENCH_NOT_PASSED", "driver only")
    outside, inside = probe(sandboxed=False), probe(sandboxed=True)
    assert inside["seen"] == {"OPENBLAS_CORETYPE": core, "PRACTICE_BENCH_NOT_PASSED": None}
    assert inside["digest"] == outside["digest"]


def test_a_sandbox_that_computes_otherwise_is_refused() -> None:
    from practice_bench.backends.jobs import machine_facts
    from practice_bench.backends.sandbox import _probe
    from practice_bench.leaderboard.machine import NUMPY_BLAS

    assert SANDBOX is not None
    assert _probe(SANDBOX) is None
    here = machine_facts()[NUMPY_BLAS]
    if not here.startswith("openblas"):
        pytest.skip(f"numpy's BLAS here is {here!r}: no OpenBLAS kernels to set otherwise")
    other = "Sandybridge" if not here.endswith(" Sandybridge") else "Haswell"
    # A sandbox that took other kernels than the driver's would part from the bench's runs.
    problem = _probe(SANDBOX, {"OPENBLAS_CORETYPE": other})
    assert problem is not None and "computes on other kernels than the driver" in problem
    assert other in problem
