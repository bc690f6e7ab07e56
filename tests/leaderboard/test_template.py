"""The template a submitter copies (submissions/visit_counts) runs on every game within a fixed
amount of memory."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from practice_bench.agents.methods.loading import load_methods_from
from practice_bench.agents.methods.registry import METHODS
from practice_bench.leaderboard.submission import LEADERBOARDS
from practice_bench.runner import make_run_config
from practice_bench.suites import get_suite
from practice_bench.training import Session


@pytest.mark.parametrize("game", ["corridor", "pong", "pacman"])
def test_the_template_counts_in_a_table_of_fixed_size(
    game: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delitem(METHODS, "visit_counts", raising=False)  # put back after the test
    (method_class,) = load_methods_from(LEADERBOARDS / "submissions" / "visit_counts" / "method.py")
    suite = get_suite("smoke")
    session = Session(make_run_config(suite.entry(game), "visit_counts", 0, {"scale": 0.5}))
    try:
        rows = [row for block in range(session.blocks) for row in session.play_block(block)]
    finally:
        session.close()
    method = session.method
    assert isinstance(method, method_class)
    assert method.visits.shape == (2**16,) and method.visits.nbytes == 512 * 1024
    assert method.visits.sum() == sum(row.practice_env_steps for row in rows) > 0
    assert rows[0].practice_reward_max == 0.5  # scale: everything is new at first
    # The same observation always lands in the same cell, and distinct ones mostly do not.
    module = __import__(method_class.__module__, fromlist=["buckets"])
    states = np.random.default_rng(0).random((1000, 3, 4)).astype(np.float32)
    cells = module.buckets(torch.from_numpy(states))
    assert np.array_equal(cells, module.buckets(torch.from_numpy(states.copy())))
    assert len(set(cells.tolist())) > 990
