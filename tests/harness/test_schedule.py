"""The practice-match schedule: validation with clear errors, and a JSON round trip."""

from __future__ import annotations

import dataclasses
import json

import pytest

from practice_bench.schedule import Budget, EnvConfig, Schedule, ScheduleError
from practice_bench.suites import PACMAN_MATCHES, PONG_MATCHES, paper_schedule


def corridor(variant: str = "match", **kwargs: object) -> EnvConfig:
    return EnvConfig("corridor", {"variant": variant, **kwargs})


def test_paper_corridor_schedule() -> None:
    schedule = paper_schedule("corridor")
    assert schedule.matches == 200
    assert schedule.practice_before == Budget(3, "episodes")
    assert schedule.practice_after == Budget(0, "episodes")
    assert schedule.match_env.game == schedule.practice_env.game == "corridor_v1"
    assert dict(schedule.practice_env.kwargs) == {"variant": "practice"}
    assert paper_schedule("corridor", matches=5).matches == 5


def test_json_round_trip_is_exact() -> None:
    schedule = Schedule(
        match_env=corridor("match", min_length=10),
        practice_env=corridor("practice"),
        matches=7,
        practice_before=Budget(30, "steps"),
        practice_after=Budget(2, "episodes"),
        practice_as_extra_matches=True,
    )
    text = schedule.to_json()
    assert json.loads(text)["practice_before"] == {"amount": 30, "unit": "steps"}
    again = Schedule.from_json(text)
    assert again == schedule and again.to_dict() == schedule.to_dict()


def test_schedule_is_frozen_and_its_kwargs_immutable() -> None:
    schedule = paper_schedule("corridor")
    with pytest.raises(dataclasses.FrozenInstanceError):
        schedule.matches = 3  # type: ignore[misc]
    with pytest.raises(TypeError):
        schedule.match_env.kwargs["variant"] = "practice"  # type: ignore[index]


def test_replace_validates_again() -> None:
    schedule = paper_schedule("corridor")
    assert schedule.replace(matches=3).matches == 3
    with pytest.raises(ScheduleError, match="matches=0 is not allowed"):
        schedule.replace(matches=0)
    with pytest.raises(ScheduleError, match=r"unknown schedule fields \['rounds'\]"):
        schedule.replace(rounds=3)


@pytest.mark.parametrize("matches", [0, -1, 2.5, True])
def test_a_schedule_needs_matches(matches: object) -> None:
    with pytest.raises(ScheduleError, match=f"matches={matches!r} is not allowed"):
        Schedule(corridor(), corridor("practice"), matches)  # type: ignore[arg-type]


@pytest.mark.parametrize("amount", [-1, 1.5, None])
def test_budgets_must_be_non_negative_integers(amount: object) -> None:
    with pytest.raises(ValueError, match=f"amount={amount!r} is not allowed"):
        Budget(amount)  # type: ignore[arg-type]


def test_budget_units_are_named() -> None:
    with pytest.raises(ValueError, match=r"unit='minutes' is not allowed: input should be 'steps'"):
        Budget(3, "minutes")  # type: ignore[arg-type]


def test_a_budget_in_steps_or_episodes_counts_its_env_steps() -> None:
    assert Budget(250, "steps").steps(100) == 250
    assert Budget(3, "episodes").steps(100) == 300
    assert Budget(0, "episodes").steps(100) == 0


def test_unknown_env_lists_the_known_ones() -> None:
    with pytest.raises(ScheduleError, match=r"unknown game 'chess'; known games: .*corridor"):
        EnvConfig("chess")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"variant": "scrimmage"}, "variant='scrimmage' is not allowed"),
        ({"colour": "red"}, r"corridor_v1 has no argument 'colour'; its arguments are \["),
    ],
)
def test_bad_env_kwargs_fail_when_checked(kwargs: dict, message: str) -> None:
    config = EnvConfig("corridor", kwargs)  # cheap: builds no env
    with pytest.raises(ScheduleError, match=message):
        config.check()
    with pytest.raises(ScheduleError, match=message):
        Schedule(config, corridor("practice"), 3).check_envs()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"variant": ["match"]}, "values JSON scalars"),
        ({"render_mode": "human"}, "render_mode is not a schedule setting"),
    ],
)
def test_env_kwargs_that_are_no_settings_fail_at_construction(kwargs: dict, message: str) -> None:
    with pytest.raises(ScheduleError, match=message):
        EnvConfig("corridor", kwargs)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"matches": 3}, r"missing \['match_env', 'practice_env'\]"),
        ({**paper_schedule("corridor").to_dict(), "extra": 1}, r"unknown \['extra'\]"),
        ([1, 2], "must be a JSON object"),
        (
            {**paper_schedule("corridor").to_dict(), "practice_before": {"amount": 1, "x": 2}},
            "malformed schedule",
        ),
    ],
)
def test_bad_json_is_refused(data: object, message: str) -> None:
    with pytest.raises(ScheduleError, match=message):
        Schedule.from_dict(data)  # type: ignore[arg-type]


def test_schedule_errors_are_value_errors() -> None:
    assert issubclass(ScheduleError, ValueError)


def test_paper_atari_schedules() -> None:
    """Pong: 3,000 practice steps after every match; PacMan: 3 practice episodes of 100 steps."""
    pong = paper_schedule("pong")
    assert pong.practice_after == Budget(3000, "steps") and pong.practice_before == Budget()
    assert dict(pong.match_env.kwargs) == {"variant": "match", "obs_type": "pixels"}
    assert dict(pong.practice_env.kwargs) == {"variant": "practice", "obs_type": "pixels"}
    pacman = paper_schedule("pacman", matches=7)
    assert pacman.practice_after == Budget(3, "episodes") and pacman.matches == 7
    assert pacman.practice_env.game == "pacman_v1" and pacman.match_env.game == "pacman_v1"
    assert paper_schedule("pong").matches == PONG_MATCHES
    assert paper_schedule("pacman").matches == PACMAN_MATCHES
    with pytest.raises(ValueError, match="unknown game 'tetris'; known games: pong"):
        paper_schedule("tetris")
