"""Task functions for the local backend that fail on purpose (module level: workers import them)."""

from __future__ import annotations

import os
import time

from practice_bench.backends import Job, Outcome, ProgressFn, execute_job


def dies_on_seed_1(job: Job, report: ProgressFn, interval: float) -> Outcome:
    """Kill the worker process running a seed-1 run, after it reported its start."""
    if job.run_id.endswith("seed_1"):
        report(job.run_id, 0, job.matches)
        time.sleep(0.5)  # the start report reaches the driver before the worker is gone
        os._exit(3)
    return execute_job(job, report, interval)


def raises_on_seed_1(job: Job, report: ProgressFn, interval: float) -> Outcome:
    """A seed-1 run raises inside the run after its second match; others run as usual."""

    def reporting(run_id: str, done: int, matches: int) -> None:
        if run_id.endswith("seed_1") and done == 2:
            raise RuntimeError("boom after match 2")
        report(run_id, done, matches)

    return execute_job(job, reporting, 0.0)
