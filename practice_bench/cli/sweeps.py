"""`practice-bench list` and `practice-bench run`: what is registered, and sweeps of a suite."""

from __future__ import annotations

import re
import signal
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape
from rich.table import Table

from practice_bench.backends import workers_of
from practice_bench.backends.limits import DEFAULT_MEMORY_GIB, DEFAULT_TIMEOUT_S

from .app import app, console, fail
from .display import SweepDisplay
from .parsing import (
    DEFAULT_SUITE,
    SUITE_NAMES,
    parse_learner_options,
    parse_method_options,
    parse_names,
    parse_seeds,
)


def first_sentence(docstring: str) -> str:
    """The first sentence of ``docstring``'s first paragraph, its wrapped lines joined (the whole
    paragraph where no sentence ends in it)."""
    paragraph = " ".join(docstring.strip().split("\n\n")[0].split())
    # A full stop, ! or ? ends a sentence before a space or the end, but not in "e.g." or "i.e.".
    end = re.search(r"(?<!\be\.g)(?<!\bi\.e)[.!?](?=\s|$)", paragraph)
    return paragraph if end is None else paragraph[: end.end()]


@app.command("list")
def list_command(
    suite: Annotated[
        str | None,
        typer.Option(help="Print this suite's full spec as JSON instead (a file is validated)."),
    ] = None,
    methods_from: Annotated[
        list[Path] | None,
        typer.Option(help="A .py file or package folder of your own methods (repeatable)."),
    ] = None,
) -> None:
    """Show the registered games, practice methods (with where each comes from) and suites (or
    one suite's JSON)."""
    from practice_bench.agents.methods.loading import entry_points, load_methods_from, method_source
    from practice_bench.agents.methods.registry import get_method
    from practice_bench.suites import get_suite, shipped_suites

    try:
        for path in methods_from or []:
            load_methods_from(path)
        for name in entry_points():
            get_method(name)  # an installed package's methods: imported so they can be listed
    except ValueError as error:
        raise fail(str(error)) from None
    if suite is not None:
        try:
            typer.echo(get_suite(suite).to_json())
        except ValueError as error:
            raise fail(str(error)) from None
        return
    from practice_bench.games import GAMES

    table = Table(title="games")
    for column in ("name", "env id", "PettingZoo id", "learner", "summary"):
        table.add_column(column)
    for spec in GAMES.values():
        table.add_row(spec.name, spec.env_id, spec.pettingzoo_id, spec.learner_agent, spec.summary)
    console.print(table)
    from practice_bench.agents.methods.registry import METHODS

    methods = Table(title="practice methods")
    for column in ("name", "practises", "origin", "summary"):
        methods.add_column(column)
    for name, method in METHODS.items():
        summary = escape(first_sentence(method.__doc__ or ""))
        try:
            source = method_source(name)
            origin = source.entry_point or (
                "built-in" if source.origin == "builtin" else source.path
            )
        except ValueError as error:  # defined in __main__: runnable in this process only
            origin = str(error).split(",")[0]
        methods.add_row(name, "yes" if method.practises else "no", origin, summary)
    console.print(methods)
    suites = Table(title="suites (practice-bench list --suite NAME prints one as JSON)")
    for column in ("name", "version", "digest", "games: matches", "methods", "seeds", "summary"):
        suites.add_column(column)
    for spec in shipped_suites():
        matches = ", ".join(f"{g} {e.schedule.matches}" for g, e in spec.games.items())
        seeds = f"{len(spec.seeds)} ({spec.seeds[0]}-{spec.seeds[-1]})"
        suites.add_row(
            spec.name,
            str(spec.version),
            spec.digest,
            matches,
            str(len(spec.methods)),
            seeds,
            spec.description,
        )
    console.print(suites)


@app.command("run")
def run_command(
    out_text: Annotated[str, typer.Option("--out", help="Results directory (one folder per run).")],
    suite: Annotated[
        str,
        typer.Option(help=f"{SUITE_NAMES}, or a suite .json file (practice-bench list)."),
    ] = DEFAULT_SUITE,
    games: Annotated[
        str | None, typer.Option(help="Comma-separated games of the suite (default: all of them).")
    ] = None,
    methods: Annotated[
        str, typer.Option(help='Comma-separated practice methods, or "all" (the suite\'s).')
    ] = "all",
    seeds: Annotated[
        str | None, typer.Option(help='Seeds: "0-4", "0,3,5" or "7" (default: the suite\'s).')
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option(help="Runs at once (default: one per core; on a Ray cluster: its CPUs)."),
    ] = None,
    backend: Annotated[str, typer.Option(help="local (a process pool) or ray.")] = "local",
    address: Annotated[
        str | None,
        typer.Option(help="Ray cluster to join: auto or HOST:PORT (default: a local instance)."),
    ] = None,
    matches: Annotated[
        int | None, typer.Option(min=1, help="Override: matches per run, in every game.")
    ] = None,
    method_option: Annotated[
        list[str] | None,
        typer.Option(
            help="METHOD.NAME=VALUE, e.g. meta_gradient.match_samples=previous: run the method "
            "as a variant with these options, stored and reported under its --label."
        ),
    ] = None,
    label: Annotated[
        str | None,
        typer.Option(
            # The help is rich markup: unescaped, the brackets would be read as a style tag.
            help="The variant's name in the results (one method with --method-option; default: "
            "derived from the options, e.g. meta_gradient\\[learning_rate=0.001])."
        ),
    ] = None,
    learner_option: Annotated[
        list[str] | None,
        typer.Option(
            help="Override: NAME=VALUE of every game's learner, e.g. entropy_coefficient=0.01."
        ),
    ] = None,
    methods_from: Annotated[
        list[Path] | None,
        typer.Option(
            help="A .py file or package folder defining practice methods of your own "
            "(repeatable); their code is recorded with every run."
        ),
    ] = None,
    rerun_changed: Annotated[
        bool,
        typer.Option(help="Run again complete runs whose method code or env data changed."),
    ] = False,
    run_timeout: Annotated[
        float | None,
        typer.Option(help=f"Seconds a run may take (default {DEFAULT_TIMEOUT_S:g})."),
    ] = None,
    run_memory: Annotated[
        float | None,
        typer.Option(help=f"GiB of address space a run may use (default {DEFAULT_MEMORY_GIB:g})."),
    ] = None,
) -> None:
    """Run a suite's games x methods x seeds; resume what is missing; store each run's results.

    Without --suite it runs the quick suite. Before it starts it says what the sweep is
    expected to cost on its workers, from the suite's measured runs, and at its end what it
    took. --matches and --learner-option make a variant of the suite, recorded as such: its
    results never mix with the plain suite's. --method-option makes a variant of a method, which
    shares the results directory with the plain method under its own label.
    """

    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt  # SIGTERM stops a sweep as Ctrl-C does, its workers with it

    from practice_bench.results_lock import lock_holder

    if not out_text.strip():
        raise fail("--out is empty: name the results directory, e.g. --out results")
    out = Path(out_text)
    holder = lock_holder(out)  # before anything heavy is loaded: a busy directory is said at once
    if holder is not None:
        raise fail(
            f"{out} is in use by another sweep ({holder}); wait for it to end, or use another --out"
        )
    from practice_bench import calibration
    from practice_bench.agents.methods.loading import load_methods_from
    from practice_bench.backends import RunLimits, make_backend
    from practice_bench.costs import duration, estimate
    from practice_bench.runner import Variant, plan_sweep, run_sweep
    from practice_bench.suites import get_suite

    previous = signal.signal(signal.SIGTERM, interrupt)
    display: SweepDisplay | None = None
    try:
        try:
            for path in methods_from or []:
                load_methods_from(path)
            spec = get_suite(suite)
            game_names = None if games is None else parse_names(games, "games")
            method_names = parse_names(methods, "methods")
            chosen = list(spec.methods) if method_names == ["all"] else method_names
            options = parse_method_options(method_option or [], chosen)
            if label is not None and (len(chosen) != 1 or not options):
                raise ValueError(
                    "--label names one method's variant: give exactly one --methods and its "
                    "--method-option values"
                )
            variants = [Variant(m, options.get(m, {}), label or "") for m in chosen]
            spec = spec.with_overrides(matches, parse_learner_options(learner_option or []))
            limits = RunLimits(
                DEFAULT_TIMEOUT_S if run_timeout is None else run_timeout,
                DEFAULT_MEMORY_GIB if run_memory is None else run_memory,
            )
            plan = plan_sweep(
                spec,
                out,
                game_names,
                variants,
                None if seeds is None else parse_seeds(seeds),
                rerun_changed,
                limits,
            )
            runner_backend = make_backend(backend, workers, address, limits)
        except ValueError as error:
            raise fail(str(error)) from None
        console.print(
            f"{spec.describe()}: {plan.total} runs, {len(plan.complete)} complete already, "
            f"{len(plan.jobs)} to run ({len(plan.retried)} of them failed or unfinished before) "
            f"on {runner_backend.describe()}",
            highlight=False,
        )
        if plan.drifted:
            run_id, what = plan.drifted[0]
            console.print(
                f"[yellow]note:[/] {len(plan.drifted)} complete runs were made with other code or "
                f"libraries than this sweep's (e.g. {escape(run_id)}: {escape(what)}); they are "
                f"kept, so {escape(str(out))} mixes them",
                highlight=False,
            )
        if plan.rerun:
            console.print(
                f"[yellow]note:[/] running again {len(plan.rerun)} complete runs whose method "
                f"code or env data changed: "
                f"{escape(', '.join(run_id for run_id, _ in plan.rerun[:5]))}"
                + (" ..." if len(plan.rerun) > 5 else ""),
                highlight=False,
            )
        expected = estimate(spec, plan.jobs, workers_of(runner_backend))
        if expected is not None and plan.jobs:
            expected = calibration.scale(expected)
        console.print(
            expected.describe()
            if expected is not None
            else f"no measured costs for {spec.name} v{spec.version} to say what it will take",
            highlight=False,
        )
        display = SweepDisplay(plan)
        try:
            with display:
                summary = run_sweep(plan, runner_backend, display.on_progress, display.on_outcome)
        except ValueError as error:  # a Ray cluster that refused us, a directory in use
            raise fail(str(error)) from None
        except OSError as error:  # not a directory, read-only, full
            where = error.filename or out
            raise fail(f"--out {str(out)!r}: cannot write {where} ({error.strerror})") from None
    except KeyboardInterrupt:
        done = (
            "before any run started"
            if display is None
            else f"{display.finished} of {display.jobs} runs finished and stored under "
            f"{escape(str(out))}"
        )
        console.print(
            f"[bold red]interrupted:[/] {done}; the same command runs the rest", highlight=False
        )
        raise typer.Exit(code=130) from None
    finally:
        signal.signal(signal.SIGTERM, previous)
    took = f"{summary.seconds:.1f} s, {duration(summary.cpu_seconds)} of CPU"
    if expected is not None:
        took += (
            f"; expected {duration(expected.wall_seconds)} and "
            f"{duration(expected.cpu_seconds)} of CPU"
        )
    console.print(
        f"{len(summary.completed)} runs written, {summary.skipped} already complete, "
        f"{len(summary.failed)} failed, under {escape(str(out))} ({took})",
        highlight=False,
    )
    if summary.failed:
        console.print(
            f"[bold red]error:[/] {len(summary.failed)} of {len(plan.jobs)} runs failed; each "
            "folder's failed.json holds the error and traceback, and rerunning the command "
            "runs them again",
            highlight=False,
        )
        raise typer.Exit(code=1)
