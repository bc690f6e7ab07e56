"""Raises in every run: its entry has no complete run, which verify and build must take."""

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class AlwaysFails(PracticeMethod):
    name = "always_fails"

    def learn_from_match(self, match):
        raise RuntimeError("this method always fails")
