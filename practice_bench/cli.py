"""The `practice-bench` command line."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated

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


def fail(message: str) -> typer.Exit:
    """Print a clear error (no traceback) and return the exit to raise."""
    console.print(f"[bold red]error:[/] {message}", highlight=False)
    return typer.Exit(code=2)


@app.command("list")
def list_command() -> None:
    """Show the registered games and practice methods (and, once they exist, suites)."""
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


@app.command("run")
def run_command(
    games: Annotated[str, typer.Option(help="Comma-separated games, e.g. corridor.")],
    methods: Annotated[
        str, typer.Option(help="Comma-separated practice methods, e.g. meta_gradient,match_only.")
    ],
    out: Annotated[Path, typer.Option(help="Results directory (one folder per run).")],
    seeds: Annotated[str, typer.Option(help='Seeds: "0-4", "0,3,5" or "7".')] = "0",
    matches: Annotated[
        int | None, typer.Option(min=1, help="Matches per run (default: the game's schedule).")
    ] = None,
    method_option: Annotated[
        list[str] | None,
        typer.Option(help="METHOD.NAME=VALUE, e.g. meta_gradient.match_samples=previous."),
    ] = None,
    learner_option: Annotated[
        list[str] | None,
        typer.Option(help="NAME=VALUE of the learner's settings, e.g. entropy_coefficient=0.01."),
    ] = None,
) -> None:
    """Run games x methods x seeds on each game's schedule; write each run's config and metrics."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

    from practice_bench.runner import (
        execute,
        expand_runs,
        is_done,
        parse_learner_options,
        parse_method_options,
        parse_names,
        parse_seeds,
    )

    try:
        method_names = parse_names(methods, "methods")
        configs = expand_runs(
            parse_names(games, "games"),
            method_names,
            parse_seeds(seeds),
            matches,
            parse_method_options(method_option or [], method_names),
            parse_learner_options(learner_option or []),
        )
        todo = [config for config in configs if not is_done(config, out)]
    except ValueError as error:
        raise fail(str(error)) from None
    total = sum(config.schedule.matches for config in todo)
    columns = (*Progress.get_default_columns()[:1], BarColumn(), MofNCompleteColumn())
    with Progress(*columns, TimeRemainingColumn(), console=console) as progress:
        task = progress.add_task("matches", total=total)
        for config in todo:
            game = config.schedule.match_env.game
            progress.update(task, description=f"{game} {config.method} seed {config.seed}")
            execute(config, out, lambda _: progress.advance(task))
    skipped = len(configs) - len(todo)
    console.print(f"{len(todo)} runs written, {skipped} already complete, under {out}")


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


def main() -> None:  # pragma: no cover - the console script calls app directly
    app()
