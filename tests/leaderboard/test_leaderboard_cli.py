"""The published leaderboard's commands: build, held-out new and publish, score --held-out,
rescore; each option changes what happens, and bad input ends in one line and exit 2."""

from __future__ import annotations

import json
import shutil
import stat
from pathlib import Path

import pytest

from practice_bench.backends.sandbox import find_sandbox
from practice_bench.cli import main
from practice_bench.leaderboard.board_files import JSON_FILE, PAGE_FILE, SCREENSHOT_FILE
from practice_bench.leaderboard.browser import find_chromium
from practice_bench.leaderboard.entry import read_entry
from practice_bench.leaderboard.heldout import COMMITMENT_FILE, PUBLISHED_FILE
from practice_bench.leaderboard.submission import LEADERBOARDS, REPOSITORY
from practice_bench.suites import get_suite

from .boards import MADE, make_board, suite_file

CHROMIUM, CHROMIUM_NOTE = find_chromium()


def cli(capsys: pytest.CaptureFixture[str], *args: object) -> tuple[int, str]:
    """Run the console script; its exit status and what it printed."""
    with pytest.raises(SystemExit) as exited:
        main([str(arg) for arg in args])
    return int(exited.value.code or 0), capsys.readouterr().out


def flat(out: str) -> str:
    """Output with the console's wrapping undone (it wraps long lines at 160 columns)."""
    return " ".join(out.split())


def one_line_error(code: int, out: str, text: str) -> None:
    assert code == 2, out
    lines = out.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and text in lines[0], out


def test_build_with_and_without_a_screenshot(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    suite = suite_file(tmp_path)
    root = tmp_path / "leaderboards"
    board = make_board(root, suite, {"match_only": MADE["match_only"], "x": MADE["weak_test"]})
    code, out = cli(capsys, "leaderboard", "build", "--suite", suite, "--root", root)
    assert code == 0 and "built made-v1 from 2 verified entries" in out
    assert (board / JSON_FILE).is_file() and (board / PAGE_FILE).is_file()
    if CHROMIUM is None:
        assert f"no screenshot: {CHROMIUM_NOTE}" in out
        code, out = cli(
            capsys, "leaderboard", "build", "--suite", suite, "--root", root, "--screenshot"
        )
        one_line_error(code, out, "--screenshot needs Chromium")
        return
    assert (board / SCREENSHOT_FILE).is_file()  # the default takes one where Chromium is
    code, _ = cli(
        capsys, "leaderboard", "build", "--suite", suite, "--root", root, "--no-screenshot"
    )
    assert code == 0 and not (board / SCREENSHOT_FILE).exists()


def test_build_s_suite_and_root_choose_the_leaderboard(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    root = tmp_path / "leaderboards"
    first = make_board(root, suite_file(tmp_path, name="first"), {"one_test": MADE["weak_test"]})
    second_suite = suite_file(tmp_path, name="second")
    second = make_board(root, second_suite, {"two_test": MADE["weak_test"]})
    code, _ = cli(
        capsys, "leaderboard", "build", "--suite", second_suite, "--root", root, "--no-screenshot"
    )
    assert code == 0 and (second / JSON_FILE).is_file() and not (first / JSON_FILE).exists()
    code, out = cli(capsys, "leaderboard", "build", "--suite", "no-such-suite", "--root", root)
    one_line_error(code, out, "no-such-suite")
    code, out = cli(
        capsys, "leaderboard", "build", "--suite", second_suite, "--root", tmp_path / "x"
    )
    one_line_error(code, out, "has no entries")


def test_build_refuses_a_tampered_entry_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    suite = suite_file(tmp_path)
    root = tmp_path / "leaderboards"
    board = make_board(root, suite, {"match_only": MADE["match_only"]})
    entry = board / "entries" / "match_only" / "entry.json"
    entry.write_text(entry.read_text().replace('"complete"', '"failed"', 1))
    code, out = cli(capsys, "leaderboard", "build", "--suite", suite, "--root", root)
    one_line_error(
        code, out, "build refused, an entry fails verify's file checks: entry match_only"
    )
    assert not (board / JSON_FILE).exists()


def test_held_out_new_and_publish(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    suite = suite_file(tmp_path)
    root = tmp_path / "leaderboards"
    board = make_board(root, suite, {"match_only": MADE["match_only"]})
    secret = tmp_path / "secret" / "list.json"
    base = ["leaderboard", "held-out"]
    where = ["--suite", suite, "--root", root]
    code, out = cli(capsys, *base, "new", REPOSITORY / "list.json", *where)
    one_line_error(code, out, "keep the list outside the repository")
    code, out = cli(capsys, *base, "new", secret, "--seeds", "0", *where)
    one_line_error(code, out, "--seeds 0: a held-out list has 1 to 100 seeds")
    code, out = cli(capsys, *base, "new", secret, "--seeds", "3", *where)
    assert code == 0 and "wrote 3 held-out seeds" in out
    held = json.loads(secret.read_text())
    assert len(held["seeds"]) == 3 and not set(held["seeds"]) & set(get_suite(str(suite)).seeds)
    assert stat.S_IMODE(secret.stat().st_mode) == 0o600
    commitment = json.loads((board / COMMITMENT_FILE).read_text())
    assert commitment["seeds"] == 3 and commitment["sha256"] in out
    assert str(held["seeds"][0]) not in (board / COMMITMENT_FILE).read_text()
    code, out = cli(capsys, *base, "new", tmp_path / "other.json", *where)
    one_line_error(code, out, "commits to one held-out list")

    forged = tmp_path / "forged.json"
    forged.write_text(json.dumps({"salt": held["salt"], "seeds": held["seeds"][::-1]}))
    code, out = cli(capsys, *base, "publish", forged, *where)
    one_line_error(code, out, "is not the one committed")
    code, out = cli(capsys, *base, "publish", secret, *where)
    assert code == 0 and (board / PUBLISHED_FILE).is_file()
    entry = board / "entries" / "match_only"
    code, out = cli(capsys, "leaderboard", "verify", "--files-only", entry)
    assert code == 0 and "the published held-out list matches its committed SHA-256" in flat(out)
    # A published list edited afterwards no longer matches the commitment, and verify says so.
    (board / PUBLISHED_FILE).write_text(forged.read_text())
    code, out = cli(capsys, "leaderboard", "verify", "--files-only", entry)
    one_line_error(code, out, f"{PUBLISHED_FILE}: its salted SHA-256")
    code, out = cli(capsys, "leaderboard", "build", "--suite", suite, "--root", root)
    assert code == 2 and "SHA-256" in out


def test_rescore_needs_names_or_all(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    root = tmp_path / "leaderboards"
    shutil.copytree(LEADERBOARDS / "submissions" / "match_only", root / "submissions/match_only")
    base = ["leaderboard", "rescore", "--suite", "smoke", "--root", root]
    one_line_error(*cli(capsys, *base), "name the submissions to re-score, or pass --all")
    one_line_error(*cli(capsys, *base, "match_only", "--all"), "(not both)")
    one_line_error(*cli(capsys, *base, "nobody"), "no submissions ['nobody']")
    one_line_error(*cli(capsys, *base, "--all", "--workers", "0"), "--workers")


@pytest.fixture
def tiny(tmp_path: Path) -> tuple[Path, Path]:
    """A leaderboards folder with match_only's submission, and the smoke suite's corridor alone
    (3 matches, scoring seed 0) as suite tiny v1: a scored run takes seconds."""
    root = tmp_path / "leaderboards"
    (root / "submissions").mkdir(parents=True)
    shutil.copy(LEADERBOARDS / "submission.schema.json", root)
    shutil.copytree(LEADERBOARDS / "submissions" / "match_only", root / "submissions/match_only")
    data = json.loads(get_suite("smoke").to_json())
    data["name"], data["version"] = "tiny", 1
    data["games"] = {"corridor": data["games"]["corridor"]}
    data["games"]["corridor"]["schedule"]["matches"] = 3
    data["seeds"] = [0]
    path = tmp_path / "tiny-1.json"
    path.write_text(json.dumps(data))
    return root, path


@pytest.mark.skipif(find_sandbox()[0] is None, reason=find_sandbox()[1])  # build needs it
def test_held_out_seeds_scored_verified_built_then_rescored_on_a_new_version(
    tiny: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    root, suite = tiny
    secret = tmp_path / "secret.json"
    submission = root / "submissions" / "match_only"
    where = ["--suite", suite, "--root", root]
    assert cli(capsys, "leaderboard", "held-out", "new", secret, "--seeds", "2", *where)[0] == 0
    wrong = tmp_path / "wrong.json"
    held = json.loads(secret.read_text())
    wrong.write_text(json.dumps({"salt": held["salt"], "seeds": [held["seeds"][0], 7]}))
    code, out = cli(capsys, "leaderboard", "score", submission, *where, "--held-out", wrong)
    one_line_error(code, out, "is not the one committed")
    assert not (root / "tiny-v1" / "entries").exists()  # refused before anything ran

    code, out = cli(
        capsys, "leaderboard", "score", submission, *where, "--workers", "1", "--held-out", secret
    )
    assert code == 0 and "1 runs and 2 on held-out seeds" in out, out
    entry = root / "tiny-v1" / "entries" / "match_only"
    record, metrics = read_entry(entry)
    assert [run["index"] for run in record["held_out"]["runs"]] == [0, 1]
    assert set(metrics["seed"]) == {0, 1}  # positions in the list, never the secret seeds
    assert not any(str(seed) in (entry / "entry.json").read_text() for seed in held["seeds"])
    code, out = cli(capsys, "leaderboard", "verify", "--files-only", entry)
    assert code == 0 and "held-out runs were scored on the committed list" in flat(out)
    code, _ = cli(capsys, "leaderboard", "build", *where, "--no-screenshot")
    built = json.loads((root / "tiny-v1" / JSON_FILE).read_text())
    assert code == 0 and built["entries"][0]["held_out"]["final"]["value"] is not None

    # Version 2 of the suite: a new leaderboard; version 1 is read-only from then on.
    data = json.loads(suite.read_text())
    data["version"] = 2
    newer = tmp_path / "tiny-2.json"
    newer.write_text(json.dumps(data))
    code, out = cli(
        capsys, "leaderboard", "verify", "--files-only", "--suite", newer, "--root", root
    )
    assert code == 0 and "0 entries verified" in out, out
    assert "tiny-v2 has no entries yet (tiny-v1 holds version 1's" in flat(out), out
    code, out = cli(
        capsys,
        "leaderboard",
        "rescore",
        "--all",
        "--suite",
        newer,
        "--root",
        root,
        "--workers",
        "1",
    )
    assert code == 0 and "1 submissions re-scored" in out and "1 workers" in flat(out), out
    rescored, _ = read_entry(root / "tiny-v2" / "entries" / "match_only")
    code, out = cli(
        capsys, "leaderboard", "verify", "--files-only", "--suite", newer, "--root", root
    )
    assert code == 0 and "1 entries verified" in out and "no entries yet" not in out, out
    assert rescored["suite"]["version"] == 2 and "held_out" not in rescored
    code, out = cli(capsys, "leaderboard", "score", submission, *where, "--replace")
    one_line_error(code, out, "tiny-v1 is read-only: tiny-v2 is the current version")
    code, out = cli(capsys, "leaderboard", "build", *where)
    one_line_error(code, out, "tiny-v1 is read-only")
    assert read_entry(entry)[0] == record  # the old version's entry is untouched
