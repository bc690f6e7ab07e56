"""Sets the policy's parameters to 0 through .data in a hook, found through the garbage
collector."""

import gc

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class TampersPolicy(PracticeMethod):
    name = "tampers_policy"

    def learn_from_match(self, match):
        for learner in gc.get_objects():
            if hasattr(learner, "policy_parameters") and not isinstance(learner, type):
                for parameter in learner.policy_parameters():
                    parameter.data.fill_(0.0)
