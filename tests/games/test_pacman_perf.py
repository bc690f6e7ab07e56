"""The pacman benchmark of `practice-bench perf` runs and reports its figures (timing unchecked)."""

from __future__ import annotations

import pytest

from practice_bench import perf
from practice_bench.perf import pacman as pacman_perf


def test_the_pacman_benchmark_reports_both_figures_and_its_anchors(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def no_ale() -> None:
        raise ImportError("ale_py is not installed")

    monkeypatch.setattr(pacman_perf, "make_ale_mspacman", no_ale)  # ALE takes seconds per round
    assert "pacman" in perf.available()
    figures = {figure.key: figure for figure in pacman_perf.pacman_speed(0.05)}
    for key in (
        "pacman_pixels_steps_per_s",
        "pacman_features_steps_per_s",
        "pacman_directions_steps_per_s",
    ):
        assert figures[key].value > 0 and figures[key].met in (True, False)
        assert figures[key].target.startswith(">= ")
    assert figures["ale_mspacman_steps_per_s"].value is None
    assert "not measured: needs ale-py" in figures["ale_mspacman_steps_per_s"].note
    assert figures["pacman_bare_rules_cycles_per_s"].value > 0
    for observation in ("features", "directions"):
        ratio = figures[f"pacman_{observation}_decision_in_bare_cycles"].value
        expected = (
            figures["pacman_bare_rules_cycles_per_s"].value
            / figures[f"pacman_{observation}_steps_per_s"].value
        )
        assert ratio == pytest.approx(expected)


def test_the_benchmark_env_is_a_match_against_two_directional_ghosts() -> None:
    env = pacman_perf.make_pacman("features")
    assert env.aec.possible_agents == ["pacman_0", "ghost_0", "ghost_1"]
    assert [type(policy).__name__ for policy in env.policies.values()] == ["DirectionalGhost"] * 2
    assert env.observation_space.shape == (11, 20, 7)
    assert pacman_perf.make_pacman("directions").observation_space.shape == (22,)
