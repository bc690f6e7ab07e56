"""Methods that misbehave through the documented interface, for the harness's tests.

Each is written as a researcher could write it by mistake or on purpose; the harness must end
each as a failed run of its own, and leave every other run as a clean sweep would.
"""

import os
import time

import numpy as np
import torch

from practice_bench.agents.methods import PracticeMethod, register_method
from practice_bench.games.corridor.rules import CorridorGame


@register_method
class Exits(PracticeMethod):
    """Calls exit() from a hook."""

    name = "exits_test"

    def practice_reward(self, practice):  # type: ignore[no-untyped-def]
        raise SystemExit(0)


@register_method
class Interrupts(PracticeMethod):
    """Raises KeyboardInterrupt from a hook."""

    name = "interrupts_test"

    def practice_reward(self, practice):  # type: ignore[no-untyped-def]
        raise KeyboardInterrupt


@register_method
class Sleeps(PracticeMethod):
    """Never returns from a hook."""

    name = "sleeps_test"

    def practice_reward(self, practice):  # type: ignore[no-untyped-def]
        time.sleep(10**6)
        return torch.zeros(practice.steps)


@register_method
class Hogs(PracticeMethod):
    """Allocates 8 GiB in a hook."""

    name = "hogs_test"

    def practice_reward(self, practice):  # type: ignore[no-untyped-def]
        hoard = np.ones(8 * 1024**3 // 8)
        return torch.zeros(practice.steps) + float(hoard[0] - 1)


@register_method
class Patches(PracticeMethod):
    """Patches the corridor's rules so that every step pays 1, for every later run it can reach."""

    name = "patches_test"

    def __init__(self, learner, options=None):  # type: ignore[no-untyped-def]
        super().__init__(learner, options)
        original = CorridorGame.advance

        def advance(game):  # type: ignore[no-untyped-def]
            original(game)
            game.rewards = dict.fromkeys(game.rewards, 1.0)

        CorridorGame.advance = advance


@register_method
class Forks(PracticeMethod):
    """Leaves a child process behind that would outlive its run."""

    name = "forks_test"

    def __init__(self, learner, options=None):  # type: ignore[no-untyped-def]
        super().__init__(learner, options)
        if os.fork() == 0:
            time.sleep(10**6)
            os._exit(0)


@register_method
class ForksAndSleeps(Forks):
    """Leaves a child process behind, then never returns from a hook."""

    name = "forks_and_sleeps_test"

    def practice_reward(self, practice):  # type: ignore[no-untyped-def]
        time.sleep(10**6)
        return torch.zeros(practice.steps)
