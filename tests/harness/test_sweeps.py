"""Sweeps on both backends: identical metrics, per-match progress, resuming, failures recorded."""

from __future__ import annotations

import hashlib
import json
import re
from collections import defaultdict
from pathlib import Path

import pandas as pd
import pytest

from practice_bench.backends import BackendError, LocalBackend, RayBackend, make_backend
from practice_bench.leaderboard.machine import IDENTITY, NUMPY_BLAS, machine
from practice_bench.provenance import source_digest
from practice_bench.results import (
    COMPLETE_FILE,
    FAILED_FILE,
    METRICS_FILE,
    ResultsError,
    load_results,
    load_status,
)
from practice_bench.runner import Plan, plan_sweep, run_sweep
from practice_bench.suites import Suite, get_suite
from practice_bench.training import RunConfig, run

from .stand_ins import dies_on_seed_1, raises_on_seed_1

# End to end (fresh processes, sandboxes, kernels, installs): `make test-integration`; CI runs it.
pytestmark = pytest.mark.integration

METHODS = ["match_only", "random_reward", "meta_gradient"]
GAMES = ["corridor", "pong", "pacman"]  # REINFORCE, and A2C on its env copies


def corridor_plan(out: Path, methods: list[str] = METHODS, seeds: list[int] | None = None) -> Plan:
    return plan_sweep(get_suite("smoke"), out, ["corridor"], methods, seeds or [0, 1])


def metrics(out: Path) -> pd.DataFrame:
    return load_results(out).drop(columns="wall_time")


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, dict]]:
    """The same sweep on one local worker, two local workers and a local Ray instance."""
    done = {}
    for name, backend in (
        ("local_1", LocalBackend(1, progress_interval=0.0)),
        ("local_2", LocalBackend(2)),
        ("ray", RayBackend(workers=2, progress_interval=0.0)),
    ):
        out = tmp_path_factory.mktemp(name)
        events: dict[str, list[tuple[int, int]]] = defaultdict(list)
        plan = plan_sweep(get_suite("smoke"), out, GAMES, METHODS, [0, 1])
        summary = run_sweep(plan, backend, lambda run_id, d, m, e=events: e[run_id].append((d, m)))
        assert summary.failed == [] and len(summary.completed) == 18, summary
        done[name] = (out, dict(events))
    return done


def test_same_metrics_whichever_backend_and_worker_count(sweeps: dict) -> None:
    first = metrics(sweeps["local_1"][0])
    assert len(first) == 6 * 6 + 2 * 6 * 3  # corridor: 6 matches a run; pong, pacman: 3
    pd.testing.assert_frame_equal(first, metrics(sweeps["local_2"][0]))
    pd.testing.assert_frame_equal(first, metrics(sweeps["ray"][0]))
    # ... and the same as the run in this process.
    config = RunConfig.from_dict(
        json.loads((sweeps["ray"][0] / "corridor/meta_gradient/seed_1/config.json").read_text())
    )
    here = pd.DataFrame([record.__dict__ for record in run(config)]).drop(columns="wall_time")
    mine = first[(first.game == "corridor") & (first.method == "meta_gradient") & (first.seed == 1)]
    assert mine["match_return"].tolist() == here["match_return"].tolist()
    assert mine["practice_reward_mean"].tolist() == here["practice_reward_mean"].tolist()
    # Seeds matter: the same method on another seed plays other matches.
    other = first[(first.game == "pong") & (first.method == "match_only")]
    assert (
        other[other.seed == 0]["match_length"].tolist()
        != other[other.seed == 1]["match_length"].tolist()
    )


def test_workers_report_every_match(sweeps: dict) -> None:
    for name in ("local_1", "ray"):
        events = sweeps[name][1]
        assert set(events) == {f"{g}/{m}/seed_{s}" for g in GAMES for m in METHODS for s in (0, 1)}
        for run_id, reports in events.items():
            matches = 6 if run_id.startswith("corridor") else 3
            assert reports == [(done, matches) for done in range(matches + 1)], (name, run_id)
    # The default interval reports the start and the end at least.
    for run_id, reports in sweeps["local_2"][1].items():
        matches = 6 if run_id.startswith("corridor") else 3
        assert reports[0] == (0, matches) and reports[-1] == (matches, matches)


def test_each_run_records_its_backend_and_worker(sweeps: dict) -> None:
    for name, words in (("local_2", "local, 2 workers"), ("ray", "ray on a local instance")):
        marker = json.loads(
            (sweeps[name][0] / "corridor/match_only/seed_0" / COMPLETE_FILE).read_text()
        )
        assert marker["backend"].startswith(words)
        assert marker["worker"]["threads"] == 1 and marker["rows"] == marker["matches"] == 6
        assert 0 < marker["worker"]["cpu_seconds"] <= marker["seconds"] + 0.1
        # The machine the run's bit-identity holds on, as the leaderboard compares machines.
        here = machine()
        assert marker["worker"]["machine"] == {
            key: here[key] for key in (*IDENTITY, "torch_capability", NUMPY_BLAS)
        }


def test_ray_runs_at_most_workers_at_once_in_the_plans_order(tmp_path: Path) -> None:
    """On a 2-CPU instance with workers=1 the runs go one by one, longest first as planned."""
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        plan = corridor_plan(tmp_path, ["match_only", "meta_gradient"], [0])
        events: list[tuple[str, str]] = []

        def started(run_id: str, done: int, matches: int) -> None:
            if done == 0:
                events.append(("start", run_id))

        summary = run_sweep(
            plan,
            RayBackend(workers=1, progress_interval=0.0),
            started,
            lambda outcome: events.append(("end", outcome.run_id)),
        )
    finally:
        ray.shutdown()
    assert not summary.failed
    order = [job.run_id for job in plan.jobs]
    assert order[0].startswith("corridor/meta_gradient")  # it practises: the longer run
    assert events == [(kind, run_id) for run_id in order for kind in ("start", "end")]


def test_resuming_runs_only_what_is_missing(tmp_path: Path) -> None:
    out = tmp_path / "out"
    run_sweep(corridor_plan(out, ["match_only"]), LocalBackend(2))
    kept = (out / "corridor/match_only/seed_0" / METRICS_FILE).read_bytes()
    unfinished = out / "corridor/match_only/seed_1"
    (unfinished / COMPLETE_FILE).unlink()  # as if the sweep had stopped before the marker
    plan = corridor_plan(out, ["match_only", "random_reward"], [0, 1])
    assert plan.complete == ("corridor/match_only/seed_0",)
    assert plan.retried == ("corridor/match_only/seed_1",)
    assert [job.run_id for job in plan.jobs] == [  # the longest (practising) first
        "corridor/random_reward/seed_0",
        "corridor/random_reward/seed_1",
        "corridor/match_only/seed_1",
    ]
    summary = run_sweep(plan, LocalBackend(2))
    assert summary.skipped == 1 and len(summary.completed) == 3
    assert (out / "corridor/match_only/seed_0" / METRICS_FILE).read_bytes() == kept
    assert load_results(out).groupby(["method", "seed"]).size().eq(6).all()
    again = corridor_plan(out, ["match_only", "random_reward"], [0, 1])
    assert again.jobs == () and len(again.complete) == 4


def test_a_run_that_raises_is_recorded_and_the_sweep_goes_on(tmp_path: Path) -> None:
    summary = run_sweep(
        corridor_plan(tmp_path, ["match_only", "random_reward"]),
        LocalBackend(2, task=raises_on_seed_1),
    )
    assert sorted(summary.completed) == [
        "corridor/match_only/seed_0",
        "corridor/random_reward/seed_0",
    ]
    assert sorted(run_id for run_id, _ in summary.failed) == [
        "corridor/match_only/seed_1",
        "corridor/random_reward/seed_1",
    ]
    failure = json.loads((tmp_path / "corridor/match_only/seed_1" / FAILED_FILE).read_text())
    assert failure["error"] == "RuntimeError: boom after match 2"
    assert "Traceback" in failure["traceback"] and failure["matches_done"] == 2
    assert not (tmp_path / "corridor/match_only/seed_1" / METRICS_FILE).exists()
    status = load_status(tmp_path).set_index(["method", "seed"])["status"]
    assert status.to_dict() == {
        ("match_only", 0): "complete",
        ("match_only", 1): "failed",
        ("random_reward", 0): "complete",
        ("random_reward", 1): "failed",
    }
    assert set(load_results(tmp_path)["seed"]) == {0}  # failed runs are not results
    assert (load_status(tmp_path)["seconds"] >= 0).all()
    # Rerunning retries the failed runs (here with the real task, so they complete).
    retry = corridor_plan(tmp_path, ["match_only", "random_reward"])
    assert sorted(retry.retried) == ["corridor/match_only/seed_1", "corridor/random_reward/seed_1"]
    run_sweep(retry, LocalBackend(1))
    assert not list(tmp_path.rglob(FAILED_FILE))


def test_a_worker_that_dies_fails_its_run_only(tmp_path: Path) -> None:
    summary = run_sweep(
        corridor_plan(tmp_path, ["match_only", "random_reward"]),
        LocalBackend(2, task=dies_on_seed_1),
    )
    assert sorted(summary.completed) == [
        "corridor/match_only/seed_0",
        "corridor/random_reward/seed_0",
    ]
    assert all(
        error.startswith("WorkerDied: the run's process died") for _, error in summary.failed
    )
    assert sorted(run_id for run_id, _ in summary.failed) == [
        "corridor/match_only/seed_1",
        "corridor/random_reward/seed_1",
    ]


def test_a_kept_slot_serves_the_next_sweep_and_ends_with_close(tmp_path: Path) -> None:
    """keep_slots (a Ray worker's slot, backends/ray_cluster.py): the next sweep's runs fork
    from the same slot, each still in a fresh process (the same run gives the same metrics);
    close() ends the slot and its scratch folder. Without it a sweep's slots end with it."""
    kept = LocalBackend(1, keep_slots=True)
    run_sweep(corridor_plan(tmp_path / "first", ["meta_gradient"], [0]), kept)
    (slot,) = kept._started
    assert slot.process.poll() is None and slot.scratch and Path(slot.scratch).is_dir()
    summary = run_sweep(corridor_plan(tmp_path / "second", ["meta_gradient"], [0]), kept)
    assert summary.completed == ["corridor/meta_gradient/seed_0"] and kept._started == [slot]
    pd.testing.assert_frame_equal(metrics(tmp_path / "first"), metrics(tmp_path / "second"))
    kept.close()
    assert slot.process.poll() is not None and not Path(slot.scratch).exists()
    plain = LocalBackend(1)
    run_sweep(corridor_plan(tmp_path / "third", ["meta_gradient"], [0]), plain)
    assert plain._started == []


def test_results_of_another_suite_or_config_are_refused(tmp_path: Path) -> None:
    run_sweep(corridor_plan(tmp_path, ["match_only"], [0]), LocalBackend(1))
    smoke_version = get_suite("smoke").version
    with pytest.raises(
        ResultsError,
        match=rf"holds results of suite 'smoke' v{smoke_version} .*this sweep is suite 'quick'",
    ):
        plan_sweep(get_suite("quick"), tmp_path, ["corridor"], ["match_only"], [0])
    changed = get_suite("smoke").with_overrides(matches=3)
    with pytest.raises(ResultsError, match="with overrides"):
        plan_sweep(changed, tmp_path, ["corridor"], ["match_only"], [0])
    config_path = tmp_path / "corridor/match_only/seed_0/config.json"
    config = json.loads(config_path.read_text())
    config["schedule"]["practice_before"]["amount"] = 2
    config_path.write_text(json.dumps(config))
    with pytest.raises(
        ResultsError, match=r"different config \(schedule.practice_before.amount: 2 -> 3\)"
    ):
        corridor_plan(tmp_path, ["match_only"], [0])
    # A setting the run's config.json predates (an option added since, at its default) does not
    # make it another run; one it records with another value does.
    config["schedule"]["practice_before"]["amount"] = 3
    learner_options = config["learner_options"]
    name = sorted(learner_options)[0]
    del learner_options[name]
    config_path.write_text(json.dumps(config))
    complete = config_path.with_name("complete.json")  # as if it had been recorded so
    marker = json.loads(complete.read_text())
    marker["config_sha256"] = hashlib.sha256(config_path.read_bytes()).hexdigest()
    complete.write_text(json.dumps(marker))
    plan = corridor_plan(tmp_path, ["match_only"], [0])
    assert plan.complete == ("corridor/match_only/seed_0",) and not plan.jobs
    learner_options[name] = "another value"
    config_path.write_text(json.dumps(config))
    with pytest.raises(ResultsError, match=rf"learner_options.{name}: 'another value' -> "):
        corridor_plan(tmp_path, ["match_only"], [0])


def test_damaged_metrics_are_refused_and_kept(tmp_path: Path) -> None:
    run_sweep(corridor_plan(tmp_path, ["match_only"], [0]), LocalBackend(1))
    path = tmp_path / "corridor/match_only/seed_0" / METRICS_FILE
    damaged = path.read_bytes()[:-40]
    path.write_bytes(damaged)
    with pytest.raises(ResultsError, match=r"metrics\.parquet is damaged"):
        corridor_plan(tmp_path, ["match_only"], [0])
    with pytest.raises(ResultsError, match=r"metrics\.parquet is damaged"):
        load_results(tmp_path)
    assert path.read_bytes() == damaged


def test_a_directory_without_a_suite_record_is_refused(tmp_path: Path) -> None:
    (tmp_path / "corridor/match_only/seed_0").mkdir(parents=True)
    (tmp_path / "corridor/match_only/seed_0/config.json").write_text("{}")
    with pytest.raises(ResultsError, match=r"holds runs without a suite\.json"):
        corridor_plan(tmp_path, ["match_only"], [0])
    (tmp_path / "file").write_text("")
    with pytest.raises(ResultsError, match="is a file, not a results directory"):
        corridor_plan(tmp_path / "file", ["match_only"], [0])


def test_backend_settings_are_checked() -> None:
    with pytest.raises(BackendError, match="--workers=0 is not allowed"):
        LocalBackend(0)
    with pytest.raises(BackendError, match="unknown backend 'slurm'; known backends: local, ray"):
        make_backend("slurm", None, None)
    with pytest.raises(BackendError, match="--address is for --backend ray"):
        make_backend("local", 2, "auto")
    with pytest.raises(BackendError, match="must be auto or HOST:PORT"):
        RayBackend("nowhere")
    with pytest.raises(
        BackendError, match=re.escape("cannot reach a Ray cluster at --address '127.0.0.1:9'")
    ):
        RayBackend("127.0.0.1:9")
    assert make_backend("local", None, None).workers >= 1
    assert make_backend("local", 3, None).workers == 3


class UnreachableBackend(LocalBackend):
    """A backend whose cluster answers the port but refuses to be joined, like a wrong address."""

    def prepare(self) -> None:
        raise BackendError("cannot join the Ray cluster at '10.0.0.5:6379': refused")


def test_a_backend_that_cannot_connect_writes_nothing(tmp_path: Path) -> None:
    out = tmp_path / "out"
    refused = re.escape("cannot join the Ray cluster at '10.0.0.5:6379'")
    with pytest.raises(BackendError, match=refused):
        run_sweep(corridor_plan(out, ["match_only"], [0]), UnreachableBackend(1))
    assert not out.exists()


def test_torch_threads_per_worker_come_from_the_environment(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv("PRACTICE_BENCH_TORCH_THREADS", "2")
    assert LocalBackend(1).threads == 2
    assert "2 torch threads" in LocalBackend(1).describe()
    monkeypatch.setenv("PRACTICE_BENCH_TORCH_THREADS", "zero")
    with pytest.raises(BackendError, match="PRACTICE_BENCH_TORCH_THREADS='zero'"):
        LocalBackend(1)


def test_runs_made_by_other_code_are_kept_and_named(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from practice_bench.cli import app

    run_sweep(corridor_plan(tmp_path, ["match_only"], [0]), LocalBackend(1))
    path = tmp_path / "corridor/match_only/seed_0/config.json"
    config = json.loads(path.read_text())
    assert config["versions"]["source_digest"] == source_digest()
    config["versions"]["source_digest"] = "0123456789abcdef"
    path.write_text(json.dumps(config))
    marker_path = path.parent / COMPLETE_FILE  # as if made so: the marker hashes that config
    marker = json.loads(marker_path.read_text())
    marker["config_sha256"] = hashlib.sha256(path.read_bytes()).hexdigest()
    marker_path.write_text(json.dumps(marker))
    plan = corridor_plan(tmp_path, ["match_only"], [0])
    assert plan.jobs == () and plan.drifted == (
        ("corridor/match_only/seed_0", f"source_digest: '0123456789abcdef' -> '{source_digest()}'"),
    )
    args = ["run", "--suite", "smoke", "--games", "corridor", "--methods", "match_only"]
    result = CliRunner().invoke(app, [*args, "--seeds", "0", "--out", str(tmp_path)])
    assert result.exit_code == 0
    assert "note: 1 complete runs were made with other code or libraries" in " ".join(
        result.output.split()
    )


def test_a_bad_env_argument_is_refused_when_the_sweep_is_planned(tmp_path: Path) -> None:
    data = json.loads(get_suite("smoke").to_json())
    data["games"]["corridor"]["schedule"]["match_env"]["kwargs"]["max_length"] = 3
    suite = Suite.from_dict(data)  # builds no env
    with pytest.raises(ValueError, match="corridor_v1: max_length=3 is not allowed"):
        plan_sweep(suite, tmp_path / "out", ["corridor"])
    assert not (tmp_path / "out").exists()


def test_a_sweep_in_a_log_shows_each_tenth_of_a_run(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Left under nohup a sweep has no bars to redraw: a line at each tenth of a run's matches
    says how far it is, at most one a minute (reports come as often as the backend sends them,
    not at the tenths), so that runs of seconds print none."""
    from types import SimpleNamespace

    from practice_bench.cli.display import SweepDisplay

    clock = iter(range(0, 10_000, 30))  # each report comes 30 s after the one before
    monkeypatch.setattr("time.monotonic", lambda: float(next(clock)))
    display = SweepDisplay(SimpleNamespace(total=2, jobs=(1, 2), complete=()))
    for done in (0, 40, 110, 120, 210, 350, 360, 1_000):
        display.on_progress("pong/match_only/seed_0", done, 1_000)
    for done in (0, 5, 10, 45):
        display.on_progress("pong/zero_reward/seed_0", done, 50)
    lines = [line.strip() for line in capsys.readouterr().out.splitlines()]
    assert lines == [
        "pong/match_only/seed_0: 110/1,000 matches after 1.0 min",  # not the 40 (the first tenth)
        "pong/match_only/seed_0: 210/1,000 matches after 2.0 min",  # 120: the same tenth
        "pong/match_only/seed_0: 360/1,000 matches after 3.0 min",  # 350: too soon after 210's
        "pong/zero_reward/seed_0: 10/50 matches after 1.0 min",  # 5: a tenth, but after 30 s
    ]
