"""`practice-bench report` and `practice-bench results`: the report of a results directory, and
its packing."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .app import app, fail
from .parsing import (
    MAX_REPLICATES,
    parse_seeds,
)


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
