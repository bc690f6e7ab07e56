"""`practice-bench anchors`, `perf` and `demo`: the score anchors measured, speed against anchors
measured alongside, and a game shown."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from .app import app, console, fail
from .parsing import (
    SUITE_NAMES,
    parse_names,
)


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
        float,
        typer.Option(
            min=0.05,
            help="How long to measure, which each benchmark reads its own way: pong, pacman, "
            "corridor and meta_gradient_maths time each item for about this many seconds; "
            "a2c_speed's, match_update's and practice_update's rounds, meta_gradient_cost's PacMan "
            "rounds and the "
            "matches of corridor's, harness's, sandbox's and replay's runs grow with it; "
            "suite-cost plays this percent of every run's blocks (100: whole runs); lock, "
            "meta_gradient_memory, fresh_process and paper-cost ignore it.",
        ),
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
    table = Table(title=f"practice-bench perf (--seconds {seconds:g})")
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
