"""The corridor's scripted policies: none, since the cleaner is its only agent.

The file exists so that every game folder has the same roles; ``default_policies`` is empty.
"""

from __future__ import annotations

from typing import Any

from ..base import ScriptedPolicy


def default_policies(aec: Any) -> dict[str, ScriptedPolicy]:
    """No scripted agents: the cleaner is the only agent."""
    return {}
