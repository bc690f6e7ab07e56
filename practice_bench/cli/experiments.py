"""`practice-bench experiment`: the studies' experiments beyond the sweeps, whose code is the
studies' own (notebooks/study/tools/), not the installed package's."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from .app import app, fail
from .parsing import (
    SUITE_NAMES,
    parse_learner_options,
    parse_seeds,
)

# The experiments' code is the studies' (notebooks/study/tools/), not the installed package's.
STUDY_TOOLS = Path(__file__).resolve().parents[2] / "notebooks" / "study" / "tools"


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
