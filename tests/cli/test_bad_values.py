"""Bad values on the command line are refused in one line, exit code 2, before anything is
written (the console script's entry point, in this process; tests/harness/test_bad_input.py has
the cases that need a process of their own)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from .commands import corridor, smoke_file
from .invoke import practice_bench


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--workers", "abc"], "Invalid value for '--workers'"),
        (["--workers", "100000"], "--workers=100000 is not allowed: input should be less than"),
        (
            ["--backend", "ray", "--workers", "100000"],
            f"--workers=100000 is not allowed: input should be less than or equal to "
            f"{4 * (os.cpu_count() or 1)}",
        ),
        (["--seeds", "0-1000000"], "at most 10,000 seeds in one sweep"),
        (["--matches", "1000000000000"], "matches=1000000000000 is not allowed"),
        (["--learner-option", "learning_rate=NaN"], "learning_rate=nan is not allowed"),
        (["--learner-option", "learning_rate=Infinity"], "learning_rate=inf is not allowed"),
        (["--learner-option", "hidden_sizes=ab"], "hidden_sizes='ab' is not allowed"),
        (["--run-timeout", "nan"], "timeout_s=nan is not allowed"),
        (["--run-memory", "-1"], "memory_gib=-1.0 is not allowed"),
    ],
)
def test_bad_values_are_one_line_errors(tmp_path: Path, args: list[str], message: str) -> None:
    out = tmp_path / "out"
    done = practice_bench(*corridor(out, *args))
    said = " ".join((done.stdout + done.stderr).split())
    assert done.returncode == 2, said
    assert message in said
    assert len((done.stdout + done.stderr).strip().splitlines()) <= 2, (
        "one line (or two: rich wraps)"
    )
    assert "Traceback" not in done.stdout + done.stderr
    assert not out.exists()


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d.update(seeds=None), "suite seeds must be a JSON list, not None"),
        (lambda d: d["games"]["corridor"]["schedule"]["match_env"]["kwargs"].update(
            min_length=10**9), "min_length=1000000000 is not allowed; it must be at most"),
        (lambda d: d["games"]["corridor"].update(method_options={"ghost_method": {}}),
         "unknown method 'ghost_method'"),
    ],
)  # fmt: skip
def test_bad_suite_files_are_one_line_errors(tmp_path: Path, change, message: str) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "out"
    done = practice_bench("run", "--suite", str(smoke_file(tmp_path, change)), "--out", str(out))
    said = " ".join((done.stdout + done.stderr).split())
    assert done.returncode == 2 and message in said, said
    assert not out.exists()


def test_an_empty_or_unwritable_out_is_refused(tmp_path: Path) -> None:
    empty = practice_bench(*corridor(""))
    assert empty.returncode == 2 and "--out is empty" in empty.stdout
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    under = practice_bench(*corridor(blocker / "out"))
    assert under.returncode == 2 and "(Not a directory)" in " ".join(under.stdout.split())


@pytest.mark.parametrize("where", ["under_a_file", "proc"])
def test_an_unwritable_out_is_refused_before_anything_is_printed(tmp_path: Path, where: str):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    out = blocker / "out" if where == "under_a_file" else Path("/proc/practice_bench_out")
    done = practice_bench(*corridor(out))
    said = " ".join((done.stdout + done.stderr).split())
    assert done.returncode == 2, said
    assert f"--out '{out}': cannot write" in said
    assert len(done.stdout.strip().splitlines()) <= 2, "only the error: no sweep header"
    assert "runs" not in said and "Traceback" not in said


def test_a_usage_error_without_a_context_is_still_one_line(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import practice_bench.cli as cli

    def refuse(**_: object) -> None:
        raise cli._click_error("UsageError")("no context [here]")

    monkeypatch.setattr(cli, "app", refuse)
    with pytest.raises(SystemExit) as ended:
        cli.main(["run"])
    assert ended.value.code == 2
    assert capsys.readouterr().out.strip() == "error: no context [here]"  # brackets kept whole
