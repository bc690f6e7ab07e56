"""corridor_v1: the paper's grid world, where an agent learns to carry trash to a bin, repeatedly.

From "How Should an Agent Practice?" (Rajendran et al., AAAI 2020), "Illustration on grid-world"
and Appendix "Grid-world experiments". A corridor of 8 cells: trash at X=0, a bin at X=7. The agent
starts every episode at X=0 holding trash and moves left or right. Carrying the trash into the bin
earns +1 in a match; the trash is gone the step after; back at X=0 without trash, the agent picks
up new trash the step after. A good agent shuttles: 7 steps right, 7 steps left, again.

============================  ===========================================================
Agents                        ``["cleaner_0"]`` (one agent; ``default_policies`` is empty)
Actions                       ``Discrete(2)``: 0 left, 1 right (moves are clipped at the ends)
Observation                   ``Box([0, 0], [7, 1], (2,), float32)``: ``[X, has_trash]``
Reward                        +1 on the step that carries trash into X=7, in a match only;
                              always 0 with ``variant="practice"``
Episode length                drawn uniformly from ``min_length .. max_length`` (45 .. 50)
                              at every reset, from the env's seeded generator
Import                        ``from practice_bench.games import corridor_v1``; Gymnasium:
                              ``practice_bench/CorridorMatch-v1``, ``CorridorPractice-v1``
============================  ===========================================================

The practice/match flag is *not* in the observation: a learner appends it (the paper's agent sees
"its X position, a flag denoting if it has trash or not and a flag denoting if it is in practice or
match"; the last flag is the learner's knowledge, not the world's).

Rules and timing (one step = one action; exactly as the paper describes them):

* Pending events first: an agent that is at X=7 with trash (it arrived on the previous step)
  drops it now; an agent at X=0 without trash picks trash up now. Then it moves.
* The reward is +1 when the move ends at X=7 and the agent holds trash: the state (7, trash) is
  observed for exactly one step, right after the delivery, and (0, no trash) likewise right after
  returning to the pile. Trash cannot be delivered twice: it is dropped before the next move.
* Rewards are given when the step's cycle completes, so ``last()`` returns the reward of the
  agent's previous action, as in every practice-bench game.

Termination vs truncation: the episode *terminates* after its drawn length L (there is no other
end; L is part of the task and is not observed, so a learner should not bootstrap past it). It is
*truncated* only when ``max_cycles`` is smaller than L. After the end the agent takes one dead
step (``step(None)``) and is removed, as PettingZoo's AEC API requires.

Infos: ``{"x", "has_trash", "deliveries", "episode_length"}``; ``deliveries`` counts in practice
too (it is how far a practising agent got, with no reward attached).

Arguments:
    variant: "match" (reward +1 per delivery) or "practice" (the same dynamics, reward 0).
    min_length, max_length: the range of the uniform episode length, inclusive (45 and 50).
    max_cycles: truncate after this many steps; default ``max_length`` (never truncates).
    render_mode: None, "rgb_array" (a 48 x 256 frame: the cells, the pile, the bin, the agent in
        blue with its trash; a grey bar shows the episode's time used; practice floors are green)
        or "human" (a pygame window).

Reference player and score anchors:
    ``reference_policy()`` is ``Shuttle()``: right while carrying trash, left while not, turning
    at the pile and at the bin. It delivers on steps 7, 21, 35 and 49, which no policy beats
    (tests check it against dynamic programming over every state): 3 deliveries in episodes of
    45..48 steps, 4 in 49 and 50, an expected return of 10/3 = 3.33 over the uniform lengths.

    Every suite stores two anchors for the corridor (``random_score``, ``reference_score``;
    ``practice-bench anchors --suite NAME`` re-measures them): the mean match return of
    ``UniformRandomPlayer(2)`` and of the shuttle in the suite's match env
    (``learner_env("corridor", **match_env.kwargs)``). For each of the suite's seeds s, 200
    episodes are played in one env, the first after ``reset(seed=s)``, the rest after plain
    ``reset()`` (their lengths are drawn from the env's generator); the random player draws from
    ``default_rng(SeedSequence(s).spawn(1)[0])``; the anchor is the mean over all episodes,
    rounded to 2 decimals (practice_bench/anchors.py). Stored: quick (seeds 0-4) 0.57 and 3.35,
    paper (seeds 0-9) 0.56 and 3.34, smoke (seeds 0-1) 0.58 and 3.38 (the expected 3.33 up to
    the draw of the lengths).

Version history:
    v1: PettingZoo's ``<descriptor>_<number>`` agent name: "cleaner" is now "cleaner_0". The
        rules, rewards and spaces are unchanged. ``corridor_v0`` is retired, not aliased: its
        constructors raise ``DeprecatedEnv`` naming corridor_v1.

    v0: first version.
"""

from __future__ import annotations

from .aec_env import VARIANTS, module_constructors
from .corridor import CorridorEnv, Shuttle, default_policies, oracle_reward, reference_policy

raw_env = CorridorEnv
env, parallel_env = module_constructors(raw_env)

__all__ = [
    "VARIANTS",
    "Shuttle",
    "default_policies",
    "env",
    "oracle_reward",
    "parallel_env",
    "raw_env",
    "reference_policy",
]
