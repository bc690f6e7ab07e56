"""Results reproduce the committed reference bit for bit (tests/reference/metrics.py)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from tests.reference.metrics import (
    HERE,
    SWEEPS,
    TOLERANCE,
    first_difference,
    run_sweep,
    same_machine_as_capture,
)


@pytest.mark.parametrize("name", list(SWEEPS))
def test_metrics_match_the_reference(name: str, tmp_path: Path) -> None:
    same = same_machine_as_capture()
    difference = first_difference(
        pd.read_parquet(HERE / f"{name}.parquet"),
        run_sweep(name, tmp_path),
        0.0 if same else TOLERANCE,
    )
    how = "bit for bit" if same else "on another CPU than the capture's (tests/reference)"
    assert difference is None, (
        f"{name}, compared {how}: {difference}. If the change is meant to move results, "
        "recapture with `python -m tests.reference.metrics capture` and say so in the commit"
    )


def test_a_changed_number_is_named() -> None:
    reference = pd.read_parquet(HERE / "smoke.parquet")
    changed = reference.copy()
    changed.loc[7, "match_return"] = changed.loc[7, "match_return"] + 1e-12
    found = first_difference(reference, changed)
    assert found is not None and "match_return" in found
    row = reference.iloc[7]
    assert f"{row.game}" in found and f"match {row.match}" in found
    assert first_difference(reference, reference.copy()) is None
    one_run_less = reference[(reference.game != row.game) | (reference.seed != row.seed)]
    assert "runs differ" in (first_difference(reference, one_run_less) or "")
    assert "matches where" in (first_difference(reference, reference.iloc[1:]) or "")
    # Across machines the float32 sums may round differently; nothing else may differ.
    rounded = reference.copy()
    rounded["practice_reward_std"] = rounded["practice_reward_std"] * (1 + 1e-5)
    assert first_difference(reference, rounded) is not None
    assert first_difference(reference, rounded, TOLERANCE) is None
    assert "match_return" in (first_difference(reference, changed, TOLERANCE) or "")
