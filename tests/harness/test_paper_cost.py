"""The paper-cost benchmark's estimate (practice_bench/perf/paper_cost.py): what it measures, how
it scales a few blocks to a whole run of the paper suite."""

from __future__ import annotations

import pytest

from practice_bench.perf import paper_cost, suite_cost
from practice_bench.suites import get_suite


def test_the_measured_suite_cuts_only_pongs_matches_and_practice() -> None:
    paper, measured = get_suite("paper"), paper_cost.measured_suite()
    pong = measured.games["pong"].schedule
    assert pong.match_env.kwargs["max_cycles"] == paper_cost.MATCH_CYCLES
    assert (pong.practice_after.amount, pong.practice_after.unit) == (
        paper_cost.PRACTICE_STEPS,
        "steps",
    )
    # What sets a step's cost stays the paper's: observations, learners, buffers, PacMan.
    assert pong.match_env.kwargs["obs_type"] == "pixels"
    assert measured.games["pong"].method_options == paper.games["pong"].method_options
    assert measured.games["pacman"] == paper.games["pacman"]


def test_practice_steps_a_match_are_the_papers_budgets() -> None:
    paper = get_suite("paper")
    assert paper_cost.practice_steps_a_match(paper.games["pong"].schedule) == 3000
    assert paper_cost.practice_steps_a_match(paper.games["pacman"].schedule) == 300


def test_a_few_blocks_scale_to_a_whole_run() -> None:
    measured = {
        "match_only": {"rest": 2.0, "rest_match_steps": 1000, "rest_other_steps": 0},
        # 1,000 match steps at match_only's 2 ms, then 2,000 practice steps in the other 6 s.
        "meta_gradient": {"rest": 8.0, "rest_match_steps": 1000, "rest_other_steps": 2000},
    }
    lengths = {"random": 100.0, "reference": 400.0}
    made = paper_cost.estimate(measured, lengths, matches=10, practice=50)
    assert made["match_only"]["match_step_s"] == pytest.approx(0.002)
    assert made["meta_gradient"]["other_step_s"] == pytest.approx(0.003)
    # 10 matches of 100 or 400 steps at 2 ms, and 10 x 50 practice steps at 3 ms.
    assert made["match_only"]["low"] == pytest.approx(10 * 100 * 0.002 / 3600)
    assert made["meta_gradient"]["low"] == pytest.approx((2.0 + 1.5) / 3600)
    assert made["meta_gradient"]["high"] == pytest.approx((8.0 + 1.5) / 3600)


def test_blocks_report_their_match_and_other_steps() -> None:
    smoke = get_suite("smoke").to_json()
    played = suite_cost.play_blocks(smoke, "pong", "random_reward", 2)
    assert played["rest_match_steps"] > 0 and played["rest_other_steps"] > 0
    assert suite_cost.play_blocks(smoke, "pong", "match_only", 2)["rest_other_steps"] == 0


def test_the_reference_player_plays_longer_pong_matches_than_the_random_one() -> None:
    lengths = paper_cost.match_lengths("pong")
    assert lengths["reference"] > lengths["random"] > 0


def test_a_meta_gradient_is_timed_once_its_buffer_holds_a_batch() -> None:
    # Quick v7's PacMan meta-gradient replays 250 samples; its 8 copies' first short matches
    # store fewer, so blocks warm it before the timing starts.
    quick = get_suite("quick").to_json()
    warmed = suite_cost.play_blocks(quick, "pacman", "meta_gradient", 2, warm_until_batch=True)
    plain = suite_cost.play_blocks(quick, "pacman", "meta_gradient", 2)
    assert warmed["warm_blocks"] > 1 and plain["warm_blocks"] == 1


def test_the_benchmark_scales_every_method_of_both_games(monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[tuple[str, str, bool]] = []

    def blocks(suite: str, game: str, method: str, count: int, warm_until_batch: bool) -> dict:
        seen.append((game, method, warm_until_batch))
        other = 0 if method == "match_only" else 2000
        return {"rest": 2.0 + 0.003 * other, "rest_match_steps": 1000, "rest_other_steps": other}

    monkeypatch.setattr(paper_cost, "play_blocks", blocks)
    monkeypatch.setattr(paper_cost, "match_lengths", lambda game: {"random": 100, "reference": 400})
    monkeypatch.setattr(paper_cost, "corridor_hours", lambda methods: dict.fromkeys(methods, 1e-4))
    figures = {figure.key: figure.value for figure in paper_cost.paper_cost(0)}
    methods = get_suite("paper").methods
    assert sorted(seen) == sorted((g, m, True) for g in paper_cost.GAMES for m in methods)
    # Pong: 2,000 matches of 100 steps at 2 ms, and 3,000 practice steps a match at 3 ms.
    assert figures["paper_cost_pong_match_only_hours_low"] == pytest.approx(
        2000 * 100 * 0.002 / 3600
    )
    assert figures["paper_cost_pong_meta_gradient_hours_high"] == pytest.approx(
        2000 * (400 * 0.002 + 3000 * 0.003) / 3600
    )
    assert figures["paper_cost_pacman_random_reward_other_step_ms"] == pytest.approx(3.0)
    assert figures["paper_cost_corridor_extra_matches_hours"] == 1e-4
