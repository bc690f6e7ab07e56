"""The `practice-bench` command line: one module per command group, the app they register on
(``app``), the parsing of their values (``parsing``) and the sweep's progress display
(``display``).

===============  ============================================================================
module           commands
===============  ============================================================================
``sweeps``       ``list``, ``run``
``results``      ``report``, ``results pack``
``tools``        ``anchors``, ``perf``, ``demo``
``experiments``  ``experiment ...`` (the studies' tools, from a clone)
``leaderboard``  ``leaderboard ...`` (score, rescore, build, baselines, held-out, verify)
===============  ============================================================================
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

import typer
from rich.markup import escape

from .app import app, console

# Importing a command module registers its commands on app; this order is --help's.
# isort: off
from . import sweeps, results, tools, experiments, leaderboard  # noqa: F401

# isort: on

__all__ = ["app", "main"]


def _click_error(name: str) -> type[typer.TyperException]:
    """Click's exception class ``name`` (typer vendors click; its own names are private)."""
    return next(c for c in typer.BadParameter.__mro__ if c.__name__ == name)


def main(argv: Sequence[str] | None = None) -> None:
    """The console script: ``app``, with a usage error (``--workers abc``) said in one line."""
    args = list(sys.argv[1:] if argv is None else argv)
    usage, other = _click_error("UsageError"), _click_error("ClickException")
    try:
        code = app(args=args, standalone_mode=False)
    except usage as error:
        if type(error).__name__ == "NoArgsIsHelpError":
            app(args=args)  # the help, as typer shows it
        context = getattr(error, "ctx", None)
        where = ""
        if context is not None and " " in context.command_path:
            where = f" (see practice-bench {context.command_path.split(' ', 1)[-1]} --help)"
        console.print(
            f"[bold red]error:[/] {escape(error.format_message())}{where}", highlight=False
        )
        sys.exit(2)
    except other as error:
        console.print(f"[bold red]error:[/] {escape(error.format_message())}", highlight=False)
        sys.exit(getattr(error, "exit_code", 1))
    except typer.Abort:
        sys.exit(130)
    sys.exit(code if isinstance(code, int) else 0)
