"""The backends' shared checks: the errors a backend that cannot start raises."""

from __future__ import annotations

from typing import Annotated

from annotated_types import Ge, Le

from practice_bench.agents.settings import check_value
from practice_bench.threads import torch_threads

# Runs at once on one machine: past this, runs only wait on each other and memory runs out.
WORKERS_PER_CORE = 4
POLL_S = 0.1  # how long the driver waits for an outcome before it looks at progress again


class BackendError(ValueError):
    """A backend that cannot start: bad settings, Ray missing, an unreachable cluster."""


def check_workers(workers: int, most: int | None = None) -> int:
    """``workers`` as an integer >= 1 and, where ``most`` is given, <= it."""
    bound = Annotated[int, Ge(1)] if most is None else Annotated[int, Ge(1), Le(most)]
    try:
        return int(check_value("--workers", workers, bound))
    except ValueError as error:
        raise BackendError(str(error)) from None


def threads_or_error() -> int:
    """Torch threads per worker (practice_bench.threads); a BackendError for a bad variable."""
    try:
        return torch_threads()
    except ValueError as error:
        raise BackendError(str(error)) from None
