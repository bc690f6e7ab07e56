"""Pong's typed state and configuration and its agents' names: every field documented once."""

from __future__ import annotations

from dataclasses import dataclass

OPPONENTS = ("cpu", "agent")
# PettingZoo's <descriptor>_<number> agent names (pong_v0 called them "player" and "opponent").
PLAYER = "player_0"  # the right paddle; the learner
OPPONENT = "player_1"  # the left paddle, when it is an agent (opponent="agent")


@dataclass(frozen=True, slots=True)
class PongConfig:
    """One env's validated arguments, fixed for its lifetime."""

    variant: str  # "match" (a paddle on the left) or "practice" (a wall on the left)
    opponent: str | None  # "cpu" or "agent" in a match; None in practice
    obs_type: str  # "pixels" or "features"
    frame_skip: int  # physics frames per decision
    points_to_win: int | None  # a match ends when a side has this many points; None in practice

    @property
    def agents(self) -> tuple[str, ...]:
        """The AEC agents, in their order within a cycle."""
        return (PLAYER, OPPONENT) if self.opponent == "agent" else (PLAYER,)


@dataclass(slots=True)
class PongState:
    """What scripted policies and observations read; refreshed after every decision.

    Positions are in court units (x from the opponent's goal line at 0 to the player's at
    COURT_WIDTH, y from the top wall down), velocities in court units per second.
    """

    ball_x: float  # the ball's centre
    ball_y: float
    ball_vx: float  # > 0: the ball travels towards the player's (right) goal line
    ball_vy: float  # > 0: the ball travels down
    player_y: float  # the centre of the player's (right) paddle
    opponent_y: float  # the centre of the left paddle; in practice the wall's centre, fixed
    paddle_step: float  # how far a paddle moves in one decision (speed x frame_skip x DT)
    player_score: int  # points won by the player (balls the left side missed)
    opponent_score: int  # points won by the left side (balls the player missed); practice: misses
    player_hits: int  # balls the player's paddle returned this episode
    opponent_hits: int  # balls the left paddle returned (practice: 0; see wall_bounces)
    wall_bounces: int  # balls the practice wall returned (match: 0)
    rallies: int  # serves so far this episode (each starts a rally)
    rally_hits: int  # returns (by a paddle or the practice wall) in the current rally
    longest_rally: int  # the most returns in one rally this episode
    frame: int  # physics frames simulated this episode
