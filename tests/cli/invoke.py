"""The console script run in this process: what a subprocess would return, without its start-up
(an import of torch each), for tests of what the command says, not of the process."""

from __future__ import annotations

import contextlib
import io
import subprocess

from practice_bench.cli import main


def practice_bench(*args: str) -> subprocess.CompletedProcess[str]:
    """``practice-bench ARGS`` through the console script's own entry point (``main``, which
    turns usage errors into one line), its exit code and what it printed."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            main(list(args))
            code = 0
        except SystemExit as exit_:
            code = exit_.code if isinstance(exit_.code, int) else 1
    return subprocess.CompletedProcess(list(args), code, out.getvalue(), err.getvalue())
