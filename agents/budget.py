"""A budget of env steps or whole episodes: how much a match or a practice period plays."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, Literal

from annotated_types import Ge, Le

from .settings import check_fields

UNITS = ("steps", "episodes")


@dataclass(frozen=True)
class Budget:
    """``amount`` env steps or whole episodes (for practice, 0: none).

    With ``unit="steps"`` exactly ``amount`` steps are played, the last episode cut when the
    budget runs out; with ``"episodes"`` that many whole episodes.
    """

    # The bound is a typo's, no study's: the paper practises 3,000 steps a match.
    amount: Annotated[int, Ge(0), Le(10_000_000)] = 0
    unit: Literal["steps", "episodes"] = "episodes"

    def __post_init__(self) -> None:
        check_fields(self)

    def steps(self, episode_steps: int) -> int:
        """The env steps this budget plays when an episode lasts ``episode_steps``."""
        return self.amount if self.unit == "steps" else self.amount * episode_steps

    def to_dict(self) -> dict[str, Any]:
        return {"amount": self.amount, "unit": self.unit}
