"""pong_v1: Atari-like Pong, a match against a scripted CPU or practice against a wall.

The Pong of "How Should an Agent Practice?" (Rajendran et al., AAAI 2020) as a PettingZoo AEC
env. In a **match** the agent "player_0" (the right paddle) plays to ``points_to_win`` against the
left paddle; where the ball meets a paddle sets its return angle and speed, which is what a match
teaches. In **practice** the left paddle is replaced by a wall that reflects the ball like a
mirror at unchanged speed, and there is no extrinsic reward. ::

    from practice_bench.games import pong_v1, learner_env
    env = pong_v1.env(variant="match", obs_type="pixels")          # PettingZoo AEC
    par = pong_v1.parallel_env(variant="practice")                 # PettingZoo parallel
    gym_env = learner_env("pong_v1", obs_type="features")          # Gymnasium, one learner
    # or, after `import practice_bench.games`: pettingzoo.make("aec", "practice_bench/pong-v1"),
    # gymnasium.make("practice_bench/PongMatch-v1") (or PongPractice-v1), gymnasium.make_vec(...)

Agents and spaces
-----------------
=====================  ==================  =====================================================
arguments              agents              notes
=====================  ==================  =====================================================
variant="match",       "player_0"          the left paddle is ScriptedCPU, played inside the env
opponent="cpu"
variant="match",       "player_0",         "player_1" is the left paddle, for self-play or a
opponent="agent"       "player_1"          learned or scripted opponent (default_policies gives
                                           it a ScriptedCPU in learner_env)
variant="practice"     "player_0"          the left side is a wall
=====================  ==================  =====================================================

Actions: ``Discrete(3)``, the same for every agent: 0 stay, 1 up, 2 down. A paddle moves
``PADDLE_SPEED`` = 150 court units per second (10 units per decision at frame_skip=4, on a court
160 wide and 120 high with paddles 16 high) and stops at the walls. Anything else (3, -1, 0.5,
"1") raises a ValueError naming the value and the allowed actions.

Observations are egocentric: "player_1" sees the court mirrored left to right, so every agent
sees itself on the right and one policy can play either side.

* ``obs_type="pixels"`` (default): ``Box(0, 255, (84, 84, 1), uint8)``, the court from wall to
  wall in grey levels (background 0, walls 100, the far paddle or practice wall 150, the agent's
  own paddle 200, ball 255), drawn with numpy; no display is needed. As in the paper's
  pre-processing (84 x 84 grey), with the channel axis last as Gymnasium's image spaces have it,
  so CNN policies (Stable-Baselines3's ``CnnPolicy``) and frame stackers (``VecFrameStack``,
  SuperSuit's ``frame_stack_v1``: (84, 84, k)) take it as it is; stacking frames is a wrapper's
  job. The score is not drawn.
* ``obs_type="features"``: ``Box(float32, (6,))``, every entry in [-1, 1]:

  ===  ==============  ===========================================================
  0    ball_x          0 at the far goal line .. 1 at the agent's own goal line
  1    ball_y          0 at the top of the court .. 1 at the bottom
  2    ball_vx         / MAX_BALL_SPEED (160 units/s); > 0 towards the agent's goal
  3    ball_vy         / MAX_BALL_SPEED; > 0 downwards
  4    own_paddle_y    the centre of the agent's paddle, 0 top .. 1 bottom
  5    far_paddle_y    the centre of the other paddle; 0.5 in practice (the wall)
  ===  ==============  ===========================================================

Dynamics
--------
A pymunk 7 Space, built afresh on every reset, runs at a fixed time step of 1/60 s;
``frame_skip`` physics frames (default 4, as Atari) make one decision. Every agent acts once per
cycle (with opponent="agent": "player", then "opponent"); the world moves only after the whole
cycle, so the env is parallelisable. The ball is a dynamic circle, the top and bottom walls
static segments, the paddles kinematic bodies. pymunk detects contacts (``Space.on_collision``
``pre_solve`` handlers) and resolves none of them; the rules in practice_bench.games.pong.rules
decide what they do:

* off a paddle (Atari Pong's return): the offset of the contact from the paddle's centre sets
  the return, whatever the incoming ball: flat at 100 units/s off the centre, up to 60 degrees
  and 1.6 times as fast off the very edge, leaving towards the side it was hit with. Only a
  ball in front of the paddle and travelling towards it is returned, and a return aimed into
  the top or bottom wall while the ball touches it is reflected off that wall at once;
* off the top and bottom walls, and off the practice wall: a mirror reflection, the angle of
  reflection equal to the angle of incidence wherever the ball hits, the speed unchanged;
* a ball whose centre passes a goal line scores for the other side; the next serve follows at
  once, from the centre line at a random height in the middle half of the court, towards a
  random side, within 30 degrees of the horizontal, at 100 units/s. The first serve is the
  same. All of it is drawn from the generator seeded by ``reset(seed=...)``, and a reset
  without a seed continues that generator, so a seed fixes every episode that follows it.

Rewards, termination, truncation
--------------------------------
* Match: when a cycle completes (after the last agent's action), "player_0" receives the change
  in the score difference during it: +1 when the left side missed, -1 when "player_0" missed (the
  paper's "change in game score"); "player_1" receives the negative. PettingZoo's ``last()``
  gives each agent the reward accumulated since its own previous action, and learner_env
  returns it from the learner's ``step``.
* Practice: the reward is always 0: practice has no extrinsic reward (a practice method supplies
  its own). What happened is in the infos.
* Termination: a match terminates in the decision in which a side reaches ``points_to_win``
  (the rest of that decision's frames are not played). Practice never terminates.
* Truncation: after ``max_cycles`` decisions without termination (defaults: 27,000 for a match,
  ALE Pong-v5's 108,000 frames; 3,000 for practice, the paper's practice period).
* After termination or truncation every agent takes one dead step, ``step(None)``.

Infos, from the agent's side, all ints: ``hits`` (its returns this episode), ``misses`` (balls it
missed), ``rallies`` (serves so far), ``longest_rally`` (the most returns, by either side or the
wall, within one rally); in a match also ``score`` and ``opponent_score`` (the other side's
points); in practice also ``wall_bounces``.

Arguments
---------
variant : "match" (default) or "practice".

opponent : "cpu" or "agent", match only; None (default) means "cpu". Refused with
    variant="practice", where no opponent exists (a silently ignored argument would be worse).

obs_type : "pixels" (default) or "features".

frame_skip : physics frames per decision, an integer >= 1 (default 4).

points_to_win : an integer >= 1, match only (None means 21, as in Atari Pong). Refused with
    variant="practice", which keeps no score.

max_cycles : decisions before truncation, an integer >= 1; None (default) means 27,000 for a
    match and 3,000 for practice.

render_mode : None, "rgb_array" (a 512 x 640 x 3 colour frame: the brown court, walls, the
    green player and orange CPU, or the practice wall, the ball, and the score or, in practice,
    hits and misses) or "human" (the same frame in a pygame window, 15 frames a second: real
    time at frame_skip=4).
    pygame is imported only for rendering.

A bad value raises a ValueError naming it and the allowed ones.

The CPU
-------
``ScriptedCPU(reaction_delay=1, speed=0.9)`` is a policy on ``PongState`` (``reset(rng)``,
``__call__(state, agent)``), the one opponent="cpu" plays inside the env and the one
``default_policies`` gives every agent. It moves towards where the ball was ``reaction_delay``
decisions ago, may move in only a ``speed`` fraction of decisions, and is deterministic. Measured
in tests/games/test_pong_cpu.py over seeded matches: a uniformly random player wins 2.05 of the
points of a match to 21 on average (the test asserts at most 3); a scripted player that meets
every ball a little off its paddle's centre, on the side away from the CPU, wins every one of 10
matches, 21 to 3.2 on average, so the CPU is beatable.

Reference player and score anchors
----------------------------------
``reference_policy()`` is that player, ``AimingPlayer(edge=0.5)``: it moves its paddle to where
the ball will meet its face (the bounces off the top and bottom walls folded in) and meets it
half-way from the paddle's centre to its end farther from the CPU, so the return leaves steep and
fast into the half of the court the CPU is not in; between returns it waits at the centre. It is
deterministic and plays "player" only.

Every suite stores two anchors for Pong (``random_score``, ``reference_score`` in its game entry;
``practice-bench anchors --suite NAME`` re-measures them): the mean match return of
``UniformRandomPlayer(3)`` and of the reference player in the suite's match env
(``learner_env("pong", **match_env.kwargs)``, the CPU driving the left paddle). For each of the
suite's seeds s, 10 matches are played in one env, the first after ``reset(seed=s)``, the rest
after plain ``reset()``; the random player draws from ``default_rng(SeedSequence(s).spawn(1)[0])``,
one generator per seed; the anchor is the mean over all those matches, rounded to 2 decimals
(practice_bench/anchors.py). Stored: quick (features, seeds 0-4) -18.82 and +17.44; paper (pixels,
seeds 0-9) -18.96 and +17.56; smoke (1 point, seeds 0-1) -0.8 and +0.7.

Version history
---------------
* v1: PettingZoo's ``<descriptor>_<number>`` agent names: "player" is now "player_0" and
  "opponent" "player_1"; pixel observations gained a channel axis, (84, 84) -> (84, 84, 1), with
  the same values. Dynamics, rewards and feature observations are unchanged, so a run gives the
  same numbers as on v0. ``pong_v0`` is retired, not aliased: its constructors raise
  ``DeprecatedEnv`` naming pong_v1 (results record env ids, and a v0 name on v1's agents and
  spaces would mislabel them).
* v0: first version.
"""

from __future__ import annotations

from .aec_env import VARIANTS, module_constructors
from .pong import (
    AimingPlayer,
    PongEnv,
    PongState,
    ScriptedCPU,
    default_policies,
    oracle_reward,
    reference_policy,
)

raw_env = PongEnv
env, parallel_env = module_constructors(raw_env)

__all__ = [
    "VARIANTS",
    "AimingPlayer",
    "PongState",
    "ScriptedCPU",
    "default_policies",
    "env",
    "oracle_reward",
    "parallel_env",
    "raw_env",
    "reference_policy",
]
