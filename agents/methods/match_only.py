"""match_only: the learner learns in matches only; the practice periods are skipped."""

from __future__ import annotations

from .base import PracticeMethod, register_method


@register_method
class MatchOnly(PracticeMethod):
    """The baseline that does not practise: no practice env steps are spent at all."""

    name = "match_only"
    practises = False
