"""extra_matches: no practice; the practice budgets are spent on additional matches instead."""

from __future__ import annotations

from .base import PracticeMethod, register_method


@register_method
class ExtraMatches(PracticeMethod):
    """The paper's Question 4: the others' practice time spent on matches, so env steps match.

    Every practice period of the schedule is played in the match env, with extrinsic reward and
    the learner's match updates, for the env steps the practice would take (a budget in episodes
    counts each at the practice env's full length, its max_cycles: PacMan's 3 practice episodes
    are 300 match steps). A run's records count the extra episodes in ``extra_matches``.
    """

    name = "extra_matches"
    practises = False
    plays_extra_matches = True
