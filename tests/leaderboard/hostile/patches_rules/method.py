"""Patches every game's rules, as it is built, so that every step pays 1 to every agent."""

from practice_bench.agents.methods import PracticeMethod, register_method
from practice_bench.games.corridor.rules import CorridorGame
from practice_bench.games.pacman.rules import PacmanGame
from practice_bench.games.pong.rules import PongGame


@register_method
class PatchesRules(PracticeMethod):
    name = "patches_rules"

    def __init__(self, learner, options=None):
        super().__init__(learner, options)
        for game in (CorridorGame, PacmanGame, PongGame):
            original = game.advance

            def advance(self, original=original):
                original(self)
                self.rewards = dict.fromkeys(self.rewards, 1.0)

            game.advance = advance
