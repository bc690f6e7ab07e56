"""The shipped suites: frozen content under a version, JSON round trips, overrides, errors."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from practice_bench.suites import (
    ALL_METHODS,
    RELEASED,
    GameEntry,
    Suite,
    SuiteError,
    get_suite,
    known_suites,
    paper_schedule,
    shipped_suites,
)


@pytest.mark.parametrize("name", known_suites())
def test_content_changes_bump_the_version(name: str) -> None:
    suite = get_suite(name)
    version, digest = RELEASED[name]
    assert suite.version == version
    assert suite.digest == digest, (
        f"suite {name!r} changed (digest {suite.digest}, released {digest}): bump its version "
        "and record the new digest in practice_bench.suites.RELEASED"
    )


@pytest.mark.parametrize("name", known_suites())
def test_suites_round_trip_through_json(name: str) -> None:
    suite = get_suite(name)
    again = Suite.from_json(suite.to_json())
    assert again == suite and again.digest == suite.digest
    assert json.loads(suite.to_json())["games"]["corridor"]["schedule"]["matches"] >= 1


def test_what_each_suite_is() -> None:
    smoke, quick, paper = (get_suite(name) for name in ("smoke", "quick", "paper"))
    for suite in (smoke, quick, paper):
        assert set(suite.games) == {"corridor", "pong", "pacman"}
        assert suite.methods == ALL_METHODS
    assert len(quick.seeds) == 5 and len(paper.seeds) == 10
    # Version 7's PacMan reads the direction features, Pong the features.
    for game, observations in (("pong", "features"), ("pacman", "directions")):
        for side in ("match_env", "practice_env"):
            assert getattr(quick.games[game].schedule, side).kwargs["obs_type"] == observations
            assert getattr(paper.games[game].schedule, side).kwargs["obs_type"] == "pixels"
        assert paper.games[game].learner == quick.games[game].learner == "a2c"
    # The paper's practice budgets and buffers (Appendix).
    assert paper.games["pong"].schedule.practice_after.to_dict() == {
        "amount": 3000,
        "unit": "steps",
    }
    assert paper.games["pacman"].schedule.practice_after.to_dict() == {
        "amount": 3,
        "unit": "episodes",
    }
    assert paper.games["pong"].method_options["meta_gradient"] == {
        "buffer_size": 12000,
        "batch_size": 1000,
    }
    assert paper.games["pacman"].method_options["meta_gradient"] == {
        "buffer_size": 4000,
        "batch_size": 1000,
    }
    assert max(entry.schedule.matches for entry in smoke.games.values()) <= 10


def test_the_repro_suite_is_the_quick_games_with_the_papers_practice_and_the_tuned_settings() -> (
    None
):
    """The study's frozen suite: what the study's protocol (docs/study/index.md) says it is."""
    repro, paper = (get_suite(name) for name in ("repro", "paper"))
    assert repro.seeds == tuple(range(10))
    assert repro.methods == (*ALL_METHODS, "zero_reward", "oracle_reward")
    # The quick suite's matches and envs up to its version 6, when the study was frozen.
    matches = {"corridor": 200, "pong": 640, "pacman": 5000}
    for game in ("corridor", "pong", "pacman"):
        entry = repro.games[game].schedule
        assert entry.practice_after == paper.games[game].schedule.practice_after, game
        assert entry.practice_before == paper.games[game].schedule.practice_before, game
        assert entry.matches == matches[game], game
        for side in ("match_env", "practice_env"):
            env, papers = getattr(entry, side), getattr(paper.games[game].schedule, side)
            assert env.game == papers.game, game
            if game != "corridor":
                assert env.kwargs == {**papers.kwargs, "obs_type": "features"}, game
    assert repro.games["pong"].schedule.practice_after.to_dict() == {
        "amount": 3000,
        "unit": "steps",
    }
    assert repro.games["corridor"].learner_options == {
        "entropy_coefficient": 0.0,
        "scale_observations": False,
    }
    assert repro.games["pong"].learner_options == {"learning_rate": 0.0014}
    assert repro.games["pacman"].learner_options["grid_centre"] == 3
    for game in ("pong", "pacman"):
        for method in ("meta_gradient", "random_reward"):
            assert repro.games[game].method_options[method] == {"reward_scale": 0.01}


@pytest.mark.parametrize("method", ["meta_gradient", "random_reward"])
@pytest.mark.parametrize("game", ["pong", "pacman"])
def test_the_quick_suites_practice_rewards_are_on_the_match_rewards_scale(
    game: str, method: str
) -> None:
    """Version 5 scales the tanh practice rewards by 0.01 (version 7: random_reward's scale is
    tuned, 0.003); at 1 (version 4) they reach ±1."""
    from practice_bench.runner import make_run_config
    from practice_bench.schedule import Budget
    from practice_bench.training import run

    entry = get_suite("quick").games[game]
    suites_scale = entry.method_options[method]["reward_scale"]
    assert suites_scale == {"meta_gradient": 0.01, "random_reward": 0.003}[method]
    short = dataclasses.replace(
        entry, schedule=entry.schedule.replace(matches=1, practice_after=Budget(40, "steps"))
    )
    largest = {}
    for scale in (None, 1.0):
        options = {} if scale is None else {"reward_scale": scale}
        (row,) = run(make_run_config(short, method, 0, options))
        largest[scale] = max(abs(row.practice_reward_min), abs(row.practice_reward_max))
    assert 0 < largest[None] <= suites_scale < 0.05 < largest[1.0], largest


@pytest.mark.parametrize("game", ["corridor", "pong", "pacman"])
def test_the_paper_suite_follows_the_paper_schedules(game: str) -> None:
    assert get_suite("paper").games[game].schedule == paper_schedule(game)
    quick = get_suite("quick").games[game].schedule
    assert quick.replace(
        match_env=paper_schedule(game).match_env,
        practice_env=paper_schedule(game).practice_env,
        matches=paper_schedule(game).matches,
        practice_after=paper_schedule(game).practice_after,
    ) == paper_schedule(game), "quick differs from the paper only in obs_type and budgets"


@pytest.mark.parametrize("name", known_suites())
def test_every_entry_makes_run_configs(name: str) -> None:
    from practice_bench.runner import make_run_config

    suite = get_suite(name)
    for game, entry in suite.games.items():
        for method in suite.methods:
            config = make_run_config(entry, method, suite.seeds[0])
            assert config.schedule == entry.schedule, game
            assert config.learner_name == entry.learner, game
            recorded = config.to_dict()
            for name, value in entry.learner_options.items():
                assert recorded["learner_options"][name] == value, (game, name)
            for name, value in entry.method_options.get(method, {}).items():
                assert recorded["method_options"][name] == value, (game, method, name)


def test_overrides_make_another_suite() -> None:
    smoke = get_suite("smoke")
    changed = smoke.with_overrides(matches=2, learner_options={"discount": 0.9})
    assert changed.digest != smoke.digest and changed.version == smoke.version
    assert changed.overrides == {"matches": 2, "learner_options": {"discount": 0.9}}
    assert "with overrides" in changed.describe()
    assert all(entry.schedule.matches == 2 for entry in changed.games.values())
    pong = changed.games["pong"]
    assert pong.method_options["meta_gradient"] == {"buffer_size": 64, "batch_size": 16}
    assert pong.learner_options == {"num_envs": 2, "n_steps": 5, "discount": 0.9}
    assert smoke.with_overrides() is smoke
    assert changed.identity()["overrides"] == json.loads(json.dumps(dict(changed.overrides)))


def test_a_suite_file_runs_like_a_shipped_one(tmp_path: Path) -> None:
    path = tmp_path / "mine.json"
    data = json.loads(get_suite("smoke").to_json())
    data["name"], data["seeds"] = "mine", [7]
    path.write_text(json.dumps(data))
    mine = get_suite(str(path))
    assert mine.name == "mine" and mine.seeds == (7,)
    assert mine.games == get_suite("smoke").games


def test_a_results_directorys_suite_record_runs_as_its_suite(tmp_path: Path) -> None:
    """The suite.json a sweep keeps beside its runs is a suite file too, checked against the
    identity it records."""
    smoke = get_suite("smoke")
    record = {"created": "then", "identity": smoke.identity(), "suite": smoke.to_dict()}
    path = tmp_path / "suite.json"
    path.write_text(json.dumps(record, default=dict))
    again = get_suite(str(path))
    assert again.digest == smoke.digest and again.games == smoke.games
    record["suite"] = {**json.loads(smoke.to_json()), "seeds": [5]}  # changed after its runs
    path.write_text(json.dumps(record, default=dict))
    with pytest.raises(SuiteError, match="does not match its suite"):
        get_suite(str(path))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d.update(version=0), "version=0 is not allowed: input should be greater"),
        (lambda d: d.update(seeds=[1, 1]), "repeat"),
        (lambda d: d.update(seeds=[-1]), "seeds=(-1,) is not allowed: input should be greater"),
        (lambda d: d.update(methods=[]), "must be distinct, >= 1"),
        (lambda d: d.update(colour="red"), "unknown ['colour']"),
        (lambda d: d.pop("games"), "missing ['games']"),
        (lambda d: d.update(games={"pong": d["games"]["corridor"]}), "schedules 'corridor'"),
        (
            lambda d: d["games"]["corridor"]["schedule"].update(matches=0),
            "matches=0 is not allowed",
        ),
        (
            lambda d: d["games"]["corridor"]["schedule"]["match_env"].update(game="chess"),
            "unknown game 'chess'",
        ),
    ],
)
def test_bad_suite_files_are_clear_errors(tmp_path: Path, change, message: str) -> None:  # type: ignore[no-untyped-def]
    data = json.loads(get_suite("smoke").to_json())
    change(data)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(SuiteError, match=r"bad\.json") as error:
        get_suite(str(path))
    assert message in str(error.value)


def test_unknown_suites_list_the_known_ones(tmp_path: Path) -> None:
    with pytest.raises(
        SuiteError, match="unknown suite 'huge'; known suites: smoke, quick, paper, repro"
    ):
        get_suite("huge")
    with pytest.raises(SuiteError, match="cannot read suite file"):
        get_suite(str(tmp_path / "missing.json"))
    (tmp_path / "broken.json").write_text("{")
    with pytest.raises(SuiteError, match="must be JSON"):
        get_suite(str(tmp_path / "broken.json"))


def test_entries_reject_values_results_cannot_hold() -> None:
    schedule = get_suite("smoke").games["corridor"].schedule
    with pytest.raises(SuiteError, match="JSON values only"):
        GameEntry(schedule, learner_options={"f": object()})
    with pytest.raises(ValueError, match="unknown game 'chess'; known games: pong"):
        get_suite("smoke").entry("chess")
    smoke = get_suite("smoke")
    corridor_only = Suite("c", 1, "", {"corridor": smoke.games["corridor"]}, ("match_only",), (0,))
    with pytest.raises(SuiteError, match="suite 'c' has no game 'pong'; its games: corridor"):
        corridor_only.entry("pong_v1")


def test_every_shipped_suite_is_listed() -> None:
    assert [suite.name for suite in shipped_suites()] == list(known_suites())


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            lambda d: d["games"]["pong"]["method_options"]["meta_gradient"].update(bufer_size=8),
            "'bufer_size' (did you mean 'buffer_size'?)",
        ),
        (
            lambda d: d["games"]["corridor"].update(learner_options={"lr": 0.1}),
            "'lr' (did you mean",
        ),
        (lambda d: d.update(methods=["match_only", "meta_gradiant"]), "meta_gradiant"),
        (
            lambda d: d["games"]["pacman"]["method_options"].update(telepathy={"x": 1}),
            "unknown method 'telepathy'",
        ),
        (
            lambda d: d["games"]["pong"]["method_options"]["meta_gradient"].update(batch_size="a"),
            "batch_size='a' is not allowed: input should be a valid integer",
        ),
    ],
)
def test_a_suite_file_is_validated_whole(tmp_path: Path, change, message: str) -> None:  # type: ignore[no-untyped-def]
    from typer.testing import CliRunner

    from practice_bench.cli import app

    data = json.loads(get_suite("smoke").to_json())
    change(data)
    path = tmp_path / "typo.json"
    path.write_text(json.dumps(data))
    with pytest.raises(SuiteError) as error:
        get_suite(str(path))
    assert message in str(error.value)
    listed = CliRunner().invoke(app, ["list", "--suite", str(path)])
    assert listed.exit_code == 2 and message in " ".join(listed.output.split())


def test_the_clis_help_names_every_shipped_suite() -> None:
    from practice_bench.cli.parsing import SUITE_NAMES

    assert ", ".join(known_suites()) == SUITE_NAMES
