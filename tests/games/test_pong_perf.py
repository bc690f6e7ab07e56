"""The pong benchmark runs and reports every figure it promises (its speeds are not asserted:
timed assertions do not belong in tests; `practice-bench perf` measures them)."""

from __future__ import annotations

import pytest

from practice_bench.perf import available
from practice_bench.perf import pong as pong_perf
from practice_bench.perf.pong import CyclesOfAEC, make_cooperative_pong

KEYS = {
    "pong_pixels_steps_per_s",
    "pong_features_steps_per_s",
    "ale_pong_steps_per_s",
    "coop_pong_steps_per_s",
    "pong_pixels_over_ale",
    "pong_pixels_over_coop",
    "pong_bare_pymunk_steps_per_s",
    "pong_features_decision_in_pymunk_steps",
}


def test_the_figures_are_the_rates_and_their_ratios(monkeypatch: pytest.MonkeyPatch) -> None:
    rates = {"pong_pixels": 12_000.0, "pong_features": 40_000.0, "ale_pong": 3_000.0}
    rates["coop_pong"] = 1_500.0
    measured: list[str] = []

    def fake_rates(makers: dict, seconds: float) -> dict[str, float]:
        measured.extend(makers)
        return {name: rates[name] for name in makers}

    monkeypatch.setattr(pong_perf, "interleaved_rates", fake_rates)
    monkeypatch.setattr(pong_perf, "bare_pymunk_steps_per_second", lambda seconds: 400_000.0)
    figures = {figure.key: figure for figure in pong_perf.pong_speed(0.05)}
    assert set(figures) == KEYS and set(measured) == set(rates)
    assert figures["pong_pixels_over_ale"].value == 4.0 and figures["pong_pixels_over_ale"].met
    assert figures["pong_pixels_over_coop"].value == 8.0
    assert figures["pong_pixels_over_coop"].met is False  # the target is 10x
    assert figures["pong_features_steps_per_s"].met
    assert figures["pong_features_decision_in_pymunk_steps"].value == 10.0


@pytest.mark.slow
def test_the_pong_benchmark_measures_every_figure() -> None:
    figures = {figure.key: figure for figure in available()["pong"](0.05)}
    assert set(figures) == KEYS
    assert all(figure.value is not None and figure.value > 0 for figure in figures.values())


def test_a_cooperative_pong_decision_is_one_cycle_of_both_paddles() -> None:
    env: CyclesOfAEC = make_cooperative_pong()
    env.reset(seed=0)
    game = env.aec.env  # cooperative_pong's game object counts the frames it has played
    for decision in range(1, 6):
        *_, terminated, truncated, _ = env.step(0)
        assert not (terminated or truncated)
        assert game.num_frames == decision  # its world moved once per decision
        assert env.aec.agent_selection == env.learner
    env.close()
