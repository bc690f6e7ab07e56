"""Every suite's score anchors are measured, not typed in: the players re-measure them here."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from practice_bench.anchors import (
    EPISODES,
    episode_returns,
    measure_entry,
    normalised_score,
    player,
)
from practice_bench.cli import app
from practice_bench.suites import ANCHORS, GameEntry, SuiteError, get_suite, known_suites

# The Pong and PacMan anchors over 10 seeds (the paper suite's on pixels, the repro suite's on
# features; about 20 s each) are in the slow tests; every other anchor of every shipped suite is
# re-measured in the plain ones.
SLOW = {("paper", "pong"), ("paper", "pacman"), ("repro", "pong"), ("repro", "pacman")}
CASES = [
    pytest.param(suite, game, marks=[pytest.mark.slow] if (suite, game) in SLOW else [])
    for suite in known_suites()
    for game in get_suite(suite).games
]


@pytest.mark.parametrize(("suite", "game"), CASES)
def test_the_stored_anchors_are_what_the_players_score(suite: str, game: str) -> None:
    spec = get_suite(suite)
    entry = spec.games[game]
    measured = measure_entry(entry, spec.seeds)
    assert (measured.random_score, measured.reference_score) == ANCHORS[suite][game]
    assert (entry.random_score, entry.reference_score) == ANCHORS[suite][game]


@pytest.mark.parametrize("suite", known_suites())
def test_every_game_of_every_suite_has_anchors_the_reference_player_beats(suite: str) -> None:
    for game, entry in get_suite(suite).games.items():
        assert entry.random_score is not None and entry.reference_score is not None, game
        assert entry.reference_score > entry.random_score, game


def test_an_anchor_is_the_mean_over_seeds_and_episodes_of_the_match_return() -> None:
    """The definition, spelled out for the corridor: the first episode of each seed is reset
    with the seed, the later ones continue its generator; the shuttle's mean over 200
    episodes of 45-50 steps is about 10/3."""
    entry = get_suite("quick").games["corridor"]
    kwargs = entry.schedule.match_env.kwargs
    returns = {
        seed: episode_returns(
            "corridor", kwargs, lambda env: player("corridor", "reference", env), seed, 200
        )
        for seed in (0, 1)
    }
    assert returns[0] != returns[1]
    assert returns[0][:3] == episode_returns(
        "corridor", kwargs, lambda env: player("corridor", "reference", env), 0, 3
    )
    both = measure_entry(entry, (0, 1))
    assert both.reference_score == round(float(np.mean(returns[0] + returns[1])), 2)
    assert abs(both.reference_score - 10 / 3) < 0.1
    assert EPISODES["corridor"] == 200


def test_normalised_scores_put_random_at_0_and_reference_at_1() -> None:
    entry = get_suite("quick").games["pacman"]
    assert normalised_score(entry, entry.random_score) == 0.0  # type: ignore[arg-type]
    assert normalised_score(entry, entry.reference_score) == 1.0  # type: ignore[arg-type]
    midpoint = (entry.random_score + entry.reference_score) / 2  # type: ignore[operator]
    assert normalised_score(entry, midpoint) == pytest.approx(0.5)
    bare = GameEntry(entry.schedule, entry.learner)
    with pytest.raises(ValueError, match="the pacman entry stores no anchors"):
        normalised_score(bare, 0.0)


def test_anchors_must_be_numbers() -> None:
    schedule = get_suite("smoke").games["corridor"].schedule
    with pytest.raises(SuiteError, match="random_score='low' is not allowed"):
        GameEntry(schedule, random_score="low")  # type: ignore[arg-type]
    assert GameEntry(schedule, reference_score=3).reference_score == 3.0


runner = CliRunner()


def test_the_command_measures_and_compares(tmp_path: Path) -> None:
    result = runner.invoke(app, ["anchors", "--suite", "smoke", "--games", "corridor,pacman"])
    assert result.exit_code == 0, result.output
    assert "corridor" in result.output and "pacman" in result.output and "pong" not in result.output
    data = json.loads(get_suite("smoke").to_json())
    data["games"]["corridor"]["reference_score"] = 9.0
    path = tmp_path / "wrong.json"
    path.write_text(json.dumps(data))
    result = runner.invoke(app, ["anchors", "--suite", str(path), "--games", "corridor"])
    assert result.exit_code == 1
    assert "the stored anchors of corridor are not what the players score now" in result.output
