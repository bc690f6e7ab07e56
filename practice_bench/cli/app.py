"""The `practice-bench` app, its console, and how a command fails: what every command module
shares."""

from __future__ import annotations

import sys

import typer
from rich.console import Console
from rich.markup import escape

app = typer.Typer(
    help="practice-bench: benchmark practice-match reinforcement learning.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


# Piped output (make bench, CI logs) gets a wide table instead of rich's default 80 columns.
console = Console(width=None if sys.stdout.isatty() else 160)


def fail(message: str) -> typer.Exit:
    """Print a clear error (no traceback) and return the exit to raise."""
    # soft_wrap: one line however long its paths, as the error contract promises; escaped, so
    # that a variant's label in a path (meta_gradient[learning_rate=0.001]) is printed whole.
    console.print(f"[bold red]error:[/] {escape(message)}", highlight=False, soft_wrap=True)
    return typer.Exit(code=2)
