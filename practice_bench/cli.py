"""The `practice-bench` command line: its commands, and the parsing of their values."""

from __future__ import annotations

import json
import re
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.table import Table

app = typer.Typer(
    help="practice-bench: benchmark practice-match reinforcement learning.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
# Piped output (make bench, CI logs) gets a wide table instead of rich's default 80 columns.
console = Console(width=None if sys.stdout.isatty() else 160)
DEFAULT_SUITE = "paper"  # what `practice-bench run` runs without --suite


def fail(message: str) -> typer.Exit:
    """Print a clear error (no traceback) and return the exit to raise."""
    console.print(f"[bold red]error:[/] {message}", highlight=False)
    return typer.Exit(code=2)


# --- command-line values -----------------------------------------------------------------------


def parse_seeds(text: str) -> list[int]:
    """Seeds from "0-4" (inclusive range), "0,3,5", or a mix ("0-2,7"); clear errors otherwise."""
    seeds: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if re.fullmatch(r"\d+", part):
            seeds.append(int(part))
        elif match := re.fullmatch(r"(\d+)-(\d+)", part):
            low, high = int(match[1]), int(match[2])
            if low > high:
                raise ValueError(f"seed range {part!r} is empty: write it low-high, e.g. 0-4")
            seeds.extend(range(low, high + 1))
        else:
            raise ValueError(
                f"seeds {text!r}: {part!r} is not a seed (an integer >= 0) or a range like 0-4"
            )
    if len(set(seeds)) != len(seeds):
        seen: set[int] = set()
        repeated = sorted({seed for seed in seeds if seed in seen or seen.add(seed)})
        raise ValueError(f"seeds {text!r} repeat {repeated}")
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
    from practice_bench.agents.methods import get_method, make_options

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
        str | None, typer.Option(help="Print this suite's full spec as JSON instead.")
    ] = None,
) -> None:
    """Show the registered games, practice methods and suites (or one suite's JSON)."""
    from practice_bench.suites import get_suite, shipped_suites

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
    from practice_bench.agents.methods import METHODS

    methods = Table(title="practice methods")
    for column in ("name", "practises", "summary"):
        methods.add_column(column)
    for name, method in METHODS.items():
        summary = (method.__doc__ or "").strip().splitlines()[0]
        methods.add_row(name, "yes" if method.practises else "no", summary)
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

    On a terminal it redraws in place; in a log (make bench, CI) it prints a line per finished run.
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


@app.command("run")
def run_command(
    out: Annotated[Path, typer.Option(help="Results directory (one folder per run).")],
    suite: Annotated[
        str,
        typer.Option(help="smoke, quick, paper, or a suite .json file (practice-bench list)."),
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
            help="Override: METHOD.NAME=VALUE, e.g. meta_gradient.match_samples=previous."
        ),
    ] = None,
    learner_option: Annotated[
        list[str] | None,
        typer.Option(
            help="Override: NAME=VALUE of every game's learner, e.g. entropy_coefficient=0.01."
        ),
    ] = None,
) -> None:
    """Run a suite's games x methods x seeds; resume what is missing; store each run's results.

    Without --suite it runs the paper suite. Overrides (--matches, --method-option,
    --learner-option) make a variant of the suite, recorded as such: its results never mix with
    the plain suite's.
    """
    from practice_bench.backends import make_backend
    from practice_bench.runner import plan_sweep, run_sweep
    from practice_bench.suites import get_suite

    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt  # SIGTERM stops a sweep as Ctrl-C does, its workers with it

    previous = signal.signal(signal.SIGTERM, interrupt)
    display: SweepDisplay | None = None
    try:
        try:
            spec = get_suite(suite)
            game_names = None if games is None else parse_names(games, "games")
            method_names = parse_names(methods, "methods")
            chosen = list(spec.methods) if method_names == ["all"] else method_names
            spec = spec.with_overrides(
                matches,
                parse_method_options(method_option or [], chosen),
                parse_learner_options(learner_option or []),
            )
            plan = plan_sweep(
                spec, out, game_names, chosen, None if seeds is None else parse_seeds(seeds)
            )
            runner_backend = make_backend(backend, workers, address)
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
        display = SweepDisplay(plan)
        try:
            with display:
                summary = run_sweep(plan, runner_backend, display.on_progress, display.on_outcome)
        except ValueError as error:  # a Ray cluster that refused us once the sweep started
            raise fail(str(error)) from None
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
    console.print(
        f"{len(summary.completed)} runs written, {summary.skipped} already complete, "
        f"{len(summary.failed)} failed, under {out} ({summary.seconds:.1f} s)",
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
    replicates: Annotated[int, typer.Option(min=100, help="Bootstrap replicates.")] = 2000,
) -> None:
    """Scores per game x method with 95 % bootstrap CIs, and the paper's learning-curve figures."""
    from practice_bench.plots import default_window, plot_game
    from practice_bench.report import FORMATS, format_report, report_table
    from practice_bench.results import load_results, load_status

    if form not in FORMATS:
        raise fail(f"--format {form!r} is not allowed; choose one of {', '.join(FORMATS)}")
    try:
        results = load_results(results_dir)
        status = load_status(results_dir)
        table = report_table(results, replicates=replicates)
    except ValueError as error:
        raise fail(str(error)) from None
    typer.echo(format_report(table, form), nl=False)
    missing = status[status["status"] != "complete"]
    for row in missing.itertuples():
        detail = f": {row.error}" if row.error else ""
        typer.echo(
            f"note: {row.game}/{row.method}/seed_{row.seed} is {row.status}{detail}", err=True
        )
    if plots is not None:
        for game in sorted(results["game"].unique()):
            smoothing = window or default_window(results[results["game"] == game])
            for path in plot_game(
                results, game, [plots / f"{game}.png", plots / f"{game}.svg"], smoothing
            ):
                typer.echo(f"wrote {path}", err=True)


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


experiment = typer.Typer(
    help="Experiments beyond the sweeps (practice_bench/experiments/).", no_args_is_help=True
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
    from practice_bench.experiments.corridor_reward_maps import map_rewards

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
    from practice_bench.experiments.corridor_finals import print_finals

    try:
        lines = print_finals(results_dir, out, x, window, first, last)
    except ValueError as error:
        raise fail(str(error)) from None
    for line in lines:
        typer.echo(line)
