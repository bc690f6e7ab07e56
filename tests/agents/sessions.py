"""Helpers of the agent tests: a whole run played in one session, and a tiny A2C Pong run."""

from __future__ import annotations

from practice_bench.schedule import Budget, EnvConfig, Schedule
from practice_bench.training import RunConfig, Session


def play(config: RunConfig) -> tuple[Session, list]:  # type: ignore[type-arg]
    session = Session(config)
    rows = [row for block in range(session.blocks) for row in session.play_block(block)]
    session.close()
    return session, rows


def tiny_pong(matches: int = 4, practice_steps: int = 10) -> Schedule:
    return Schedule(
        match_env=EnvConfig("pong", {"obs_type": "features", "points_to_win": 1}),
        practice_env=EnvConfig("pong", {"variant": "practice", "obs_type": "features"}),
        matches=matches,
        practice_after=Budget(practice_steps, "steps"),
    )


def a2c_session(method: str, options=None, matches: int = 4, **learner):  # type: ignore[no-untyped-def]
    config = RunConfig(
        tiny_pong(matches), method, 0, options or {}, "a2c", {"num_envs": 2, **learner}
    )
    return play(config)
