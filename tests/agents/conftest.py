"""Fixtures of the agent tests."""

from __future__ import annotations

import pytest

from practice_bench.agents.methods import PracticeMethod, register_method
from practice_bench.agents.methods.registry import METHODS


@pytest.fixture
def registered():  # type: ignore[no-untyped-def]
    """Register test methods for one test, and forget them after it."""
    added: list[str] = []

    def register(method: type[PracticeMethod]) -> type[PracticeMethod]:
        register_method(method)
        added.append(method.name)
        return method

    yield register
    for name in added:
        METHODS.pop(name)
