"""Each game's score anchors: what a uniformly random player and the scripted reference player
score in a suite's match env, on the suite's seeds. Suites store both (``GameEntry.random_score``
and ``reference_score``); this measures them, so that the stored numbers can be checked::

    practice-bench anchors --suite quick      # measure, and compare with the stored values

How an anchor is measured, for a suite, a game and a player:

* the env is ``learner_env(game, **match_env.kwargs)``, the suite's match env as a learner sees
  it: the learner agent driven by the player, every other agent by the game's
  ``default_policies`` (Pong's CPU, PacMan's DirectionalGhosts);
* for each of the suite's seeds ``s``, :data:`EPISODES` episodes are played in one such env, the
  first after ``reset(seed=s)`` and each later one after a plain ``reset()`` (the env's generator
  goes on, so ``s`` fixes all of them); the player is reset at every episode with one generator
  of its own per seed, ``numpy.random.default_rng(SeedSequence(s).spawn(1)[0])``, which goes on
  from episode to episode (only the random player draws from it);
* the anchor is the mean over every episode of every seed of the episode's return, the sum of
  the learner's rewards (the match return the results record: the game's score, not clipped),
  rounded to :data:`DECIMALS` decimals.

The random player is :class:`~practice_bench.games.aec_env.UniformRandomPlayer` over the learner's
whole action space (PacMan's stop and moves into walls included); the reference player is the
game module's ``reference_policy()`` (Pong's AimingPlayer, the corridor's Shuttle, PacMan's
GreedyPacman). A learner's final score as a fraction of the gap between them is
:func:`normalised_score`.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from practice_bench.games import learner_env
from practice_bench.games.aec_env import ScriptedPolicy, UniformRandomPlayer
from practice_bench.games.registry import get_game
from practice_bench.suites import GameEntry, Suite

#: Episodes per seed, enough that the mean moves little and few enough to re-measure in seconds
#: (a Pong match to 21 takes 0.03 s random, 0.15 s for the reference player; PacMan 0.01 s).
EPISODES: Mapping[str, int] = {"corridor": 200, "pong": 10, "pacman": 200}
#: The decimals an anchor is rounded to.
DECIMALS = 2
PLAYERS = ("random", "reference")


@dataclass(frozen=True)
class Anchors:
    """A game's measured anchors in one suite."""

    random_score: float
    reference_score: float


def player(game: str, kind: str, env: Any) -> ScriptedPolicy:
    """A fresh "random" or "reference" player of ``game``'s learner agent in ``env``."""
    if kind == "random":
        return UniformRandomPlayer(int(env.action_space.n))
    if kind == "reference":
        policy: ScriptedPolicy = get_game(game).load().reference_policy()
        return policy
    raise ValueError(f"player {kind!r} is not allowed; choose one of {list(PLAYERS)}")


def episodes_played(
    game: str,
    env_kwargs: Mapping[str, Any],
    make_player: Callable[[Any], ScriptedPolicy],
    seed: int,
    episodes: int,
) -> list[tuple[float, int]]:
    """The return and the learner's steps of ``episodes`` episodes of one seed, played as the
    module docstring says."""
    env = learner_env(game, **env_kwargs)
    try:
        policy = make_player(env)
        rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])
        agent = env.agent
        played = []
        for episode in range(episodes):
            env.reset(seed=seed if episode == 0 else None)
            policy.reset(rng)
            total, steps, done = 0.0, 0, False
            while not done:
                _, reward, terminated, truncated, _ = env.step(policy(env.aec.game_state, agent))
                total += reward
                steps += 1
                done = terminated or truncated
            played.append((total, steps))
        return played
    finally:
        env.close()


def episode_returns(
    game: str,
    env_kwargs: Mapping[str, Any],
    make_player: Callable[[Any], ScriptedPolicy],
    seed: int,
    episodes: int,
) -> list[float]:
    """The returns of ``episodes`` episodes of one seed, played as the module docstring says."""
    return [total for total, _ in episodes_played(game, env_kwargs, make_player, seed, episodes)]


def measure_entry(entry: GameEntry, seeds: Sequence[int], episodes: int | None = None) -> Anchors:
    """Both anchors of a suite's game entry on ``seeds`` (``episodes`` per seed, default
    :data:`EPISODES` of the game)."""
    game = entry.game
    count = EPISODES[game] if episodes is None else episodes
    kwargs = entry.schedule.match_env.kwargs
    scores = []
    for kind in PLAYERS:
        returns = [
            value
            for seed in seeds
            for value in episode_returns(
                game, kwargs, functools.partial(player, game, kind), seed, count
            )
        ]
        scores.append(round(float(np.mean(returns)), DECIMALS))
    return Anchors(*scores)


def measure_anchors(suite: Suite, games: Sequence[str] | None = None) -> dict[str, Anchors]:
    """Each game's anchors (default: every game of the suite), measured on the suite's seeds."""
    names = list(suite.games) if games is None else [suite.entry(g).game for g in games]
    return {name: measure_entry(suite.games[name], suite.seeds) for name in names}


def normalised_score(entry: GameEntry, score: float) -> float:
    """``score`` as a fraction of the way from the random player's to the reference player's:
    0 plays like the random player, 1 like the reference player."""
    if entry.random_score is None or entry.reference_score is None:
        raise ValueError(f"the {entry.game} entry stores no anchors to normalise with")
    return (score - entry.random_score) / (entry.reference_score - entry.random_score)
