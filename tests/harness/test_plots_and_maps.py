"""Learning curves from results, the reward-map procedure, and their figures."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch

from practice_bench.cli.experiments import study_tool
from practice_bench.plots import learning_curves, plot_learning_curves
from practice_bench.suites import paper_schedule
from practice_bench.training import RunConfig, Session

# A study tool (notebooks/study/tools/), as `practice-bench experiment` imports it.
reward_maps = study_tool("corridor_reward_maps")
converged_reward_map = reward_maps.converged_reward_map
map_rewards = reward_maps.map_rewards
plot_reward_maps = reward_maps.plot_reward_maps
reward_map = reward_maps.reward_map


def fake_results() -> pd.DataFrame:
    rows = []
    for method, offset in (("match_only", 0.0), ("meta_gradient", 1.0)):
        for seed, returns in enumerate(([0, 1, 2], [2, 3, 4])):
            steps = 0
            for match, value in enumerate(returns):
                steps += 10 * (seed + 1)
                rows.append(
                    {
                        "game": "corridor",
                        "method": method,
                        "seed": seed,
                        "match": match,
                        "match_return": value + offset,
                        "env_steps": steps,
                    }
                )
    return pd.DataFrame(rows)


def test_learning_curves_by_hand() -> None:
    curves = learning_curves(fake_results())
    mine = curves[curves.method == "match_only"]
    assert mine["match"].tolist() == [0, 1, 2]
    assert mine["mean"].tolist() == [1.0, 2.0, 3.0]
    assert mine["sem"].tolist() == pytest.approx(
        [np.sqrt(2) / np.sqrt(2)] * 3
    )  # std 1.414, 2 seeds
    assert (curves[curves.method == "meta_gradient"]["mean"] == mine["mean"].to_numpy() + 1).all()
    smoothed = learning_curves(fake_results(), window=2)
    assert smoothed[smoothed.method == "match_only"]["mean"].tolist() == [1.0, 1.5, 2.5]


def test_learning_curves_over_env_steps_stay_within_every_seed() -> None:
    curves = learning_curves(fake_results(), x="env_steps", points=5)
    mine = curves[curves.method == "match_only"]
    assert mine["env_steps"].tolist() == pytest.approx([20, 22.5, 25, 27.5, 30])
    # From 20 steps (seed 1's first match) to 30 (seed 0's last); seed 1 is interpolated.
    assert mine["mean"].iloc[0] == pytest.approx((1 + 2) / 2)
    assert mine["mean"].iloc[-1] == pytest.approx((2 + 2.5) / 2)


def test_learning_curves_reject_bad_arguments() -> None:
    with pytest.raises(ValueError, match="x='time' is not allowed"):
        learning_curves(fake_results(), x="time")
    with pytest.raises(ValueError, match="window=0 is not allowed"):
        learning_curves(fake_results(), window=0)
    with pytest.raises(ValueError, match=r"lack the columns \['env_steps'\]"):
        learning_curves(fake_results().drop(columns="env_steps"))


def test_plots_are_written(tmp_path: Path) -> None:
    png = plot_learning_curves(fake_results(), tmp_path / "curves.png", window=2)
    svg = plot_learning_curves(fake_results(), tmp_path / "steps.svg", x="env_steps")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and svg.read_text().lstrip().startswith("<")
    with pytest.raises(ValueError, match=r"methods \['oracle'\] are not in the results"):
        plot_learning_curves(fake_results(), tmp_path / "x.png", methods=["oracle"])


@pytest.mark.parametrize("suffix", ["png", "svg", "pdf"])
def test_a_figure_made_again_from_the_same_results_is_the_same_file(
    tmp_path: Path, suffix: str
) -> None:
    """No date stamp and no random SVG ids: a committed figure is what its command makes."""
    first = plot_learning_curves(fake_results(), tmp_path / f"first.{suffix}", window=2)
    again = plot_learning_curves(fake_results(), tmp_path / f"again.{suffix}", window=2)
    assert first.read_bytes() == again.read_bytes()


def test_paused_policy_stays_and_the_reward_keeps_learning(tmp_path: Path) -> None:
    config = RunConfig(paper_schedule("corridor", 2), "meta_gradient", 0)
    session = Session(config)
    session.play_block(0)
    session.learner.paused = True
    policy = [p.detach().clone() for p in session.learner.policy.parameters()]
    value = [p.detach().clone() for p in session.learner.value.parameters()]
    before = reward_map(session)
    for index in range(1, 4):
        session.play_block(index)
    assert all(
        torch.equal(a, b) for a, b in zip(policy, session.learner.policy.parameters(), strict=True)
    )
    assert not all(
        torch.equal(a, b) for a, b in zip(value, session.learner.value.parameters(), strict=True)
    )
    assert not np.array_equal(before, reward_map(session))
    session.close()

    entry = converged_reward_map(config, 1, check_every=2, tolerance=10.0, max_blocks=6)
    assert entry.at_match == 1 and entry.blocks == 2 and entry.did_converge  # huge tolerance
    assert entry.converged.shape == (2, 8) and np.all(np.abs(entry.converged) <= 1)
    strict = converged_reward_map(config, 1, check_every=2, tolerance=0.0, max_blocks=4)
    assert strict.blocks == 4 and not strict.did_converge
    png = plot_reward_maps([entry, strict], tmp_path / "maps.png")
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_the_maps_table_is_written_atomically(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    table = tmp_path / "corridor_reward_maps.json"
    table.write_text("the previous table")
    real_replace = os.replace

    def crash_on_the_table(source: str, target: str) -> None:
        if str(target).endswith(".json"):  # the figure before it is written as it is
            raise OSError(28, "No space left on device")
        real_replace(source, target)

    monkeypatch.setattr(os, "replace", crash_on_the_table)
    with pytest.raises(OSError, match="No space left"):
        map_rewards(tmp_path, [0], [1], check_every=2, tolerance=10.0, max_blocks=2, say=len)
    assert table.read_text() == "the previous table", "never half a table"


def test_maps_need_a_reward_network() -> None:
    session = Session(RunConfig(paper_schedule("corridor", 1), "match_only", 0))
    with pytest.raises(ValueError, match="method 'match_only' has no reward network"):
        reward_map(session)
    session.close()
