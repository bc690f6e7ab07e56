"""`practice-bench leaderboard`: scoring submissions, building and verifying boards, held-out
seeds."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

import typer

from .app import app, console, fail

leaderboard = typer.Typer(
    help="Score submissions by re-running them, verify entries, build the published tables.",
    no_args_is_help=True,
)
app.add_typer(leaderboard, name="leaderboard")


def _leaderboards_root(root: Path | None) -> Path:
    from practice_bench.leaderboard.submission import LEADERBOARDS

    return LEADERBOARDS if root is None else root


@leaderboard.command("score")
def leaderboard_score(
    submission: Annotated[Path, typer.Argument(help="A submission folder (submissions/<name>).")],
    suite: Annotated[
        str, typer.Option(help="The leaderboard's suite (smoke scores in seconds).")
    ] = "quick",
    workers: Annotated[
        int | None, typer.Option(help="Runs at once (default: one per core).")
    ] = None,
    backend: Annotated[
        str, typer.Option(help="local (sandboxed where bwrap is) or ray.")
    ] = "local",
    address: Annotated[
        str | None, typer.Option(help="Ray cluster to join: auto or HOST:PORT.")
    ] = None,
    root: Annotated[
        Path | None, typer.Option(help="The leaderboards folder (default: the repository's).")
    ] = None,
    replace: Annotated[bool, typer.Option(help="Score again an entry that exists.")] = False,
    held_out: Annotated[
        Path | None,
        typer.Option(
            "--held-out",
            help="A held-out seed list (kept outside the repository) whose salted SHA-256 the "
            "leaderboard commits to: its seeds are scored too, in a column of their own.",
        ),
    ] = None,
    unsandboxed: Annotated[
        bool,
        typer.Option(
            "--unsandboxed",
            help="Score without the sandbox (none here): a local trial, marked so; build refuses "
            "to publish it.",
        ),
    ] = False,
) -> None:
    """Re-run a submission on every game x scoring seed of the suite, contained, replay every
    match, and store its entry under <root>/<suite>-v<version>/entries/<name>/."""

    from practice_bench.leaderboard.scoring import score

    try:
        score(
            submission,
            suite,
            workers if workers is not None else (os.cpu_count() or 1),
            backend,
            address,
            _leaderboards_root(root),
            replace,
            say=lambda line: console.print(line, highlight=False),
            held_out=held_out,
            unsandboxed=unsandboxed,
        )
    except ValueError as error:
        raise fail(str(error)) from None


@leaderboard.command("rescore")
def leaderboard_rescore(
    names: Annotated[
        list[str] | None, typer.Argument(help="Submissions to re-score (or --all).")
    ] = None,
    all_: Annotated[
        bool, typer.Option("--all", help="Every submission under <root>/submissions.")
    ] = False,
    suite: Annotated[str, typer.Option(help="The suite whose current version scores.")] = "quick",
    workers: Annotated[
        int | None, typer.Option(min=1, help="Runs at once (default: one per core).")
    ] = None,
    root: Annotated[
        Path | None, typer.Option(help="The leaderboards folder (default: the repository's).")
    ] = None,
    held_out: Annotated[
        Path | None,
        typer.Option("--held-out", help="Score the committed held-out seeds too (see score)."),
    ] = None,
) -> None:
    """Re-score submissions on the suite's current version (a version bump starts a new
    leaderboard; the older one stays read-only), replacing their entries there."""

    from practice_bench.leaderboard.scoring import rescore

    if all_ == bool(names):
        raise fail("name the submissions to re-score, or pass --all for every one (not both)")
    try:
        written = rescore(
            None if all_ else list(names or []),
            suite,
            workers if workers is not None else (os.cpu_count() or 1),
            _leaderboards_root(root),
            held_out,
            say=lambda line: console.print(line, highlight=False),
        )
    except ValueError as error:
        raise fail(str(error)) from None
    console.print(f"{len(written)} submissions re-scored", highlight=False)


@leaderboard.command("build")
def leaderboard_build(
    suite: Annotated[str, typer.Option(help="The leaderboard's suite.")] = "quick",
    root: Annotated[
        Path | None, typer.Option(help="The leaderboards folder (default: the repository's).")
    ] = None,
    screenshot: Annotated[
        bool | None,
        typer.Option(
            "--screenshot/--no-screenshot",
            help="Save the page as headless Chromium shows it (default: where Chromium is).",
        ),
    ] = None,
) -> None:
    """Write leaderboard.json, leaderboard.csv, README.md and index.html (with its figures)
    into the suite's current leaderboard, from its entries once every one passes verify's file
    checks, then make the pages of the suite's closed boards again (their scores as they were),
    so that every version links the others. A smoke board gets the shipped baselines first."""
    from practice_bench.leaderboard.build import build

    try:
        build(
            suite,
            _leaderboards_root(root),
            screenshot,
            say=lambda line: console.print(line, highlight=False),
        )
    except ValueError as error:
        raise fail(str(error)) from None


@leaderboard.command("baselines")
def leaderboard_baselines() -> None:
    """Re-score the built-in methods' submissions on the smoke suite (sandboxed, a minute or
    two) and ship their entries in leaderboards/baselines/smoke-v<version>/, from where build
    adds them to a local smoke board, so that a trial is compared with match_only at once;
    then writes practice_bench/released/costs.json again, whose smoke costs are their runs'."""

    from practice_bench.leaderboard.baselines import make_baselines

    try:
        make_baselines(
            workers=os.cpu_count() or 1, say=lambda line: console.print(line, highlight=False)
        )
    except ValueError as error:
        raise fail(str(error)) from None
    from practice_bench import costs

    costs.main([])  # the smoke suite's stored costs are these runs' seconds


held_out_app = typer.Typer(
    help="Held-out seeds: a secret list committed by its salted SHA-256, published at the end.",
    no_args_is_help=True,
)
leaderboard.add_typer(held_out_app, name="held-out")


@held_out_app.command("new")
def held_out_new(
    file: Annotated[Path, typer.Argument(help="Where to write the list (outside the repository).")],
    seeds: Annotated[int, typer.Option(help="How many held-out seeds.")] = 5,
    suite: Annotated[str, typer.Option(help="The leaderboard's suite.")] = "quick",
    root: Annotated[
        Path | None, typer.Option(help="The leaderboards folder (default: the repository's).")
    ] = None,
) -> None:
    """Draw a held-out seed list with a secret salt into FILE and commit its salted SHA-256 to
    the leaderboard (<root>/<suite>-v<N>/held-out.json)."""
    from practice_bench.leaderboard.heldout import new_held_out
    from practice_bench.leaderboard.submission import REPOSITORY
    from practice_bench.leaderboard.versions import check_writable
    from practice_bench.suites import get_suite

    try:
        found = get_suite(suite)
        board = check_writable(_leaderboards_root(root), found)
        commitment = new_held_out(
            file, board, seeds, found.seeds, (REPOSITORY, _leaderboards_root(root))
        )
    except ValueError as error:
        raise fail(str(error)) from None
    console.print(
        f"wrote {seeds} held-out seeds to {file} (keep it secret, outside the repository) and "
        f"committed SHA-256 {commitment} to {board / 'held-out.json'}",
        highlight=False,
    )


@held_out_app.command("publish")
def held_out_publish(
    file: Annotated[Path, typer.Argument(help="The held-out list the leaderboard commits to.")],
    suite: Annotated[str, typer.Option(help="The leaderboard's suite.")] = "quick",
    root: Annotated[
        Path | None, typer.Option(help="The leaderboards folder (default: the repository's).")
    ] = None,
) -> None:
    """When the leaderboard's version closes: check FILE against the committed hash and publish
    it into the leaderboard (held-out-seeds.json), where verify checks it."""
    from practice_bench.leaderboard.entry import board_folder
    from practice_bench.leaderboard.heldout import publish
    from practice_bench.suites import get_suite

    try:
        target = publish(file, board_folder(_leaderboards_root(root), get_suite(suite)))
    except ValueError as error:
        raise fail(str(error)) from None
    console.print(f"published the held-out list as {target}", highlight=False)


@leaderboard.command("verify")
def leaderboard_verify(
    entries: Annotated[
        list[Path] | None, typer.Argument(help="Entry folders (default: every entry).")
    ] = None,
    suite: Annotated[str | None, typer.Option(help="Only this suite's leaderboard.")] = None,
    rerun: Annotated[int, typer.Option(min=0, help="Re-run this many runs of each entry.")] = 0,
    seed: Annotated[
        int | None,
        typer.Option(min=0, help="Repeat a draw of the runs re-run (default: a fresh draw)."),
    ] = None,
    replay: Annotated[
        bool,
        typer.Option(
            "--replay",
            help="Replay every match of every run from the entry's recorded actions (minutes an "
            "entry on the quick suite).",
        ),
    ] = False,
    files_only: Annotated[
        bool,
        typer.Option("--files-only", help="Check the files alone, not the entries' claims."),
    ] = False,
    root: Annotated[
        Path | None, typer.Option(help="The leaderboards folder (default: the repository's).")
    ] = None,
) -> None:
    """Check entries: files, the submission's digests, the suite, the runs and what each entry
    claims (re-derived from its submission); --replay replays every match; --rerun K re-runs K
    runs of each, drawn afresh, and compares them bit for bit."""
    from practice_bench.leaderboard.verify import all_entries, unscored_versions, verify

    try:
        folders = list(entries) if entries else all_entries(_leaderboards_root(root), suite)
        if not entries:
            for line in unscored_versions(_leaderboards_root(root), suite):
                console.print(line, highlight=False)
        verified = verify(
            folders,
            rerun,
            seed,
            say=lambda line: console.print(line, highlight=False),
            replay=replay,
            claims=not files_only,
        )
    except ValueError as error:
        raise fail(str(error)) from None
    for entry in verified:
        console.print(f"verified {entry.entry}: {'; '.join(entry.checks)}", highlight=False)
    console.print(f"{len(verified)} entries verified", highlight=False)
