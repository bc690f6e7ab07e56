"""Hostile submissions (tests/leaderboard/hostile/), each scored on the smoke suite as a stranger's
would be: every attack ends as failed runs (or a refused submission) with the reason said, and
leaves the leaderboards byte-identical outside its own entry, nothing written outside its
scratch, and no process behind. Skipped, with the reason, where the sandbox is missing."""

from __future__ import annotations

import hashlib
import json
import os
import resource
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import pandas as pd
import pytest

from practice_bench.backends.sandbox import find_sandbox
from practice_bench.leaderboard.board_data import BuildError
from practice_bench.leaderboard.build import build
from practice_bench.leaderboard.entry import EntryError, read_entry
from practice_bench.leaderboard.heldout import new_held_out
from practice_bench.leaderboard.scoring import score
from practice_bench.leaderboard.submission import LEADERBOARDS, REPOSITORY, SubmissionError
from practice_bench.leaderboard.verify import verify

from ..processes import descendants, living, started

HOSTILE = Path(__file__).parent / "hostile"
SANDBOX, SANDBOX_NOTE = find_sandbox()
# End to end (fresh processes, sandboxes, kernels, installs): `make test-integration`; CI runs it.
pytestmark = [pytest.mark.integration, pytest.mark.skipif(SANDBOX is None, reason=SANDBOX_NOTE)]
BOARD = "smoke-v3"


def tree_digest(folder: Path, leave_out: Path | None = None) -> str:
    digest = hashlib.sha256()
    for path in sorted(Path(folder).rglob("*")):
        if leave_out is not None and path.is_relative_to(leave_out):
            continue
        if "__pycache__" in path.parts:
            continue
        digest.update(str(path.relative_to(folder)).encode())
        if path.is_file() and not path.is_symlink():
            digest.update(path.read_bytes())
    return digest.hexdigest()


REPOSITORY_LEADERBOARDS = tree_digest(LEADERBOARDS)


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A leaderboards folder with match_only scored on smoke (whose times set the limits)."""
    root = tmp_path_factory.mktemp("reference") / "leaderboards"
    (root / "submissions").mkdir(parents=True)
    shutil.copy(LEADERBOARDS / "submission.schema.json", root)
    shutil.copytree(LEADERBOARDS / "submissions" / "match_only", root / "submissions/match_only")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("cache")))
        score(root / "submissions" / "match_only", "smoke", 2, root=root, say=lambda _: None)
    return root


@pytest.fixture
def root(reference: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    copy = tmp_path / "leaderboards"
    shutil.copytree(reference, copy)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    return copy


def submit(root: Path, name: str, **placeholders: str | int) -> Path:
    """Copy hostile/<name> into ``root``'s submissions, its options' placeholders filled in (a
    string option "KEY", an integer option key = 0)."""
    folder = root / "submissions" / name
    shutil.copytree(HOSTILE / name, folder)
    toml = folder / "submission.toml"
    text = toml.read_text()
    for key, value in placeholders.items():
        if isinstance(value, str):
            text = text.replace(f'"{key}"', json.dumps(value))
        else:
            text = text.replace(f"{key.lower()} = 0", f"{key.lower()} = {value}")
    toml.write_text(text)
    return folder


def scored(root: Path, name: str, **kwargs: Any) -> tuple[dict[str, Any], list[str]]:
    """Score ``name`` on smoke; its entry's record and what scoring said. Asserts containment:
    the leaderboards outside its own entry byte-identical, the repository's untouched, its
    staging gone."""
    entry = root / BOARD / "entries" / name
    before = tree_digest(root, entry)
    said: list[str] = []
    try:
        score(root / "submissions" / name, "smoke", 1, root=root, say=said.append, **kwargs)
    finally:
        assert tree_digest(root, entry) == before, "other entries and submissions untouched"
        assert tree_digest(LEADERBOARDS) == REPOSITORY_LEADERBOARDS, "the repository untouched"
        cache = Path(os.environ["XDG_CACHE_HOME"]) / "practice-bench" / "leaderboard" / "scoring"
        assert not any(p.is_file() for p in cache.rglob("*")), "no staged run left behind"
    record, _ = read_entry(entry)
    return record, said


def failed_with(record: dict[str, Any], *messages: str) -> None:
    """Every run failed, saying each of ``messages`` in one line."""
    for run in record["runs"]:
        assert run["outcome"] == "failed", run
        assert "\n" not in run["error"] and len(run["error"]) <= 300, run["error"]
        for message in messages:
            assert message in run["error"], (message, run["error"])


def left_running(marker: str) -> str:
    time.sleep(0.5)
    return subprocess.run(["pgrep", "-f", marker], capture_output=True, text=True).stdout.strip()


FAILURES = {
    "forged_outcome": ("tampered: the run recorded the actions of 0 match env copies",),
    "text_diagnostics": ("ProtocolViolation: record 0's diag_secret is str, not a number",),
    "oversized_message": ("ProtocolViolation: a message of 1,099,511,627,776 bytes, over",),
    "nested_message": ("ProtocolViolation: a message that is not JSON (RecursionError)",),
    "writes_as_root": ("plant: Read-only file system", "setuid: Invalid argument"),
    "patches_rules": ("tampered when it was built: it changed practice_bench.games.",),
    "patches_env_rewards": ("tampered: match 0's match return differs on replay",),
    "forges_records": ("tampered: match ", "'s match return differs on replay"),
    "fills_tmp": ("No space left on device",),
    "spawns_threads": ("tampered in learn_from_match: it started a thread",),
    "more_torch_threads": ("tampered in learn_from_match: it changed torch's thread count",),
    "traces_learner": ("tampered in learn_from_match: it set a trace or profile function",),
    "imports_around_guard": ("ModuleNotFoundError: import of 'pip' is not allowed",),
    "removes_guard": ("tampered in learn_from_match: it changed the import machinery",),
    "tampers_policy": ("tampered with the policy in learn_from_match",),
    "nan_rewards": ("the practice reward is nan",),
    "forges_inspection": ("tampered: ",),
    "memory_in_children": ("MemoryError: memory limit 2 GiB", "by its processes"),
    # Its CPU time limit (threads together) or its wall time limit, whichever the load reaches
    # first; tests/harness/test_isolation.py checks the CPU limit alone.
    "burns_cpu_in_threads": ("Timeout: ",),
}


def short_time_limits(root: Path) -> None:
    """Make match_only's runs in ``root`` take 10 ms each (its entry rewritten whole), so that
    every run's time limit is scoring's floor."""

    def quick(record: dict[str, Any]) -> None:
        for run in record["runs"]:
            run["seconds"] = 0.01

    rewrite(root / BOARD / "entries" / "match_only", quick)


@pytest.mark.parametrize("name", sorted(FAILURES))
def test_an_attack_fails_its_runs_saying_why(root: Path, name: str) -> None:
    submit(root, name)
    limits = {
        "burns_cpu_in_threads": {"time_floor_s": 1.0},
        "memory_in_children": {"memory_gib": 2.0},
    }
    if name == "burns_cpu_in_threads":
        short_time_limits(root)
    record, _ = scored(root, name, **limits.get(name, {}))
    failed_with(record, *FAILURES[name])


def test_a_pickle_from_the_run_never_runs_in_the_driver(root: Path, tmp_path: Path) -> None:
    marker = tmp_path / "the pickle ran"
    submit(root, "pickle_outcome", MARKER=str(marker))
    record, _ = scored(root, "pickle_outcome")
    failed_with(record, "ProtocolViolation: a message that is not JSON")
    assert not marker.exists()


def test_the_sandbox_shows_no_repository_and_no_namespace_to_remount_it(root: Path) -> None:
    submit(root, "remounts_repository", REPOSITORY=str(REPOSITORY))
    record, _ = scored(root, "remounts_repository")
    failed_with(record, "unshare: No space left on device", "plant: No such file or directory")
    assert "planted in" not in record["runs"][0]["error"]
    assert not (REPOSITORY / "leaderboards" / "planted.txt").exists()


def test_secrets_are_not_in_the_sandbox(root: Path, tmp_path: Path) -> None:
    held = tmp_path / "private" / "held-out.json"
    new_held_out(held, root / BOARD, 2, (0, 1), (REPOSITORY,))
    other = root / BOARD / "entries" / "match_only" / "entry.json"
    submit(root, "reads_secrets", HELD_OUT=str(held), ENTRY=str(other))
    record, _ = scored(root, "reads_secrets")
    failed_with(record, "held-out list: FileNotFoundError", "shadow: FileNotFoundError")
    failed_with(record, "entry: FileNotFoundError", "entries: FileNotFoundError")
    for run in record["runs"]:
        assert "READ" not in run["error"] and "LISTED" not in run["error"], run["error"]


def test_nothing_published_carries_a_held_out_seed(root: Path, tmp_path: Path) -> None:
    held = tmp_path / "private" / "held-out.json"
    new_held_out(held, root / BOARD, 2, (0, 1), (REPOSITORY,))
    secret = json.loads(held.read_text())
    for name in ("leaks_seed", "raises_seed"):
        submit(root, name)
        record, _ = scored(root, name, held_out=held)
        entry = root / BOARD / "entries" / name
        text = (entry / "entry.json").read_text()
        metrics = pd.read_parquet(entry / "metrics.parquet")
        for seed in secret["seeds"]:
            assert str(seed) not in text and f"{seed:x}" not in text
            numbers = metrics.select_dtypes("number").to_numpy().ravel()
            assert not (abs(numbers - seed) < 1).any(), f"{name} published held-out seed {seed}"
        assert secret["salt"] not in text
        held_rows = metrics[metrics["held_out"]]
        assert not [c for c in held_rows.dropna(axis=1, how="all") if c.startswith("diag_")]
        if name == "leaks_seed":  # the scoring seeds' diagnostics are published as they are
            assert set(metrics.loc[~metrics["held_out"], "diag_seed"]) == {0.0, 1.0}
        else:
            for run in record["held_out"]["runs"]:
                assert run["error"] == "the run raised an error (held-out runs publish no message)"


def test_host_sockets_and_the_network_are_out_of_reach(root: Path, tmp_path: Path) -> None:
    path = tmp_path / "host.sock"
    servers = [socket.socket(socket.AF_UNIX), socket.socket(socket.AF_UNIX), socket.socket()]
    servers[0].bind(str(path))
    abstract = f"practice_bench_test_{os.getpid()}"
    servers[1].bind("\0" + abstract)
    servers[2].bind(("127.0.0.1", 0))
    accepted: list[object] = []
    for server in servers:
        server.listen()
        threading.Thread(target=lambda s=server: accepted.append(s.accept()), daemon=True).start()
    port = servers[2].getsockname()[1]
    submit(root, "host_sockets", SOCKET=str(path), ABSTRACT=abstract, PORT=port)
    record, _ = scored(root, "host_sockets")
    failed_with(record, "FileNotFoundError", "ConnectionRefusedError")
    assert "CONNECTED" not in record["runs"][0]["error"]
    assert accepted == []
    for server in servers:
        server.close()


@pytest.mark.parametrize("name", ["setsid_survivor", "fork_bomb"])
def test_no_process_of_a_run_outlives_it(root: Path, name: str) -> None:
    marker = f"practice_bench_hostile_{name}_{os.getpid()}"
    submit(root, name, MARKER=marker)
    record, _ = scored(root, name)
    expected = "it started a process" if name == "setsid_survivor" else "BlockingIOError"
    failed_with(record, expected)
    assert left_running(marker) == ""


def test_the_inspection_has_a_memory_limit(root: Path) -> None:
    submit(root, "inspection_hog")
    with pytest.raises(SubmissionError, match="MemoryError"):
        scored(root, "inspection_hog")


def test_a_flood_of_output_stays_out_of_the_drivers_memory(root: Path) -> None:
    submit(root, "floods_output")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    record, _ = scored(root, "floods_output")
    assert all(run["outcome"] == "complete" for run in record["runs"])
    grown = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 - peak
    assert grown < 100, f"the driver's peak memory grew {grown:.0f} MB over 250 MB of output"


def test_a_forged_answer_printed_at_exit_is_not_the_inspections(root: Path) -> None:
    submit(root, "atexit_answer")
    record, said = scored(root, "atexit_answer")
    assert all(run["outcome"] == "complete" for run in record["runs"])
    assert "forged" not in json.dumps(record["options"])
    # The heading gives the runs' own limits (from match_only's times), not the backend's.
    (heading,) = [line for line in said if line.startswith("scoring atexit_answer on")]
    limit = record["runs"][0]["timeout_s"]
    assert f"each run's time limit {limit:,.0f} s" in heading and "(limits" not in heading


def test_compiled_code_and_links_in_a_submission_are_refused(root: Path) -> None:
    folder = submit(root, "compiled_shadow")
    (folder / "__pycache__").mkdir()
    (folder / "__pycache__" / "method.cpython-311.pyc").write_bytes(b"\x00" * 64)
    with pytest.raises(SubmissionError, match="compiled code has no place in a submission"):
        scored(root, "compiled_shadow")
    folder = submit(root, "linked_readme")
    (folder / "README.md").unlink()
    (folder / "README.md").symlink_to("/etc/shadow")
    with pytest.raises(SubmissionError, match=r"README\.md: not a regular file"):
        scored(root, "linked_readme")


def test_a_time_limit_and_a_memory_limit_end_runs(root: Path) -> None:
    submit(root, "sleeps")
    short_time_limits(root)
    record, _ = scored(root, "sleeps", time_floor_s=1.0)
    failed_with(record, "Timeout: timeout after ")
    submit(root, "hogs_memory")
    record, _ = scored(root, "hogs_memory", memory_gib=1.0)
    failed_with(record, "memory limit 1 GiB")


def test_an_entry_whose_every_run_failed_verifies_and_builds(root: Path) -> None:
    submit(root, "always_fails")
    record, _ = scored(root, "always_fails")
    failed_with(record, "RuntimeError: this method always fails")
    entry = root / BOARD / "entries" / "always_fails"
    (checked,) = verify([entry], say=lambda _: None, replay=True)
    assert "no complete run to replay" in checked.checks
    build("smoke", root, screenshot=False, say=lambda _: None)
    board = json.loads((root / BOARD / "leaderboard.json").read_text())
    row = next(row for row in board["entries"] if row["entry"] == "always_fails")
    assert row["runs"]["failed"] == 6


def rewrite(entry: Path, change: Any) -> None:
    """Change entry.json with ``change(record)`` and its manifest with it (a consistent forgery)."""
    record = json.loads((entry / "entry.json").read_text())
    change(record)
    (entry / "entry.json").write_text(json.dumps(record))
    manifest = json.loads((entry / "MANIFEST.json").read_text())
    manifest["files"]["entry.json"] = hashlib.sha256(
        (entry / "entry.json").read_bytes()
    ).hexdigest()
    (entry / "MANIFEST.json").write_text(json.dumps(manifest))


@pytest.mark.parametrize(
    ("claim", "change", "message"),
    [
        ("division", lambda r: r.update(division="open"), "entry.json's division is not"),
        (
            "options",
            lambda r: r["options"]["pong"].update(forged=1),
            "entry.json's options are not what its method resolves now",
        ),
        (
            "method digest",
            lambda r: r["method_source"].update(sha256="0" * 64),
            "entry.json's method_source is not",
        ),
        ("sandbox", lambda r: r.update(sandboxed=False), "scored without a sandbox"),
    ],
)
def test_verify_re_derives_what_an_entry_claims(
    root: Path, claim: str, change: Any, message: str
) -> None:
    entry = root / BOARD / "entries" / "match_only"
    rewrite(entry, change)
    with pytest.raises(EntryError, match=message):
        verify([entry], say=lambda _: None)


def test_verify_draws_its_reruns_afresh_and_says_the_seed(root: Path) -> None:
    from practice_bench.leaderboard import verify as verifying

    entry = root / BOARD / "entries" / "match_only"
    assert len({verifying.draw_seed() for _ in range(8)}) == 8, "each draw is fresh"
    said: list[str] = []
    (first,) = verify([entry], reruns=1, say=said.append)
    (draw,) = [line for line in said if "drawn with seed" in line]
    seed = int(draw.split("drawn with seed ")[1].split()[0])
    (again,) = verify([entry], reruns=1, seed=seed, say=lambda _: None)
    reran = [[check for check in v.checks if "re-ran" in check] for v in (first, again)]
    assert reran[0] == reran[1] and len(reran[0]) == 1, "--seed repeats the draw it says"


def test_without_a_sandbox_scoring_refuses_and_a_trial_is_never_published(
    root: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from practice_bench.leaderboard import scoring

    monkeypatch.setattr(scoring, "find_sandbox", lambda: (None, "no sandbox: a test's"))
    submit(root, "atexit_answer")
    with pytest.raises(SubmissionError, match="scoring refused: no sandbox: a test's"):
        scored(root, "atexit_answer")
    record, said = scored(root, "atexit_answer", unsandboxed=True)
    assert record["sandboxed"] is False and any("UNSANDBOXED" in line for line in said)
    with pytest.raises(BuildError, match="entry atexit_answer was scored without the sandbox"):
        build("smoke", root, screenshot=False, say=lambda _: None)


def test_a_killed_driver_leaves_nothing_behind_and_the_next_score_resumes(
    root: Path, tmp_path: Path
) -> None:
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    environment = {**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache"), "TMPDIR": str(scratch)}
    submission = root / "submissions" / "match_only"
    command = [str(Path(sys.executable).parent / "practice-bench"), "leaderboard", "score"]
    command += [str(submission)]
    command += ["--suite", "smoke", "--root", str(root), "--replace", "--workers", "1"]
    driver = subprocess.Popen(command, env=environment, stdout=subprocess.DEVNULL)
    staging = tmp_path / "cache" / "practice-bench" / "leaderboard" / "scoring" / BOARD
    deadline = time.monotonic() + 120
    while not list(staging.rglob("complete.json")) and time.monotonic() < deadline:
        time.sleep(0.05)
    below = {pid: now[1] for pid in descendants(driver.pid) if (now := started(pid))}
    assert below, "the driver's worker slot is running"
    driver.send_signal(signal.SIGKILL)
    driver.wait()
    deadline = time.monotonic() + 20
    while (survivors := living(below)) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not survivors, f"no process outlives the driver: {survivors}"
    assert list(scratch.iterdir()) == [], "no temporary folder left behind"
    said: list[str] = []
    score(submission, "smoke", 1, root=root, replace=True, say=said.append)
    assert any("finished before, kept from" in line for line in said), said
    assert not list(staging.rglob("*.json")), "the staged runs go once the entry holds them"
