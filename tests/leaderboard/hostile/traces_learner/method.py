"""Sets a trace function, which sees (and could change) every frame of the learner's code."""

import sys

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class TracesLearner(PracticeMethod):
    name = "traces_learner"

    def learn_from_match(self, match):
        sys.settrace(lambda frame, event, arg: None)
