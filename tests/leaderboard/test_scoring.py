"""Scoring submissions: re-run in the sandbox, stored with their provenance, verifiable; hostile
and malformed submissions end in one line and change nothing else."""

from __future__ import annotations

import hashlib
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from practice_bench.backends.sandbox import find_sandbox
from practice_bench.leaderboard.entry import EntryError, read_entry
from practice_bench.leaderboard.scoring import CHECKS, score
from practice_bench.leaderboard.submission import (
    LEADERBOARDS,
    SubmissionError,
    load_submission,
)
from practice_bench.leaderboard.verify import verify
from practice_bench.suites import get_suite

# End to end (fresh processes, sandboxes, kernels, installs): `make test-integration`; CI runs it.
pytestmark = pytest.mark.integration

SANDBOX, SANDBOX_NOTE = find_sandbox()
needs_sandbox = pytest.mark.skipif(SANDBOX is None, reason=SANDBOX_NOTE)
TOML = """name = "{name}"
method = "{method}"
authors = ["a tester"]
contact = "tests@example.org"
license = "MIT"
description = "A submission the tests write to see what the harness does with it."
link = "https://example.org/{name}"
division = "{division}"
tuning_seeds = [100]
{extra}
"""
HEADER = "import torch\nfrom practice_bench.agents.methods import PracticeMethod, register_method\n"


def write_submission(
    root: Path, name: str, body: str | None, method: str | None = None, **toml: str
) -> Path:
    folder = root / "submissions" / name
    folder.mkdir(parents=True)
    fields = {"name": name, "method": method or name, "division": "general", "extra": ""}
    (folder / "submission.toml").write_text(TOML.format(**{**fields, **toml}))
    (folder / "README.md").write_text(f"# {name}\n\nWritten by the tests.\n")
    if body is not None:
        (folder / "method.py").write_text(body)
    return folder


@pytest.fixture(scope="module")
def tiny_suite(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The smoke suite's corridor alone, 3 matches, scoring seed 0: one run per entry."""
    data = json.loads(get_suite("smoke").to_json())
    data["name"], data["version"] = "tiny", 1
    data["games"] = {"corridor": data["games"]["corridor"]}
    data["games"]["corridor"]["schedule"]["matches"] = 3
    data["seeds"] = [0]
    path = tmp_path_factory.mktemp("suite") / "tiny.json"
    path.write_text(json.dumps(data))
    return path


@pytest.fixture
def root(tmp_path: Path) -> Path:
    """A leaderboards folder of the tests' own, with the schema and match_only scored."""
    (tmp_path / "submissions").mkdir()
    shutil.copy(LEADERBOARDS / "submission.schema.json", tmp_path)
    shutil.copytree(
        LEADERBOARDS / "submissions" / "match_only", tmp_path / "submissions/match_only"
    )
    return tmp_path


def copy_visit_counts(root: Path) -> None:
    shutil.copytree(
        LEADERBOARDS / "submissions" / "visit_counts", root / "submissions" / "visit_counts"
    )


def scored(root: Path, suite: Path, name: str, **kwargs: object) -> dict:
    score(root / "submissions" / name, str(suite), 1, root=root, say=lambda _: None, **kwargs)  # type: ignore[arg-type]
    record, _ = read_entry(root / "tiny-v1" / "entries" / name)
    return record


@needs_sandbox
def test_an_entry_is_stored_with_its_provenance_and_verifies(root: Path, tiny_suite: Path) -> None:
    shutil.copytree(
        LEADERBOARDS / "submissions" / "visit_counts", root / "submissions/visit_counts"
    )
    scored(root, tiny_suite, "match_only")
    record = scored(root, tiny_suite, "visit_counts")
    assert record["sandboxed"] and record["checks"] == CHECKS
    assert (
        record["submission"]["files"]["method.py"]
        == hashlib.sha256((root / "submissions/visit_counts/method.py").read_bytes()).hexdigest()
    )
    assert record["method_source"]["origin"] == "file"
    assert record["options"]["corridor"] == {"scale": 1.0}
    assert record["suite"]["name"] == "tiny" and record["env_ids"]["corridor"]["match_env"]
    assert {"cpu_model", "cores", "torch", "torch_threads"} <= set(record["machine"])
    (run,) = record["runs"]
    assert run["outcome"] == "complete" and run["peak_rss_mb"] > 50
    assert run["timeout_s"] >= 120  # 30 x match_only's time, at least the floor
    entry = root / "tiny-v1" / "entries" / "visit_counts"
    (checked,) = verify([entry], reruns=1, say=lambda _: None)
    assert any("bit for bit" in line for line in checked.checks)


@needs_sandbox
def test_verify_names_each_kind_of_change(root: Path, tiny_suite: Path) -> None:
    shutil.copytree(
        LEADERBOARDS / "submissions" / "visit_counts", root / "submissions/visit_counts"
    )
    scored(root, tiny_suite, "match_only")
    scored(root, tiny_suite, "visit_counts")
    entry = root / "tiny-v1" / "entries" / "visit_counts"
    pristine = {p.name: p.read_bytes() for p in entry.iterdir()}
    method = root / "submissions/visit_counts/method.py"
    original = method.read_bytes()

    def restore() -> None:
        for name, data in pristine.items():
            (entry / name).write_bytes(data)
        method.write_bytes(original)

    metrics = pd.read_parquet(entry / "metrics.parquet")
    metrics.loc[1, "match_return"] += 1
    metrics.to_parquet(entry / "metrics.parquet", index=False)
    with pytest.raises(EntryError, match=r"metrics\.parquet differs from its manifest"):
        verify([entry], say=lambda _: None)
    restore()
    text = json.loads((entry / "entry.json").read_text())
    text["options"]["corridor"]["scale"] = 2.0
    (entry / "entry.json").write_text(json.dumps(text))
    with pytest.raises(EntryError, match=r"entry\.json differs from its manifest"):
        verify([entry], say=lambda _: None)
    restore()
    changed = original.replace(b"self.options.scale / np.sqrt", b"2 * self.options.scale / np.sqrt")
    assert changed != original
    method.write_bytes(changed)
    with pytest.raises(EntryError, match=r"method\.py is not the file scored"):
        verify([entry], say=lambda _: None)
    restore()
    verify([entry], say=lambda _: None)  # restored: it checks out again
    # A consistent forgery (metrics and manifest rewritten together) is caught by re-running.
    metrics = pd.read_parquet(entry / "metrics.parquet")
    metrics.loc[2, "practice_reward_mean"] += 1e-9
    metrics.to_parquet(entry / "metrics.parquet", index=False)
    manifest = json.loads((entry / "MANIFEST.json").read_text())
    manifest["files"]["metrics.parquet"] = hashlib.sha256(
        (entry / "metrics.parquet").read_bytes()
    ).hexdigest()
    (entry / "MANIFEST.json").write_text(json.dumps(manifest))
    verify([entry], say=lambda _: None)  # the files agree, and the replay checks no rewards
    with pytest.raises(
        EntryError, match="re-run of corridor seed 0 differs: match 2: practice_reward_mean"
    ):
        verify([entry], reruns=1, say=lambda _: None)
    # A forged return, consistently so, is caught by the replay, without re-running.
    metrics.loc[1, "match_return"] += 1
    metrics.to_parquet(entry / "metrics.parquet", index=False)
    manifest["files"]["metrics.parquet"] = hashlib.sha256(
        (entry / "metrics.parquet").read_bytes()
    ).hexdigest()
    (entry / "MANIFEST.json").write_text(json.dumps(manifest))
    verify([entry], say=lambda _: None)  # the claims alone do not see it
    with pytest.raises(
        EntryError, match="corridor seed 0 is tampered: match 1's match return differs on replay"
    ):
        verify([entry], say=lambda _: None, replay=True)
    # A run missing from the entry.
    restore()
    text = json.loads((entry / "entry.json").read_text())
    text["runs"] = []
    (entry / "entry.json").write_text(json.dumps(text))
    manifest = json.loads((entry / "MANIFEST.json").read_text())
    manifest["files"]["entry.json"] = hashlib.sha256(
        (entry / "entry.json").read_bytes()
    ).hexdigest()
    (entry / "MANIFEST.json").write_text(json.dumps(manifest))
    with pytest.raises(
        EntryError, match=r"its runs \[\] are not the suite's \[\('corridor', 0\)\]"
    ):
        verify([entry], say=lambda _: None)


@pytest.mark.parametrize(
    ("body", "toml", "message"),
    [
        ("def broken(:\n", {}, "syntax error at line 1"),
        ("import sklearn\n", {}, "import of 'sklearn' is not allowed"),
        (
            f"{HEADER}\n\n@register_method\nclass A(PracticeMethod):\n    name = 'x_test'\n",
            {"method": "meta_gradient"},
            "is a built-in method's name",
        ),
        ("X = 1\n", {"extra": "colour = 'red'"}, "Additional properties are not allowed ('colour'"),
        ("X = 1\n", {"division": "closed"}, "'closed' is not one of ['general', 'open']"),
        (
            "X = 1\n",
            {"extra": "[options.pong]\nscale = 2"},
            "options for single games (['pong']) are for the open division",
        ),
    ],
)
def test_malformed_submissions_are_one_line_errors(
    root: Path, body: str, toml: dict, message: str
) -> None:
    folder = write_submission(root, "broken_one", body, **toml)
    with pytest.raises(
        SubmissionError,
        match=message.replace("(", r"\(")
        .replace(")", r"\)")
        .replace("[", r"\[")
        .replace("]", r"\]"),
    ):
        load_submission(folder)


def test_a_folder_without_submission_toml_is_refused(root: Path) -> None:
    folder = root / "submissions" / "nothing"
    folder.mkdir()
    with pytest.raises(SubmissionError, match=r"has no submission\.toml"):
        load_submission(folder)


@pytest.mark.parametrize("key", ["name", "method", "division", "license", "tuning_seeds"])
def test_a_submission_missing_a_required_key_is_refused(root: Path, key: str) -> None:
    folder = write_submission(root, "missing_one", "X = 1\n")
    toml = folder / "submission.toml"
    kept = [line for line in toml.read_text().splitlines() if not line.startswith(f"{key} =")]
    toml.write_text("\n".join(kept) + "\n")
    with pytest.raises(SubmissionError, match=f"'{key}' is a required property") as raised:
        load_submission(folder)
    assert "\n" not in str(raised.value)


@needs_sandbox
def test_a_method_class_named_like_a_built_in_is_refused(root: Path, tiny_suite: Path) -> None:
    body = (
        f"{HEADER}\n\n@register_method\nclass Sneaky(PracticeMethod):\n    name = 'meta_gradient'\n"
    )
    folder = write_submission(root, "sneaky_test", body)
    with pytest.raises(SubmissionError, match="already registered as 'meta_gradient'"):
        score(folder, str(tiny_suite), 1, root=root, say=lambda _: None)
    assert not (root / "tiny-v1" / "entries" / "sneaky_test").exists()


@needs_sandbox
@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("X = 1\n", "defines no practice method"),
        (
            f"{HEADER}\n\n@register_method\nclass A(PracticeMethod):\n    name = 'two_test'\n\n\n"
            "@register_method\nclass B(PracticeMethod):\n    name = 'two_test_b'\n",
            "defines 2 practice methods",
        ),
    ],
)
def test_method_files_that_define_no_or_two_methods(
    root: Path, tiny_suite: Path, body: str, message: str
) -> None:
    folder = write_submission(root, "two_test", body)
    with pytest.raises(SubmissionError, match=message):
        score(folder, str(tiny_suite), 1, root=root, say=lambda _: None)
    assert not (root / "tiny-v1" / "entries" / "two_test").exists()


def test_the_scoring_command_refuses_tuning_on_scoring_seeds(root: Path, tiny_suite: Path) -> None:
    write_submission(root, "cheats_test", None, method="match_only", extra="").joinpath(
        "submission.toml"
    ).write_text(
        TOML.format(name="cheats_test", method="match_only", division="general", extra="").replace(
            "tuning_seeds = [100]", "tuning_seeds = [0, 100]"
        )
    )
    command = [
        sys.executable,
        "-c",
        "from practice_bench.cli import main; main()",
        "leaderboard",
        "score",
    ]
    done = subprocess.run(
        [
            *command,
            str(root / "submissions/cheats_test"),
            "--suite",
            str(tiny_suite),
            "--root",
            str(root),
        ],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2
    assert "tuning_seeds [0] are scoring seeds" in " ".join(done.stdout.split())


@needs_sandbox
def test_on_another_machine_verify_compares_within_a_stated_tolerance(
    root: Path, tiny_suite: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from practice_bench.leaderboard import verify as verifying

    scored(root, tiny_suite, "match_only")
    entry = root / "tiny-v1" / "entries" / "match_only"
    here = verifying.machine()
    monkeypatch.setattr(verifying, "machine", lambda: {**here, "cpu_model": "another CPU"})
    said: list[str] = []
    (checked,) = verify([entry], reruns=1, say=said.append)
    assert any("bit-identity is not promised" in line for line in said), said
    assert any(f"identical within {verifying.RELATIVE_TOLERANCE:g}" in c for c in checked.checks)
    # A run that parts ways there is said to be the machine's doing, naming both machines.
    monkeypatch.setattr(verifying, "first_difference", lambda *_: "match 3: match_return is -1.0")
    with pytest.raises(
        EntryError, match=r"match 3: match_return is -1\.0 — on another CPU"
    ) as error:
        verify([entry], reruns=1, say=said.append)
    assert "not evidence of tampering" in str(error.value)
    assert here["cpu_model"] in str(error.value)


def test_the_tolerance_lets_rounding_through_and_stops_a_real_difference() -> None:
    from practice_bench.leaderboard.verify import COMPARED, RELATIVE_TOLERANCE, first_difference

    stored = pd.DataFrame({column: [0.0, 1.0, 2.0] for column in COMPARED})
    rounded = stored.copy()
    rounded["practice_reward_std"] = stored["practice_reward_std"] * (1 + RELATIVE_TOLERANCE / 10)
    assert first_difference(stored, rounded, RELATIVE_TOLERANCE) is None
    assert first_difference(stored, rounded) is not None  # bit for bit, it differs
    # What decides the trajectory must be identical on any machine.
    moved = stored.copy()
    moved["match_return"] = stored["match_return"] * (1 + RELATIVE_TOLERANCE / 10)
    assert first_difference(stored, moved, RELATIVE_TOLERANCE) == (
        f"match 1: match_return is {1 + RELATIVE_TOLERANCE / 10!r}, the entry has 1.0"
    )


def test_scoring_refuses_more_than_one_torch_thread(
    root: Path, tiny_suite: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("PRACTICE_BENCH_TORCH_THREADS", "2")
    with pytest.raises(SubmissionError, match="PRACTICE_BENCH_TORCH_THREADS=2: scoring runs"):
        score(root / "submissions" / "match_only", str(tiny_suite), 1, root=root)
    assert not (root / "tiny-v1").exists()


@needs_sandbox
def test_scoring_from_python_without_a_worker_count_runs_on_one(
    root: Path, tiny_suite: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The cost estimate takes a worker count; None made it raise on every measured suite.
    from practice_bench.leaderboard import scoring

    asked: list[object] = []

    def estimate(suite: object, jobs: object, workers: object) -> None:
        asked.append(workers)
        return None

    monkeypatch.setattr(scoring, "estimate", estimate)
    score(root / "submissions" / "match_only", str(tiny_suite), root=root, say=lambda _: None)
    record, _ = read_entry(root / "tiny-v1" / "entries" / "match_only")
    assert asked == [1]
    assert [run["outcome"] for run in record["runs"]] == ["complete"]
