"""A sweep's progress as the terminal shows it: rich bars at a terminal, a line at each tenth of
a run in a log."""

from __future__ import annotations

import time
from typing import Any

# Run ids and errors are printed as rich markup, in which a variant's label
# (meta_gradient[learning_rate=0.001]) would be read as a style tag and vanish: they are escaped.
from rich.markup import escape

from .app import console

LOG_EVERY_S = 60.0  # in a log, a run's progress lines come at most this often


class SweepDisplay:
    """The live view of a sweep: runs done of total with an ETA, and each running run's matches.

    On a terminal it redraws in place; in a log (make bench, CI, a sweep left under nohup) it
    prints a line per finished run and, for runs of minutes, one each time a run passes another
    tenth of its matches (at most one a minute: short runs' logs stay a line a run).
    """

    def __init__(self, plan: Any) -> None:
        from rich.progress import (
            BarColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self.total = plan.total
        self.jobs = len(plan.jobs)
        self.skipped = len(plan.complete)
        self.finished = 0
        self.failed = 0
        self.fractions: dict[str, float] = {}
        self.progress = Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            TextColumn("{task.fields[count]}"),
            TimeElapsedColumn(),
            TextColumn("eta"),
            TimeRemainingColumn(),
            console=console,
        )
        self.overall = self.progress.add_task("runs", total=len(plan.jobs), count=self._count())
        self.running: dict[str, Any] = {}
        self.ended: set[str] = set()
        self.started: dict[str, float] = {}  # when each run's first report came
        # Per run: the tenths of its matches the last log line showed, and when it was printed.
        self.logged: dict[str, tuple[int, float]] = {}

    def _count(self) -> str:
        failed = f", {self.failed} failed" if self.failed else ""
        return f"{self.skipped + self.finished}/{self.total} runs done{failed}"

    def __enter__(self) -> SweepDisplay:
        self.progress.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.progress.stop()

    def _update_overall(self) -> None:
        done = self.finished + sum(self.fractions.values())
        self.progress.update(self.overall, completed=done, count=self._count())

    def on_progress(self, run_id: str, done: int, matches: int) -> None:
        if run_id in self.ended:
            return
        if run_id not in self.running:
            self.running[run_id] = self.progress.add_task(
                f"  {escape(run_id)}", total=matches, count=f"0/{matches} matches"
            )
        self.progress.update(
            self.running[run_id], completed=done, count=f"{done}/{matches} matches"
        )
        self.fractions[run_id] = done / max(matches, 1)
        self._update_overall()
        if not console.is_terminal:
            self._log_progress(run_id, done, matches)

    def _log_progress(self, run_id: str, done: int, matches: int) -> None:
        # A log gets no redrawn bars: so that a long run shows how far it is, a line at each tenth.
        now = time.monotonic()
        start = self.started.setdefault(run_id, now)
        tenths = done * 10 // max(matches, 1)
        shown, when = self.logged.get(run_id, (0, start))
        if done < matches and tenths > shown and now - when >= LOG_EVERY_S:
            self.logged[run_id] = (tenths, now)
            console.print(
                f"  {escape(run_id)}: {done:,}/{matches:,} matches after "
                f"{(now - start) / 60:.1f} min",
                highlight=False,
            )

    def on_outcome(self, outcome: Any) -> None:
        task = self.running.pop(outcome.run_id, None)
        if task is not None:
            self.progress.remove_task(task)
        self.fractions.pop(outcome.run_id, None)
        self.ended.add(outcome.run_id)
        self.finished += 1
        if outcome.failed:
            self.failed += 1
            console.print(
                f"[red]failed[/] {escape(outcome.run_id)} after {outcome.matches_done} matches: "
                f"{escape(str(outcome.error))}",
                highlight=False,
            )
        else:
            console.print(
                f"done {escape(outcome.run_id)}: {outcome.matches_done} matches in "
                f"{outcome.seconds:.1f} s",
                highlight=False,
            )
        self._update_overall()
