"""A sweep's expected cost (practice_bench/costs.py), from the suites' measured runs."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import pytest

from practice_bench import costs
from practice_bench.runner import Variant, plan_sweep
from practice_bench.suites import get_suite


def test_the_stored_costs_are_what_the_committed_runs_give() -> None:
    assert costs.main(["--check"]) == 0
    quick = costs.stored()["quick"]
    suite = get_suite("quick")
    assert (quick["version"], quick["digest"]) == (suite.version, suite.digest)
    assert quick["machine"] == "AMD EPYC, AVX512"
    assert set(quick["runs"]["pacman"]) == set(get_suite("quick").methods)


def test_a_suite_s_description_names_the_time_its_measured_sweep_takes() -> None:
    # `practice-bench list` shows the descriptions: "days on 2 cores" for a sweep of hours misled.
    units = {"s": "seconds", "min": "minutes", "h": "hours"}
    for name, known in costs.stored().items():
        suite = get_suite(name)
        said = re.findall(r"\b(seconds|minutes|hours|days)\b", suite.description)
        if not said or known["version"] != suite.version:
            continue
        every = [cost for runs in known["runs"].values() for cost in runs.values()]
        wall = costs.duration(costs.makespan(every * len(suite.seeds), 2))
        assert units[wall.split()[-1]] in said, f"{name}: {suite.description!r}, but {wall}"


def test_runs_go_longest_first_to_the_first_free_worker() -> None:
    assert costs.makespan([3, 5, 3, 4, 3], 2) == 10  # 5+3+..., 4+3+3
    assert costs.makespan([3, 5, 3, 4, 3], 1) == 18
    assert costs.makespan([3, 5, 3, 4, 3], 8) == 5


def test_a_sweep_is_estimated_from_its_runs(tmp_path: Path) -> None:
    quick = get_suite("quick")
    runs = costs.stored()["quick"]["runs"]
    plan = plan_sweep(quick, tmp_path / "a", ["pacman"], [Variant("match_only")], [0, 1, 2])
    found = costs.estimate(quick, plan.jobs, 2)
    assert found is not None and found.guessed == ()
    assert found.cpu_seconds == pytest.approx(3 * runs["pacman"]["match_only"])
    assert found.wall_seconds == pytest.approx(2 * runs["pacman"]["match_only"])
    machine = costs.stored()["quick"]["machine"]
    assert f"quick v{quick.version}'s runs as measured on {machine}" in found.describe()
    one = runs["pacman"]["match_only"]
    assert found.describe().startswith(
        f"expected {costs.duration(3 * one)} of CPU, {costs.duration(2 * one)} of wall time"
    )
    # Fewer matches, fewer seconds; a method without measured costs counts as the costliest.
    shorter = quick.with_overrides(matches=50)
    plan = plan_sweep(shorter, tmp_path / "b", ["pacman"], [Variant("match_only")], [0])
    fraction = 50 / quick.games["pacman"].schedule.matches
    assert costs.estimate(shorter, plan.jobs, 2).cpu_seconds == pytest.approx(  # type: ignore[union-attr]
        runs["pacman"]["match_only"] * fraction
    )
    job = plan.jobs[0]
    stranger = type(job)(job.run_id, {**job.config, "method": "somebody_elses"}, {}, 1)
    guessed = costs.estimate(shorter, [stranger], 1)
    assert guessed is not None and guessed.guessed == ("somebody_elses",)
    assert guessed.cpu_seconds == pytest.approx(max(runs["pacman"].values()) * fraction)
    assert "somebody_elses counted as the costliest measured method" in guessed.describe()
    # No measured costs for the suite (or its version): no estimate; nor for a suite under the
    # same name whose content differs, or whose learner options were changed.
    assert costs.estimate(get_suite("paper"), plan.jobs, 2) is None
    other = quick.with_overrides(learner_options={"learning_rate": 0.1})
    assert costs.estimate(other, plan.jobs, 2) is None
    renamed = dataclasses.replace(get_suite("smoke"), name="quick", version=quick.version)
    assert costs.estimate(renamed, plan.jobs, 2) is None


def test_the_smoke_suite_s_costs_are_its_shipped_baselines_runs(tmp_path: Path) -> None:
    smoke = get_suite("smoke")
    known = costs.stored()["smoke"]
    assert (known["version"], known["digest"]) == (smoke.version, smoke.digest)
    assert set(known["runs"]) == set(smoke.games)
    assert all(set(runs) == set(smoke.methods) for runs in known["runs"].values())
    plan = plan_sweep(smoke, tmp_path, ["pong"], [Variant("meta_gradient")], [0, 1])
    found = costs.estimate(smoke, plan.jobs, 2)
    assert found is not None
    assert found.cpu_seconds == pytest.approx(2 * known["runs"]["pong"]["meta_gradient"])
    assert "smoke v3's runs as measured on" in found.describe()
    assert "each sandboxed run's seconds" in found.describe()


def test_durations_read_as_planned() -> None:
    assert [costs.duration(s) for s in (0.4, 12, 600, 33675)] == [
        "under 1 s",
        "12 s",
        "10 min",
        "9.4 h",
    ]
