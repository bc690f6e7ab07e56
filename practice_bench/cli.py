"""The `practice-bench` command line: its commands, and the parsing of their values."""

from __future__ import annotations

import json
import os
import re
import signal
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.table import Table

from practice_bench.backends.limits import DEFAULT_MEMORY_GIB, DEFAULT_TIMEOUT_S

app = typer.Typer(
    help="practice-bench: benchmark practice-match reinforcement learning.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
# Piped output (make bench, CI logs) gets a wide table instead of rich's default 80 columns.
console = Console(width=None if sys.stdout.isatty() else 160)
DEFAULT_SUITE = "quick"  # what `practice-bench run` runs without --suite (a CPU is enough)
LOG_EVERY_S = 60.0  # in a log, a run's progress lines come at most this often
# The shipped suites, spelled out so that --help needs no import of the suites (a test holds it
# to practice_bench.suites.known_suites()).
SUITE_NAMES = "smoke, quick, paper, repro"
MAX_REPLICATES = 100_000  # more bootstrap replicates change no digit the report prints
MAX_SEEDS = 10_000  # per sweep: no study runs more; a typo like 0-1000000 is caught at once


def fail(message: str) -> typer.Exit:
    """Print a clear error (no traceback) and return the exit to raise."""
    # soft_wrap: one line however long its paths, as the error contract promises.
    console.print(f"[bold red]error:[/] {message}", highlight=False, soft_wrap=True)
    return typer.Exit(code=2)


# --- command-line values -----------------------------------------------------------------------


def parse_seeds(text: str) -> list[int]:
    """Seeds from "0-4" (inclusive range), "0,3,5", or a mix ("0-2,7"); at most MAX_SEEDS; clear
    errors otherwise."""
    from practice_bench.agents.settings import shown

    seeds: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if re.fullmatch(r"\d+", part):
            seeds.append(int(part))
        elif match := re.fullmatch(r"(\d+)-(\d+)", part):
            low, high = int(match[1]), int(match[2])
            if low > high:
                raise ValueError(f"seed range {part!r} is empty: write it low-high, e.g. 0-4")
            if high - low + 1 + len(seeds) > MAX_SEEDS:  # checked before the range is made
                raise ValueError(f"seeds {shown(text)}: at most {MAX_SEEDS:,} seeds in one sweep")
            seeds.extend(range(low, high + 1))
        else:
            raise ValueError(
                f"seeds {shown(text)}: {shown(part)} is not a seed (an integer >= 0) or a range "
                "like 0-4"
            )
    if len(seeds) > MAX_SEEDS:
        raise ValueError(f"seeds {shown(text)}: at most {MAX_SEEDS:,} seeds in one sweep")
    if len(set(seeds)) != len(seeds):
        seen: set[int] = set()
        repeated = sorted({seed for seed in seeds if seed in seen or seen.add(seed)})
        raise ValueError(f"seeds {shown(text)} repeat {shown(repeated)}")
    return seeds


def parse_names(text: str, what: str) -> list[str]:
    names = [name.strip() for name in text.split(",") if name.strip()]
    if not names:
        raise ValueError(f"no {what} given")
    if len(set(names)) != len(names):
        raise ValueError(f"{what} {text!r} repeat a name")
    return names


def _json_or_text(raw: str) -> Any:
    try:
        return json.loads(raw)
    except json.JSONDecodeError:
        return raw


def parse_method_options(items: Sequence[str], methods: Sequence[str]) -> dict[str, dict[str, Any]]:
    """``["meta_gradient.match_samples=previous"]`` -> {"meta_gradient": {"match_samples": ...}}.

    Values are read as JSON when they parse (numbers, true/false), else kept as strings; each is
    then checked against the method's Options.
    """
    from practice_bench.agents.methods.registry import get_method, make_options

    options: dict[str, dict[str, Any]] = {}
    for item in items:
        found = re.fullmatch(r"(\w+)\.(\w+)=(.*)", item)
        if not found:
            raise ValueError(f"method option {item!r} must look like METHOD.NAME=VALUE")
        method, name, raw = found[1], found[2], found[3]
        if method not in methods:
            raise ValueError(f"method option {item!r} is for {method!r}, which is not being run")
        options.setdefault(method, {})[name] = _json_or_text(raw)
    for method, values in options.items():
        make_options(get_method(method), values)  # raises, naming the allowed options
    return options


def parse_learner_options(items: Sequence[str]) -> dict[str, Any]:
    """``["entropy_coefficient=0.05"]`` -> {"entropy_coefficient": 0.05}.

    The names are checked against each game's learner when the runs are planned.
    """
    values: dict[str, Any] = {}
    for item in items:
        name, separator, raw = item.partition("=")
        if not separator or not name.isidentifier():
            raise ValueError(f"learner option {item!r} must look like NAME=VALUE")
        values[name] = _json_or_text(raw)
    return values


# --- commands ----------------------------------------------------------------------------------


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
        summary = (method.__doc__ or "").strip().splitlines()[0]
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


class SweepDisplay:
    """The live view of a sweep: runs done of total with an ETA, and each running run's matches.

    On a terminal it redraws in place; in a log (make bench, CI, a sweep left under nohup) it
    prints a line per finished run and, for runs of minutes, one each time a run passes another
    tenth of its matches (at most one a minute: short runs' logs stay a line a run).
    """

    def __init__(self, plan: Any) -> None:
        from rich.progress import (
            BarColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self.total = plan.total
        self.jobs = len(plan.jobs)
        self.skipped = len(plan.complete)
        self.finished = 0
        self.failed = 0
        self.fractions: dict[str, float] = {}
        self.progress = Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            TextColumn("{task.fields[count]}"),
            TimeElapsedColumn(),
            TextColumn("eta"),
            TimeRemainingColumn(),
            console=console,
        )
        self.overall = self.progress.add_task("runs", total=len(plan.jobs), count=self._count())
        self.running: dict[str, Any] = {}
        self.ended: set[str] = set()
        self.started: dict[str, float] = {}  # when each run's first report came
        # Per run: the tenths of its matches the last log line showed, and when it was printed.
        self.logged: dict[str, tuple[int, float]] = {}

    def _count(self) -> str:
        failed = f", {self.failed} failed" if self.failed else ""
        return f"{self.skipped + self.finished}/{self.total} runs done{failed}"

    def __enter__(self) -> SweepDisplay:
        self.progress.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.progress.stop()

    def _update_overall(self) -> None:
        done = self.finished + sum(self.fractions.values())
        self.progress.update(self.overall, completed=done, count=self._count())

    def on_progress(self, run_id: str, done: int, matches: int) -> None:
        if run_id in self.ended:
            return
        if run_id not in self.running:
            self.running[run_id] = self.progress.add_task(
                f"  {run_id}", total=matches, count=f"0/{matches} matches"
            )
        self.progress.update(
            self.running[run_id], completed=done, count=f"{done}/{matches} matches"
        )
        self.fractions[run_id] = done / max(matches, 1)
        self._update_overall()
        if not console.is_terminal:
            self._log_progress(run_id, done, matches)

    def _log_progress(self, run_id: str, done: int, matches: int) -> None:
        # A log gets no redrawn bars: so that a long run shows how far it is, a line at each tenth.
        now = time.monotonic()
        start = self.started.setdefault(run_id, now)
        tenths = done * 10 // max(matches, 1)
        shown, when = self.logged.get(run_id, (0, start))
        if done < matches and tenths > shown and now - when >= LOG_EVERY_S:
            self.logged[run_id] = (tenths, now)
            console.print(
                f"  {run_id}: {done:,}/{matches:,} matches after {(now - start) / 60:.1f} min",
                highlight=False,
            )

    def on_outcome(self, outcome: Any) -> None:
        task = self.running.pop(outcome.run_id, None)
        if task is not None:
            self.progress.remove_task(task)
        self.fractions.pop(outcome.run_id, None)
        self.ended.add(outcome.run_id)
        self.finished += 1
        if outcome.failed:
            self.failed += 1
            console.print(
                f"[red]failed[/] {outcome.run_id} after {outcome.matches_done} matches: "
                f"{outcome.error}",
                highlight=False,
            )
        else:
            console.print(
                f"done {outcome.run_id}: {outcome.matches_done} matches in {outcome.seconds:.1f} s",
                highlight=False,
            )
        self._update_overall()


def _workers_of(backend: Any) -> int:
    """How many runs ``backend`` runs at once (a Ray cluster's CPUs where it decides)."""
    return int(getattr(backend, "workers", None) or os.cpu_count() or 1)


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
            help="The variant's name in the results (one method with --method-option; default: "
            "derived from the options, e.g. meta_gradient[learning_rate=0.001])."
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
                f"libraries than this sweep's (e.g. {run_id}: {what}); they are kept, so {out} "
                "mixes them",
                highlight=False,
            )
        if plan.rerun:
            console.print(
                f"[yellow]note:[/] running again {len(plan.rerun)} complete runs whose method "
                f"code or env data changed: {', '.join(run_id for run_id, _ in plan.rerun[:5])}"
                + (" ..." if len(plan.rerun) > 5 else ""),
                highlight=False,
            )
        expected = estimate(spec, plan.jobs, _workers_of(runner_backend))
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
            else f"{display.finished} of {display.jobs} runs finished and stored under {out}"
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
        f"{len(summary.failed)} failed, under {out} ({took})",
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


@app.command()
def report(
    results_dir: Annotated[Path, typer.Argument(help="A results directory of practice-bench run.")],
    form: Annotated[str, typer.Option("--format", help="md, csv or json.")] = "md",
    plots: Annotated[
        Path | None, typer.Option(help="Folder for the figures, one per game (PNG and SVG).")
    ] = None,
    window: Annotated[
        int | None,
        typer.Option(
            min=1, help="Figures: mean of the last N matches (default: a tenth of a run)."
        ),
    ] = None,
    replicates: Annotated[
        int, typer.Option(min=100, max=MAX_REPLICATES, help="Bootstrap replicates.")
    ] = 2000,
    baseline: Annotated[
        str, typer.Option(help="The method (or variant label) P(improvement) is measured over.")
    ] = "match_only",
    improvement_on: Annotated[
        str,
        typer.Option(
            help="The score P(improvement) is on: final, auc, auc_env_steps or auc_env_steps_own."
        ),
    ] = "final",
    scores: Annotated[
        str,
        typer.Option(
            help="Markdown: the comma-separated scores shown (final, auc, auc_env_steps, "
            "auc_env_steps_own; CSV and JSON hold every one)."
        ),
    ] = "final,auc",
    seeds: Annotated[
        str | None,
        typer.Option(
            help='Only these seeds ("0-3", "0,2"), or "shared": in each game the seeds that '
            "every method has, so that a sweep part-way compares methods on equal terms "
            "(default: every seed in the results)."
        ),
    ] = None,
) -> None:
    """Scores per game x method with 95 % bootstrap CIs, and the paper's learning-curve figures."""
    from practice_bench.plots import default_window, plot_game
    from practice_bench.report import (
        FORMATS,
        SCORES,
        check_scores,
        format_report,
        report_table,
        shared_seeds,
    )
    from practice_bench.results import check_writable, load_results, load_status

    if form not in FORMATS:
        raise fail(f"--format {form!r} is not allowed; choose one of {', '.join(FORMATS)}")
    if improvement_on not in SCORES:
        raise fail(
            f"--improvement-on {improvement_on!r} is not allowed; choose one of {', '.join(SCORES)}"
        )
    try:
        shown = check_scores([score.strip() for score in scores.split(",") if score.strip()])
    except ValueError:
        raise fail(
            f"--scores {scores!r} is not allowed; give a comma-separated list of "
            f"{', '.join(SCORES)}"
        ) from None
    try:
        results = load_results(results_dir)
        status = load_status(results_dir)
        if seeds == "shared":
            results = shared_seeds(results)
            kept = results[["game", "seed"]].drop_duplicates()
            status = status.merge(kept, on=["game", "seed"])
        elif seeds is not None:
            chosen = parse_seeds(seeds)
            held = sorted(int(seed) for seed in results["seed"].unique())
            if not set(chosen) & set(held):
                raise ValueError(f"--seeds {seeds!r}: the results hold none of them, only {held}")
            results = results[results["seed"].isin(chosen)]
            status = status[status["seed"].isin(chosen)]
        known = sorted(results["method"].unique())
        if baseline not in known:
            raise ValueError(f"--baseline {baseline!r} is not in the results; they hold {known}")
        table = report_table(
            results, baseline=baseline, replicates=replicates, improvement_on=improvement_on
        )
        if plots is not None:  # an unwritable --plots is said before the table, not after it
            check_writable(plots, "--plots")
    except ValueError as error:
        raise fail(str(error)) from None
    typer.echo(format_report(table, form, baseline, improvement_on, shown), nl=False)
    missing = status[status["status"] != "complete"]
    for row in missing.itertuples():
        detail = f": {row.error}" if row.error else ""
        typer.echo(
            f"note: {row.game}/{row.method}/seed_{row.seed} is {row.status}{detail}", err=True
        )
    if plots is not None:
        try:
            for game in sorted(results["game"].unique()):
                smoothing = window or default_window(results[results["game"] == game])
                for path in plot_game(
                    results, game, [plots / f"{game}.png", plots / f"{game}.svg"], smoothing
                ):
                    typer.echo(f"wrote {path}", err=True)
        except OSError as error:
            raise fail(f"--plots {str(plots)!r}: cannot write there ({error.strerror})") from None


@app.command()
def anchors(
    suite: Annotated[str, typer.Option(help=f"{SUITE_NAMES}, or a suite .json file.")] = "quick",
    games: Annotated[
        str | None, typer.Option(help="Comma-separated games of the suite (default: all of them).")
    ] = None,
) -> None:
    """Measure each game's random and reference scores on the suite's seeds (practice_bench/
    anchors.py says how) and compare them with the ones the suite stores; exit 1 if any differ."""
    from practice_bench.anchors import EPISODES, measure_anchors
    from practice_bench.suites import get_suite

    try:
        spec = get_suite(suite)
        names = None if games is None else parse_names(games, "games")
        measured = measure_anchors(spec, names)
    except ValueError as error:
        raise fail(str(error)) from None
    seeds = f"{len(spec.seeds)} ({spec.seeds[0]}-{spec.seeds[-1]})"
    table = Table(title=f"score anchors of {spec.describe()}, seeds {seeds}")
    for column in ("game", "episodes a seed", "random", "stored", "reference", "stored", "same"):
        table.add_column(column)
    differ = []
    for game, scores in measured.items():
        entry = spec.games[game]
        same = (scores.random_score, scores.reference_score) == (
            entry.random_score,
            entry.reference_score,
        )
        if not same:
            differ.append(game)
        table.add_row(
            game,
            str(EPISODES[game]),
            f"{scores.random_score:g}",
            "-" if entry.random_score is None else f"{entry.random_score:g}",
            f"{scores.reference_score:g}",
            "-" if entry.reference_score is None else f"{entry.reference_score:g}",
            "[green]yes[/]" if same else "[red]no[/]",
        )
    console.print(table)
    if differ:
        console.print(
            f"[bold red]error:[/] the stored anchors of {', '.join(differ)} are not what the "
            "players score now",
            highlight=False,
        )
        raise typer.Exit(code=1)


@app.command()
def perf(
    as_json: Annotated[
        bool, typer.Option("--json", help="Print one flat JSON object of the figures.")
    ] = False,
    only: Annotated[
        str | None, typer.Option(help="Comma-separated benchmark names (default: all).")
    ] = None,
    seconds: Annotated[
        float, typer.Option(min=0.05, help="Measuring time per item, in seconds.")
    ] = 2.0,
) -> None:
    """Measure speed: env decisions per second and learner costs, against anchors run alongside."""
    from practice_bench.perf import available, run_benchmarks

    names = None if only is None else [name.strip() for name in only.split(",") if name.strip()]
    if names is not None:
        unknown = [name for name in names if name not in available()]
        if unknown:
            raise fail(f"unknown benchmarks {unknown}; known: {', '.join(available())}")
    figures = run_benchmarks(names, seconds)
    if as_json:
        typer.echo(json.dumps({figure.key: figure.value for figure in figures}, indent=2))
        return
    table = Table(title=f"practice-bench perf ({seconds:g} s per item)")
    for column in ("figure", "value", "unit", "target", "met", "note"):
        table.add_column(column)
    for figure in figures:
        value = "n/a" if figure.value is None else f"{figure.value:,.4g}"
        met = {True: "[green]yes[/]", False: "[red]no[/]", None: ""}[figure.met]
        table.add_row(figure.key, value, figure.unit, figure.target, met, figure.note)
    console.print(table)


@app.command()
def demo(
    out: Annotated[Path, typer.Option(help="Folder for the PNG frames.")] = Path("bench_out/demo"),
    game: Annotated[str, typer.Option(help="Registered game name.")] = "pong",
    frames: Annotated[int, typer.Option(min=1, help="How many match frames to save.")] = 4,
    every: Annotated[int, typer.Option(min=1, help="Decisions between saved frames.")] = 300,
    seed: Annotated[int, typer.Option(help="Seed of the match.")] = 0,
) -> None:
    """Play one match of a random player against the game's scripted side; save frames as PNG."""
    import numpy as np

    from practice_bench.games import get_game, learner_env
    from practice_bench.games.render import save_png

    try:
        spec = get_game(game)
    except ValueError as error:
        raise fail(str(error)) from None
    out.mkdir(parents=True, exist_ok=True)
    env = learner_env(spec, render_mode="rgb_array")
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    saved: list[Path] = []
    steps, total, done, info = 0, 0.0, False, {}
    while not done:
        if steps % every == 0 and len(saved) < frames:
            path = out / f"{spec.env_id}_match_step{steps:05d}.png"
            save_png(env.render(), path)
            saved.append(path)
        _, reward, terminated, truncated, info = env.step(int(rng.integers(env.action_space.n)))
        total += reward
        steps += 1
        done = terminated or truncated
    path = out / f"{spec.env_id}_match_final.png"
    save_png(env.render(), path)
    saved.append(path)
    env.close()
    practice = learner_env(spec, variant="practice", render_mode="rgb_array")
    practice.reset(seed=seed)
    for _ in range(min(every, 50)):
        practice.step(int(rng.integers(practice.action_space.n)))
    path = out / f"{spec.env_id}_practice.png"
    save_png(practice.render(), path)
    saved.append(path)
    practice.close()
    console.print(
        f"{spec.env_id}: random {spec.learner_agent} vs scripted opponents: return {total:+g} "
        f"in {steps} decisions; final info {info}"
    )
    for path in saved:
        console.print(f"  saved {path}")


results_commands = typer.Typer(
    help="Results directories: pack a finished study into its lean form.", no_args_is_help=True
)
app.add_typer(results_commands, name="results")


@results_commands.command("pack")
def results_pack(
    results_dir: Annotated[Path, typer.Argument(help="A results directory of practice-bench run.")],
) -> None:
    """Pack a results directory's run folders into results.parquet (every complete run's
    matches) and runs.parquet (every run's config and record), check that they load exactly as
    the folders did, then remove the folders."""
    from practice_bench.results import pack_results

    try:
        packed = pack_results(results_dir)
    except ValueError as error:
        raise fail(str(error)) from None
    typer.echo(
        f"packed {results_dir}: {packed['runs']} runs ({packed['complete']} complete), "
        f"{packed['matches']:,} matches"
    )


# The experiments' code is the studies' (notebooks/study/tools/), not the installed package's.
STUDY_TOOLS = Path(__file__).resolve().parents[1] / "notebooks" / "study" / "tools"


def study_tool(name: str) -> Any:
    """The module notebooks/study/tools/NAME.py, imported by its path (once: it is kept in
    sys.modules under NAME); a clear error outside a clone of the repository."""
    import importlib.util

    path = STUDY_TOOLS / f"{name}.py"
    loaded = sys.modules.get(name)
    if loaded is not None and Path(getattr(loaded, "__file__", "")) == path:
        return loaded
    if not path.is_file():
        raise fail(
            f"{path} is missing: `practice-bench experiment` runs the study tools of a clone of "
            "the repository (notebooks/study/tools/), which an installed package does not hold"
        )
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None  # a .py file always has both
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


experiment = typer.Typer(
    help="Experiments beyond the sweeps (notebooks/study/tools/).", no_args_is_help=True
)
app.add_typer(experiment, name="experiment")


@experiment.command("corridor-reward-maps")
def corridor_reward_maps(
    out: Annotated[Path, typer.Option(help="Folder for the PNG and the JSON.")],
    seeds: Annotated[
        str, typer.Option(help='Seeds of the meta_gradient runs: "0-2", "0,5".')
    ] = "0",
    at: Annotated[str, typer.Option(help="Comma-separated match counts to pause at.")] = "1,200",
    check_every: Annotated[int, typer.Option(min=1, help="Paused blocks between checks.")] = 200,
    tolerance: Annotated[float, typer.Option(min=0.0, help="Convergence tolerance.")] = 0.01,
    max_blocks: Annotated[int, typer.Option(min=1, help="Most paused blocks per point.")] = 3000,
    learning_rate: Annotated[
        float | None, typer.Option(help="η's step size while paused (default: the method's).")
    ] = None,
    match_samples: Annotated[str, typer.Option(help="meta_gradient's match_samples.")] = "next",
) -> None:
    """Map the corridor's learned practice reward at points of learning (the paper's procedure:
    pause the policy, let η converge)."""
    map_rewards = study_tool("corridor_reward_maps").map_rewards

    try:
        seed_list = parse_seeds(seeds)
        points = [int(point) for point in at.split(",")]
        written = map_rewards(
            out,
            seed_list,
            points,
            check_every,
            tolerance,
            max_blocks,
            learning_rate,
            match_samples,
            say=typer.echo,
        )
    except ValueError as error:
        raise fail(str(error)) from None
    typer.echo(f"wrote {' and '.join(map(str, written))}")


@experiment.command("corridor-finals")
def corridor_finals(
    results_dir: Annotated[Path, typer.Argument(help="A results directory of practice-bench run.")],
    out: Annotated[Path, typer.Option(help="The learning-curve figure.")] = Path(
        "learning_curves.png"
    ),
    x: Annotated[str, typer.Option(help="match or env_steps.")] = "match",
    window: Annotated[int, typer.Option(min=1, help="Moving-average window of the curves.")] = 1,
    first: Annotated[int, typer.Option(min=0, help="First match of the final range.")] = 160,
    last: Annotated[int, typer.Option(min=0, help="Last match of the final range.")] = 199,
) -> None:
    """Each method's mean match return over matches FIRST..LAST, per seed, and the curves."""
    print_finals = study_tool("corridor_finals").print_finals

    try:
        lines = print_finals(results_dir, out, x, window, first, last)
    except ValueError as error:
        raise fail(str(error)) from None
    for line in lines:
        typer.echo(line)


@experiment.command("pacman-matches")
def pacman_matches_command(
    out: Annotated[Path, typer.Option(help="Folder for each run's matches (resumed if there).")],
    suite: Annotated[str, typer.Option(help=f"{SUITE_NAMES}, or a suite .json file.")] = "quick",
    seeds: Annotated[str, typer.Option(help='Seeds: "0-4", "100,101".')] = "0-4",
    method: Annotated[str, typer.Option(help="The practice method.")] = "match_only",
    matches: Annotated[int | None, typer.Option(min=1, help="Override: matches per run.")] = None,
    learner_option: Annotated[
        list[str] | None, typer.Option(help="Override: NAME=VALUE of the learner.")
    ] = None,
) -> None:
    """A suite's PacMan runs with each match's pellets eaten and outcome; the final-window means
    (score, match length, pellets) per seed and over the seeds."""
    pacman_matches = study_tool("pacman_matches").pacman_matches
    from practice_bench.suites import get_suite

    try:
        spec = get_suite(suite).with_overrides(matches, parse_learner_options(learner_option or []))
        pacman_matches(spec, parse_seeds(seeds), out, method, say=typer.echo)
    except ValueError as error:
        raise fail(str(error)) from None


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
    import os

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
    import os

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
    import os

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


def _click_error(name: str) -> type[Exception]:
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
        where = f" (see practice-bench {context.command_path.split(' ', 1)[-1]} --help)"
        where = where if context is not None and " " in context.command_path else ""
        console.print(f"[bold red]error:[/] {error.format_message()}{where}", highlight=False)
        sys.exit(2)
    except other as error:
        console.print(f"[bold red]error:[/] {error.format_message()}", highlight=False)
        sys.exit(getattr(error, "exit_code", 1))
    except typer.Abort:
        sys.exit(130)
    sys.exit(code if isinstance(code, int) else 0)
