"""The calibration that scales stored costs to this machine (practice_bench/calibration.py)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from practice_bench import calibration, costs

MACHINE = "AMD EPYC, AVX2"


def _estimate(machine: str = MACHINE) -> costs.Estimate:
    return costs.Estimate(
        1000.0, 600.0, "quick v6's runs as measured on AMD EPYC", ("mine",), machine
    )


def test_an_estimate_scales_by_the_machine_s_speed() -> None:
    speed = calibration.Speed(0.5, 1.0, {"cpu_seconds": 2.0, "machine": "AMD EPYC, AVX2"})
    scaled = _estimate().scaled(speed)
    assert (scaled.cpu_seconds, scaled.wall_seconds, scaled.guessed) == (500.0, 300.0, ("mine",))
    said = scaled.describe()
    assert said.startswith("expected 8 min of CPU, 5 min of wall time (quick v6's runs")
    assert "scaled by 0.50 to this machine, whose calibration took 1.0 s of CPU against" in said


def test_a_machine_s_figure_is_measured_once_then_read_from_the_cache(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("PRACTICE_BENCH_CACHE", str(tmp_path))
    reference = calibration.reference(MACHINE)["cpu_seconds"]
    measured = []
    monkeypatch.setattr(calibration, "measure", lambda: measured.append(1) or reference * 3)
    first = calibration.here(MACHINE)
    assert first.factor == pytest.approx(3.0) and measured == [1]
    (cached,) = tmp_path.glob("calibration-*.json")
    assert json.loads(cached.read_text()) == {"cpu_seconds": reference * 3}
    again = calibration.here(MACHINE)
    assert again.factor == pytest.approx(3.0) and measured == [1]  # not measured again
    cached.write_text("not json")  # a damaged cache is measured again, never trusted
    calibration.here(MACHINE)
    assert measured == [1, 1]


def test_an_estimate_is_scaled_against_its_own_machine_s_figure(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("PRACTICE_BENCH_CACHE", str(tmp_path))
    machines = calibration.references()["machines"]
    assert len(machines) >= 2  # the costs come from more than one machine
    monkeypatch.setattr(calibration, "measure", lambda: 1.0)
    for name, figure in machines.items():
        scaled = calibration.scale(_estimate(name))
        assert scaled.cpu_seconds == pytest.approx(1000.0 / figure["cpu_seconds"])
        assert f"against {figure['cpu_seconds']:.1f} s on {name}" in scaled.basis
    kept = calibration.scale(_estimate("a machine no one calibrated"))
    assert kept.cpu_seconds == 1000.0
    assert "no calibration figure for 'a machine no one calibrated'" in kept.basis


def test_an_estimate_stays_unscaled_and_says_why_where_the_calibration_fails(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("PRACTICE_BENCH_CACHE", str(tmp_path))

    def broken() -> float:
        raise RuntimeError("calibration on pong failed: no pymunk")

    monkeypatch.setattr(calibration, "measure", broken)
    kept = calibration.scale(_estimate())
    assert kept.cpu_seconds == 1000.0
    assert kept.basis.endswith("not scaled to this machine: calibration on pong failed: no pymunk")


@pytest.mark.integration  # minutes of fresh processes: `make test-integration`
def test_the_workload_runs_and_the_reference_names_its_machine() -> None:
    seconds = calibration.measure()
    assert 0.1 < seconds < 120
    known = calibration.references()
    assert known["workload"] == [list(part) for part in calibration.WORKLOAD]
    assert all(figure["cpu_seconds"] > 0 for figure in known["machines"].values())
    measured_on = {costs.stored()[suite]["machine"] for suite in ("quick", "smoke")}
    assert set(known["machines"]) >= measured_on
