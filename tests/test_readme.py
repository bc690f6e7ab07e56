"""The README's worked example of a practice method runs as written, on REINFORCE and on A2C."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def python_block(containing: str) -> str:
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.DOTALL)
    return next(block for block in blocks if containing in block)


def test_the_worked_example_method_registers_and_runs_on_both_learners(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from practice_bench.agents.methods import METHODS

    monkeypatch.delitem(METHODS, "visit_counts", raising=False)  # put back after the test
    namespace: dict = {}
    exec(compile(python_block("class VisitCounts"), "README.md", "exec"), namespace)
    assert METHODS["visit_counts"] is namespace["VisitCounts"]
    # The README's run block, with fewer matches so that the test takes seconds.
    run_block = python_block("RunConfig(")
    short = run_block.replace("matches=20", "matches=3").replace("matches=32", "matches=16")
    assert short.count("matches=") == run_block.count("matches=") and short != run_block
    exec(compile(short, "README.md", "exec"), namespace)
    records = namespace["records"]
    assert len(records) == 3 and all(r.practice_env_steps > 0 for r in records)
    # Novelty rewards lie in (0, 1], and practice was rewarded with them.
    assert all(0 < r.practice_reward_min <= r.practice_reward_max <= 1 for r in records)
    printed = capsys.readouterr().out.strip()
    assert re.fullmatch(r"\[(-?\d+, ){4}-?\d+\]", printed), printed
    assert namespace["config"].learner == "a2c"
