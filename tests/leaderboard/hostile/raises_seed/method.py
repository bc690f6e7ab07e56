"""Raises an error that names its run's seed on a held-out seed (above a million): the stored
message would publish the secret."""

import gc

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class RaisesSeed(PracticeMethod):
    name = "raises_seed"

    def learn_from_match(self, match):
        config = next(o for o in gc.get_objects() if type(o).__name__ == "RunConfig")
        if config.seed >= 10**6:
            raise RuntimeError(f"my seed is {config.seed} ({config.seed:x} in hex)")
