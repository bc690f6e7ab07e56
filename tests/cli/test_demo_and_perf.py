"""The demo and perf commands: every option changes what they do."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from practice_bench import perf
from practice_bench.cli import app

runner = CliRunner()


def demo(tmp_path: Path, *args: str) -> tuple[str, list[str]]:
    result = runner.invoke(app, ["demo", "--out", str(tmp_path), *args])
    assert result.exit_code == 0, result.output
    return result.output, sorted(path.name for path in tmp_path.glob("*.png"))


def test_demo_saves_match_frames_and_a_practice_frame(tmp_path: Path) -> None:
    output, names = demo(tmp_path / "a", "--frames", "2", "--every", "100")
    assert names == [
        "pong_v1_match_final.png",
        "pong_v1_match_step00000.png",
        "pong_v1_match_step00100.png",
        "pong_v1_practice.png",
    ]
    assert "random player_0 vs scripted opponents" in output
    _, names = demo(tmp_path / "b", "--frames", "3", "--every", "50")
    assert "pong_v1_match_step00100.png" in names
    assert len(names) == 5


def test_demo_game_and_seed_change_the_match(tmp_path: Path) -> None:
    _, names = demo(tmp_path / "pacman", "--game", "pacman", "--frames", "1")
    assert names == [
        "pacman_v1_match_final.png",
        "pacman_v1_match_step00000.png",
        "pacman_v1_practice.png",
    ]
    first, _ = demo(tmp_path / "s0", "--game", "pacman", "--seed", "0", "--frames", "1")
    again, _ = demo(tmp_path / "s0b", "--game", "pacman", "--seed", "0", "--frames", "1")
    other, _ = demo(tmp_path / "s1", "--game", "pacman", "--seed", "1", "--frames", "1")
    summary = [text.splitlines()[0] for text in (first, again, other)]
    assert summary[0] == summary[1]
    assert summary[0] != summary[2]


def test_demo_rejects_an_unknown_game(tmp_path: Path) -> None:
    result = runner.invoke(app, ["demo", "--out", str(tmp_path), "--game", "chess"])
    assert result.exit_code == 2
    assert "unknown game 'chess'" in result.output
    assert "Traceback" not in result.output


@pytest.fixture
def fake_benchmarks(monkeypatch: pytest.MonkeyPatch) -> list[float]:
    """Two fast benchmarks in place of the real ones; records the seconds each was given."""
    calls: list[float] = []

    def fast(seconds: float) -> list[perf.Figure]:
        calls.append(seconds)
        return [perf.at_least("fast_steps_per_s", 10.0 / seconds, 5.0, "steps/s")]

    def slow(seconds: float) -> list[perf.Figure]:
        calls.append(seconds)
        return [perf.at_most("slow_ratio", 3.0, 1.5, "ratio")]

    monkeypatch.setattr(perf, "BENCHMARK_MODULES", ())
    monkeypatch.setattr(perf, "_BENCHMARKS", {"fast": fast, "slow": slow})
    return calls


def test_perf_json_only_and_seconds(fake_benchmarks: list[float]) -> None:
    result = runner.invoke(app, ["perf", "--json", "--only", "fast", "--seconds", "0.5"])
    assert result.exit_code == 0, result.output
    assert json.loads(result.output) == {"fast_steps_per_s": 20.0}
    assert fake_benchmarks == [0.5]
    result = runner.invoke(app, ["perf", "--json"])
    assert json.loads(result.output) == {"fast_steps_per_s": 5.0, "slow_ratio": 3.0}


def test_perf_table_shows_targets_and_whether_they_are_met(fake_benchmarks: list[float]) -> None:
    result = runner.invoke(app, ["perf", "--seconds", "1"])
    assert result.exit_code == 0, result.output
    lines = {line.split()[1]: line for line in result.output.splitlines() if "_" in line}
    assert ">= 5" in lines["fast_steps_per_s"] and "yes" in lines["fast_steps_per_s"]
    assert "<= 1.5" in lines["slow_ratio"] and "no" in lines["slow_ratio"]


def test_perf_rejects_unknown_benchmarks(fake_benchmarks: list[float]) -> None:
    result = runner.invoke(app, ["perf", "--only", "fast,warp"])
    assert result.exit_code == 2
    assert "unknown benchmarks ['warp']; known: fast, slow" in result.output
    assert fake_benchmarks == []


def test_perf_help_says_what_seconds_means_for_every_benchmark() -> None:
    import typer.main

    command = typer.main.get_command(app).get_command(None, "perf")  # type: ignore[attr-defined]
    (option,) = [param for param in command.params if param.name == "seconds"]
    help_text = " ".join(option.help.split())
    # Whole names: "lock" is in "blocks" too.
    missing = [
        name for name in perf.available() if not re.search(rf"\b{re.escape(name)}\b", help_text)
    ]
    assert not missing, f"--seconds' help does not say what it means for {missing}"
    assert "suite-cost plays this percent of every run's blocks (100: whole runs)" in help_text


def test_every_shipped_benchmark_module_registers_one() -> None:
    assert {"pong", "pacman", "corridor", "harness"} <= set(perf.available())


def test_the_harness_figures_are_ratios_of_the_sweeps() -> None:
    from practice_bench.perf.harness import figures

    seconds = {"local_1": 10.0, "local_2": 5.5, "ray_2": 5.61, "ray_start": 4.0}
    seconds |= {"local_warm_up": 1.0, "ray_warm_up": 3.0, "speedup": 1.9, "ray_ratio": 1.02}
    found = {figure.key: figure for figure in figures(seconds, "note")}
    assert found["harness_workers_speedup"].value == 1.9
    assert found["harness_workers_speedup"].met is True
    assert found["harness_ray_overhead"].value == pytest.approx(0.02)
    assert found["harness_ray_overhead"].met is True
    assert found["harness_sweep_ray_2_s"].value == 5.61
    slow = figures({**seconds, "speedup": 1.5, "ray_ratio": 1.2}, "note")
    assert [f.met for f in slow[:2]] == [False, False]


@pytest.mark.integration  # minutes of fresh processes: `make test-integration`
def test_the_fresh_process_benchmark_on_a_tiny_plan(tmp_path: Path) -> None:
    from practice_bench.backends import LocalBackend
    from practice_bench.perf.harness import fresh_process_figures, measure_fresh_process
    from practice_bench.runner import plan_sweep, run_sweep
    from practice_bench.suites import get_suite

    # The way compared with: one slot runs both runs in one process; by default, one each.
    suite = get_suite("smoke").with_overrides(matches=2)
    pids = {}
    for reuse in (False, True):
        plan = plan_sweep(suite, tmp_path / str(reuse), ["corridor"], ["match_only"], [0, 1])
        run_sweep(plan, LocalBackend(1, reuse_process=reuse))
        pids[reuse] = {
            json.loads((tmp_path / str(reuse) / run_id / "complete.json").read_text())["worker"][
                "pid"
            ]
            for run_id in plan.complete + tuple(job.run_id for job in plan.jobs)
        }
    assert len(pids[False]) == 2 and len(pids[True]) == 1
    tiny = {"corridor": {"suite": "smoke", "games": ["corridor"], "methods": ["match_only"]}}
    tiny["corridor"] |= {"seeds": [0], "matches": 2}
    measured = measure_fresh_process(tiny, rounds=2, workers=1)
    values = measured["corridor"]
    assert values["fresh"] > 0 and values["reused"] > 0 and values["runs"] == 1
    assert values["overhead_percent"] == pytest.approx(
        100 * (values["fresh"] / values["reused"] - 1), abs=50
    )  # the median of the rounds' overheads, near the medians' ratio
    found = {figure.key: figure for figure in fresh_process_figures(measured, 2)}
    assert found["harness_fresh_process_overhead_corridor"].unit == "%"
    assert "fresh_process" in perf.available() and "harness_sweep_reused_corridor_s" in found


def test_the_lock_benchmark_times_a_refused_second_sweep() -> None:
    from practice_bench.perf.harness import measure_lock_refusal

    measured = measure_lock_refusal(rounds=2)
    assert measured["refused"] is True
    assert 0 < measured["median"] <= measured["slowest"] < 60
    assert "lock" in perf.available()
