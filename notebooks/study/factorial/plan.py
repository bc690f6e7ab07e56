"""Issue 38's pre-registered factorial (docs/study/factorial.md): its tuning, its runs and its
verdict, each step resumable.

    python notebooks/study/factorial/plan.py tune [GAME]      # seeds 100-102, every setting
    python notebooks/study/factorial/plan.py tuned            # the tuning table and choices
    python notebooks/study/factorial/plan.py run [GAME]       # seeds 200-209, the chosen settings
    python notebooks/study/factorial/plan.py verdict          # the criterion, cell by cell
    python notebooks/study/factorial/plan.py report           # all of it, as summary.md here

`--workers N` (tune, run) sets each setting's runs at once, by default one per core; `--jobs N`
runs N labelled settings at once (by default one), so that a setting's last seed does not leave
a core idle: `--jobs 2 --workers 1` keeps both cores of a 2-core machine busy.

Every step is `practice-bench run` on the repro suite, one results folder per labelled setting,
`tuning/GAME/LEARNER/LABEL` and `runs/GAME/LEARNER/LABEL` beside this file (LEARNER names the
suite variant its learner options make: match_only's learning rates, practice_value_head). A
folder is packed (`practice-bench results pack`) as soon as its seeds are complete, so it can be
committed at once, and a packed folder is skipped on the next call; the harness resumes what an
unpacked one misses, so a step stopped half-way goes on where it was. `run` refuses until every
setting of `tune` is complete on its seeds, and reads the choices from the tuning runs themselves
(the best mean AUC by matches, ties to the lower step size).
"""

from __future__ import annotations

import functools
import json
import subprocess
import sys
import threading
from collections.abc import Mapping, Sequence
from concurrent.futures import FIRST_EXCEPTION, ThreadPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

HERE = Path(__file__).parent
GAMES = ("pong", "pacman")
TUNING_SEEDS = "100-102"
SEEDS = "200-209"
# Where each setting's output goes when settings run side by side (ignored by git).
LOGS = "logs"
# What `report` writes: not report.md, which names a results directory's `practice-bench report`.
SUMMARY = "summary.md"
THRESHOLD = 0.75  # P(improvement) the criterion asks for, beside the interval above 0.5
# The repro suite's learning rates (REPRO_LEARNER_OPTIONS) and match_only's sweep around them.
LEARNING_RATES: Mapping[str, tuple[float, ...]] = {
    "pong": (0.001, 0.0014, 0.002),
    "pacman": (0.0014, 0.002, 0.0028),
}
ETA_STEPS = (0.00023, 0.0007, 0.0021)  # meta_gradient's learning_rate: η's step size
PREDICTOR_STEPS = (0.0003, 0.001, 0.003)  # reward_prediction's learning_rate
# What each method's swept learning_rate is, as the tuning table names it.
SWEPT_NAMES = {"meta_gradient": "η step", "reward_prediction": "predictor step"}


@dataclass(frozen=True)
class Cell:
    """A method with options (``swept``: the option whose values tuning tries, if any)."""

    label: str
    method: str
    options: Mapping[str, Any] = field(default_factory=dict)
    learner: Mapping[str, Any] = field(default_factory=dict)
    swept: tuple[str, tuple[float, ...]] | None = None


CELLS = (
    Cell(
        "mg_s1_full",
        "meta_gradient",
        {"reward_scale": 1.0, "objective": "full"},
        swept=("learning_rate", ETA_STEPS),
    ),
    Cell(
        "mg_s1_policy",
        "meta_gradient",
        {"reward_scale": 1.0, "objective": "policy"},
        swept=("learning_rate", ETA_STEPS),
    ),
    Cell(
        "mg_s001_full",
        "meta_gradient",
        {"reward_scale": 0.01, "objective": "full"},
        swept=("learning_rate", ETA_STEPS),
    ),
    Cell(
        "mg_s001_policy",
        "meta_gradient",
        {"reward_scale": 0.01, "objective": "policy"},
        swept=("learning_rate", ETA_STEPS),
    ),
    Cell(
        "mg_s001_vhead",
        "meta_gradient",
        {"reward_scale": 0.01, "objective": "full"},
        {"practice_value_head": True},
        swept=("learning_rate", ETA_STEPS),
    ),
    Cell("match_only", "match_only"),
    Cell("rr_s1", "random_reward", {"reward_scale": 1.0}),
    Cell("rr_s001", "random_reward", {"reward_scale": 0.01}),
    Cell("zero_reward", "zero_reward"),
    Cell(
        "rp_std",
        "reward_prediction",
        {"targets": "standardised"},
        swept=("learning_rate", PREDICTOR_STEPS),
    ),
)
PRIMARY = "mg_s1_full"
# Each meta_gradient cell's controls: match_only, zero_reward and its scale's random twin.
CONTROLS = {
    cell.label: (
        "match_only",
        "zero_reward",
        "rr_s1" if cell.options["reward_scale"] == 1 else "rr_s001",
    )
    for cell in CELLS
    if cell.method == "meta_gradient"
}
# Reported with the same rule but outside the criterion: the paper's Question 3 baseline.
REPORTED = {"rp_std": ("match_only",)}


def learner_name(learner: Mapping[str, Any]) -> str:
    """The name of the suite variant that ``learner``'s options make."""
    return "_".join(f"{key}={value}" for key, value in sorted(learner.items())) or "plain"


def folder(root: str, game: str, learner: Mapping[str, Any], label: str) -> Path:
    """The results folder of one labelled setting on one suite variant."""
    return HERE / root / game / learner_name(learner) / label


def command(
    game: str,
    seeds: str,
    out: Path,
    method: str,
    label: str,
    options: Mapping[str, Any],
    learner: Mapping[str, Any],
    workers: str = "",
) -> list[str]:
    """The `practice-bench run` of one labelled variant on one suite variant (``workers``: its
    runs at once, else the command's default, one per core)."""
    made = [str(Path(sys.executable).parent / "practice-bench"), "run", "--suite", "repro"]
    made += ["--games", game, "--methods", method, "--seeds", seeds, "--out", str(out)]
    if workers:
        made += ["--workers", workers]
    for key, value in sorted(learner.items()):
        made += ["--learner-option", f"{key}={json.dumps(value)}"]
    if options:
        made += ["--label", label]
        for key, value in sorted(options.items()):
            made += ["--method-option", f"{method}.{key}={json.dumps(value)}"]
    return made


def tuning_steps(game: str) -> list[tuple[Cell, str, Mapping[str, Any], Mapping[str, Any]]]:
    """(cell, label, method options, learner options) of every tuning run set on ``game``."""
    steps: list[tuple[Cell, str, Mapping[str, Any], Mapping[str, Any]]] = []
    for rate in LEARNING_RATES[game]:
        steps.append((CELLS[5], f"match_only_lr{rate:g}", {}, {"learning_rate": rate}))
    for cell in CELLS:
        if cell.swept is None:
            continue
        name, values = cell.swept
        for value in values:
            options = {**cell.options, name: value}
            steps.append((cell, f"{cell.label}_{name}{value:g}", options, dict(cell.learner)))
    return steps


def say(line: str) -> None:
    """One whole line at once: settings running side by side must not interleave theirs."""
    sys.stdout.write(line + "\n")
    sys.stdout.flush()


def run_one(made: list[str], to_log: bool = False) -> None:
    """One command, unless its results folder is packed already; then pack that folder.
    ``to_log``: its output goes to a file of its own under LOGS (settings side by side would
    mix their progress lines on one terminal), named on the terminal."""
    from practice_bench.results import is_packed

    out = Path(made[made.index("--out") + 1])
    if out.is_dir() and is_packed(out):
        say(f"packed already: {out.relative_to(HERE)}")
        return
    if not to_log:
        say("$ " + " ".join(made[1:]))
        subprocess.run(made, check=True)
    else:
        log = HERE / LOGS / ("-".join(out.relative_to(HERE).parts) + ".log")
        log.parent.mkdir(parents=True, exist_ok=True)
        say(f"$ {' '.join(made[1:])}  (its output: {log.relative_to(HERE)})")
        with log.open("a") as written:
            subprocess.run(made, check=True, stdout=written, stderr=subprocess.STDOUT)
    subprocess.run([made[0], "results", "pack", str(out)], check=True)


def run_all(commands: Sequence[list[str]], jobs: int = 1) -> None:
    """Every command through run_one, ``jobs`` of them at once (each its own process tree, so
    threads are enough to wait on them), in order; the first failure stops the rest: no
    command starts after it, and it is raised once those running have ended."""
    if jobs < 1:
        raise SystemExit(f"--jobs must be at least 1, not {jobs}")
    if jobs == 1:
        for made in commands:
            run_one(made)
        return
    stopped = threading.Event()

    def run_unless_stopped(made: list[str]) -> None:
        # A thread freed by a failure would otherwise take the next command before the
        # failure is seen.
        if stopped.is_set():
            return
        try:
            run_one(made, to_log=True)
        except BaseException:
            stopped.set()
            raise

    with ThreadPoolExecutor(jobs) as pool:
        running = [pool.submit(run_unless_stopped, made) for made in commands]
        done, _ = wait(running, return_when=FIRST_EXCEPTION)
        failed = [future for future in running if future in done and future.exception()]
        if failed:
            pool.shutdown(wait=True, cancel_futures=True)
            raise failed[0].exception()  # type: ignore[misc]


def auc_means(root: str, game: str) -> dict[tuple[str, str], tuple[float, int]]:
    """(suite variant, label) -> (mean AUC by matches over its complete seeds, those seeds)."""
    from practice_bench.report import run_scores
    from practice_bench.results import load_results

    means = {}
    base = HERE / root / game
    for setting in sorted(base.glob("*/*")) if base.exists() else []:
        scores = run_scores(load_results(setting))
        for label, rows in scores.groupby("method"):
            means[setting.parent.name, str(label)] = (float(rows["auc"].mean()), len(rows))
    return means


def choices(game: str) -> dict[str, tuple[Mapping[str, Any], Mapping[str, Any]]]:
    """Each cell's chosen (method options, learner options) on ``game``, from the tuning runs:
    every setting complete on the three seeds, the best mean AUC by matches, ties to the lower
    step. match_only's learning rate is every cell's."""
    means = auc_means("tuning", game)

    def score(learner: Mapping[str, Any], label: str) -> float:
        found = means.get((learner_name(learner), label))
        if found is None or found[1] < 3:
            raise SystemExit(
                f"{game}: tuning of {label} is not complete; run `plan.py tune {game}`"
            )
        return found[0]

    rates = LEARNING_RATES[game]
    rate = max(rates, key=lambda r: (score({"learning_rate": r}, "match_only"), -r))
    chosen: dict[str, tuple[Mapping[str, Any], Mapping[str, Any]]] = {}
    for cell in CELLS:
        learner = {"learning_rate": rate, **cell.learner}
        if cell.swept is None:
            chosen[cell.label] = (dict(cell.options), learner)
            continue
        name, values = cell.swept

        def cell_score(value: float, cell: Cell = cell, name: str = name) -> tuple[float, float]:
            return score(dict(cell.learner), f"{cell.label}_{name}{value:g}"), -value

        best = max(values, key=cell_score)
        chosen[cell.label] = ({**cell.options, name: best}, learner)
    return chosen


def take_option(argv: list[str], name: str) -> tuple[list[str], int | None]:
    """``argv`` without ``name`` and its integer value, and that value (None: not given)."""
    if name not in argv:
        return argv, None
    at = argv.index(name)
    given = argv[at + 1] if at + 1 < len(argv) else None
    try:
        value = int(given or "")
    except ValueError:
        said = "no value" if given is None else f"got {given!r}"
        raise SystemExit(f"{name} takes a whole number of at least 1; {said}") from None
    if value < 1:
        raise SystemExit(f"{name} takes a whole number of at least 1; got {value}")
    return argv[:at] + argv[at + 2 :], value


def main(argv: list[str]) -> int:
    argv, given_workers = take_option(argv, "--workers")
    workers = "" if given_workers is None else str(given_workers)
    argv, given_jobs = take_option(argv, "--jobs")
    jobs = 1 if given_jobs is None else given_jobs
    step = argv[0] if argv else ""
    games = argv[1:] or list(GAMES)
    if step == "tune":
        run_all(
            [
                command(
                    game,
                    TUNING_SEEDS,
                    folder("tuning", game, learner, label),
                    "match_only" if cell.label == "match_only" else cell.method,
                    label,
                    options,
                    learner,
                    workers,
                )
                for game in games
                for cell, label, options, learner in tuning_steps(game)
            ],
            jobs,
        )
    elif step == "tuned":
        for game in games:
            for (variant, label), (mean, seeds) in sorted(auc_means("tuning", game).items()):
                print(f"{game}\t{variant}\t{label}\t{mean:.3f}\t{seeds} seeds")
            print(
                json.dumps(
                    {label: list(map(dict, pair)) for label, pair in choices(game).items()},
                    indent=1,
                    sort_keys=True,
                )
            )
    elif step == "run":
        run_all(
            [
                command(
                    game,
                    SEEDS,
                    folder("runs", game, learner, cell.label),
                    cell.method,
                    cell.label,
                    options,
                    learner,
                    workers,
                )
                for game in games
                for cell in CELLS
                for options, learner in [choices(game)[cell.label]]
            ],
            jobs,
        )
    elif step == "verdict":
        print(verdict())
    elif step == "report":
        made = report()
        (HERE / SUMMARY).write_text(made)
        print(made, end="")
    else:
        print(__doc__, file=sys.stderr)
        return 2
    return 0


@functools.cache  # report() reads it twice a game: for the table and for the verdict
def cell_scores(game: str) -> dict[str, Any]:
    """Each cell's runs on seeds 200-209 of ``game`` so far (label -> its run_scores rows)."""
    from practice_bench.report import run_scores
    from practice_bench.results import load_results

    base = HERE / "runs" / game
    found: dict[str, Any] = {}
    for setting in sorted(base.glob("*/*")) if base.exists() else []:
        for label, rows in run_scores(load_results(setting)).groupby("method"):
            if str(label) in found:  # a cell run on two learner variants: which one counts?
                raise SystemExit(f"{game}: {label} has runs in two folders; {setting} is one")
            found[str(label)] = rows
    return found


def verdict_rows(game: str, auc: Mapping[str, Sequence[float]]) -> list[str]:
    """The criterion's Markdown rows for ``game`` from each cell's AUCs by matches: a verdict
    only where the cell and its control both have every seed, else how many they have."""
    from practice_bench.bootstrap import probability_of_improvement

    first, last = map(int, SEEDS.split("-"))
    seeds = last - first + 1
    lines = []
    for cell, controls in {**CONTROLS, **REPORTED}.items():
        met: list[bool | None] = []
        for control in controls:
            got = [len(auc.get(cell, ())), len(auc.get(control, ()))]
            if not all(got):
                met.append(None)
                lines.append(f"| {game} | {cell} | {control} | not run yet | — |")
                continue
            estimate = probability_of_improvement([auc[cell]], [auc[control]])
            whole = got == [seeds, seeds]
            beats = estimate.value >= THRESHOLD and estimate.low > 0.5
            met.append(beats if whole else None)
            said = ("yes" if beats else "no") if whole else f"not yet: {seeds} seeds each needed"
            lines.append(
                f"| {game} | {cell}{' (primary)' if cell == PRIMARY else ''} | {control} | "
                f"{estimate.value:.3f} [{estimate.low:.3f}, {estimate.high:.3f}] "
                f"({got[0]} against {got[1]} seeds) | {said} |"
            )
        if cell in REPORTED:
            continue
        # Not met as soon as one control is not beaten on all seeds; met only when all three are.
        if False in met:
            overall = "not met"
        elif None in met:
            overall = "not complete"
        else:
            overall = "met"
        lines.append(f"| {game} | {cell} | **all three** | | **{overall}** |")
    return lines


def verdict() -> str:
    """The pre-registered criterion, per game and meta_gradient cell, and rp_std against
    match_only by the same rule, as Markdown."""
    lines = [
        "| game | cell | control | P(cell > control) [95 % CI] | beats it |",
        "| --- | --- | --- | --- | --- |",
    ]
    for game in GAMES:
        found = cell_scores(game)
        if found:
            auc = {label: rows["auc"].to_numpy(dtype=float) for label, rows in found.items()}
            lines += verdict_rows(game, auc)
    return "\n".join(lines)


def tuning_table(game: str) -> str:
    """Markdown: every tuning setting on ``game``, its seeds run and mean AUC, the chosen marked
    (once the whole tuning is complete)."""
    means = auc_means("tuning", game)
    try:
        picked = choices(game)
    except SystemExit:  # not complete yet: nothing is chosen
        picked = {}
    lines = [
        "| cell | swept value | learner | seeds | mean AUC by matches | chosen |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for cell, label, options, learner in tuning_steps(game):
        # A setting without method options is stored under its method's name (no --label).
        mean, seeds = means.get((learner_name(learner), label if options else cell.method), (0, 0))
        if cell.swept is None:
            shown = f"learner's rate {learner['learning_rate']:g}"
            chosen = (
                bool(picked) and picked[cell.label][1]["learning_rate"] == learner["learning_rate"]
            )
        else:
            name = cell.swept[0]
            shown = f"{SWEPT_NAMES[cell.method]} {options[name]:g}"
            chosen = bool(picked) and picked[cell.label][0][name] == options[name]
        lines.append(
            f"| {cell.label} | {shown} | {learner_name(learner)} | {seeds} | "
            f"{f'{mean:.3f}' if seeds else '—'} | {'yes' if chosen else ''} |"
        )
    return "\n".join(lines)


def factorial_table(game: str) -> str:
    """Markdown: each cell's runs on seeds 200-209 so far, its mean AUC by matches with a 95 %
    bootstrap interval, and its mean final."""
    import numpy as np

    from practice_bench.bootstrap import batched_mean, stratified_bootstrap

    lines = [
        "| cell | method | seeds | mean AUC by matches [95 % CI] | mean final |",
        "| --- | --- | --- | --- | --- |",
    ]
    found = cell_scores(game)
    for cell in CELLS:
        rows = found.get(cell.label)
        if rows is None:
            lines.append(f"| {cell.label} | {cell.method} | 0 | not run yet | |")
            continue
        auc = rows["auc"].to_numpy(dtype=float)
        estimate = stratified_bootstrap([auc], batched_mean)
        lines.append(
            f"| {cell.label} | {cell.method} | {len(auc)} | {estimate.value:.3f} "
            f"[{estimate.low:.3f}, {estimate.high:.3f}] | {np.mean(rows['final']):.3f} |"
        )
    return "\n".join(lines)


CHOSEN_SAID = (
    "match_only sweeps the learner's learning rate; each meta_gradient cell sweeps η's step size "
    "and rp_std its predictor's, at the repro learner's rate. *Chosen* is filled in once every "
    "setting of the game is complete on its three seeds, and every cell then learns at the rate "
    "match_only chose."
)


def report() -> str:
    """The factorial so far, as Markdown: tuning, choices, the cells' scores and the verdict."""
    parts = [
        "The factorial's results so far, made by `python notebooks/study/factorial/plan.py report`",
        "from the runs beside it (the pre-registration: docs/study/factorial.md).",
    ]
    for game in GAMES:
        parts += ["", f"## {game}: tuning on seeds {TUNING_SEEDS}", "", CHOSEN_SAID]
        parts += ["", tuning_table(game)]
        parts += ["", f"## {game}: the factorial on seeds {SEEDS}", "", factorial_table(game)]
    parts += ["", "## The verdict", "", verdict()]
    return "\n".join(parts) + "\n"


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
