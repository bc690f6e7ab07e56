"""PacMan's matches in detail: each match's score, length, pellets eaten and outcome, per run.

A run's results keep each match's return and length; what a PacMan agent has learned shows more
plainly in the game's own counters (pellets eaten, caught or not). This plays a suite's PacMan
runs exactly as ``practice-bench run`` does (the same run config, so the same matches, bit for
bit) and keeps, from each match's last info, the game's counters::

    practice-bench experiment pacman-matches --suite quick --seeds 100-102 --out DIR

Each seed's matches go to ``DIR/<method>/seed_<n>.parquet``, written when the run is complete, so
rerunning the command skips the seeds already done. It prints, per seed and over the seeds, the
means over the last tenth of the matches (the report's final-score window).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from practice_bench.agents.budget import Budget
from practice_bench.agents.rollout import Played
from practice_bench.games.pacman.state import Outcome
from practice_bench.suites import Suite
from practice_bench.training import ONE_MATCH, RunConfig, Session

COUNTERS = ("pellets_eaten", "power_pellets_eaten", "ghosts_eaten")


class _CountingSession(Session):
    """A session that keeps the final info of every copy's match, block by block."""

    def __init__(self, config: RunConfig) -> None:
        super().__init__(config)
        self.match_infos: list[dict[str, Any]] = []

    def play(self, where: str, budget: Budget, copies: int) -> Played:
        played = super().play(where, budget, copies)
        if where == "match" and budget is ONE_MATCH:  # the block's match, not extra matches
            infos = self.match_env.final_infos[:copies]
            self.match_infos.extend(_counters(info) for info in infos)
        return played


def _counters(info: Mapping[str, Any]) -> dict[str, Any]:
    """The counters of a match's last info; its outcome (an int in the infos) by name: playing,
    cleared or caught."""
    counters = {name: info[name] for name in COUNTERS}
    counters["outcome"] = Outcome(info["outcome"]).name.lower()
    return counters


def play_counting(config: RunConfig) -> pd.DataFrame:
    """One run of ``config``: a row per match with its return, length and the game's counters."""
    session = _CountingSession(config)
    rows = []
    try:
        for block in range(session.blocks):
            for record, counters in zip(
                session.play_block(block),
                session.match_infos,
                strict=True,
            ):
                rows.append(
                    {
                        "match": record.match,
                        "match_return": record.match_return,
                        "match_length": record.match_length,
                        **counters,
                    }
                )
            session.match_infos.clear()
    finally:
        session.close()
    return pd.DataFrame(rows)


def final_window(matches: pd.DataFrame) -> pd.DataFrame:
    """The last tenth of a run's matches (at least one): the report's final-score window."""
    return matches.iloc[-max(1, len(matches) // 10) :]


def summary(matches: pd.DataFrame) -> dict[str, float]:
    """Means over the final window: score, length, pellets eaten, and the share caught/cleared."""
    last = final_window(matches)
    return {
        "final": float(last["match_return"].mean()),
        "length": float(last["match_length"].mean()),
        "pellets": float(last["pellets_eaten"].mean()),
        "ghosts": float(last["ghosts_eaten"].mean()),
        "caught": float((last["outcome"] == "caught").mean()),
        "cleared": float((last["outcome"] == "cleared").mean()),
    }


def pacman_matches(
    suite: Suite,
    seeds: Sequence[int],
    out: Path,
    method: str = "match_only",
    say: Callable[[str], Any] = print,
) -> pd.DataFrame:
    """Run (or read back) ``method`` on the suite's PacMan for every seed; one summary row per
    seed, then print them with their mean."""
    from practice_bench.runner import make_run_config

    entry = suite.entry("pacman")
    rows = []
    for seed in seeds:
        path = out / method / f"seed_{seed}.parquet"
        if path.exists():
            matches = pd.read_parquet(path)
        else:
            matches = play_counting(make_run_config(entry, method, seed))
            path.parent.mkdir(parents=True, exist_ok=True)
            partial = path.with_name(f".{path.name}.tmp")  # renamed once whole: no half files
            matches.to_parquet(partial, index=False)
            os.replace(partial, path)
        row = {"seed": seed, **summary(matches)}
        rows.append(row)
        say(_line(f"seed {seed}", row))
    table = pd.DataFrame(rows)
    if len(table) > 1:
        means = table.drop(columns="seed").mean().to_dict()
        spread = table["final"].std(ddof=1) / np.sqrt(len(table))
        say(_line(f"mean of {len(table)}", means) + f"  (final s.e. {spread:.1f})")
    return table


def _line(label: str, row: Mapping[str, float]) -> str:
    return (
        f"{label}: final {row['final']:.1f}, length {row['length']:.1f}, pellets "
        f"{row['pellets']:.1f}, ghosts {row['ghosts']:.2f}, caught {row['caught']:.0%}, "
        f"cleared {row['cleared']:.0%}"
    )
