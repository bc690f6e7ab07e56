"""Verifying entries: their files, what they claim re-derived, every match replayed, and re-runs
of their runs, bit for bit.

``practice-bench leaderboard verify [ENTRY...] [--suite S] [--rerun K] [--seed S]`` checks every
entry given (default: every entry of every leaderboard): its files against its manifest, the
submission's files against the SHA-256 the entry recorded (regular files, no links), the suite's
digest against the shipped suite's, its runs against the suite's games x scoring seeds, each
complete run's metrics against its schedule's matches. It re-derives from the submission what
the entry claims (its division, its submission record, the method's digest, the sandbox it was
scored in, and its options and flags, from the method inspected afresh in the sandbox); with
``--replay`` it replays every match of every complete run from the actions the entry holds
(practice_bench/match_replay.py), so a forged return is caught without re-training (held-out
runs once their list is published; minutes an entry on the quick suite). With ``--rerun K`` it
re-runs K runs of each entry, drawn from fresh randomness (the seed of the draw is said;
``--seed`` repeats a draw), as they were scored (sandboxed), and compares their per-match
metrics bit for bit. On another machine (CPU model, instruction set or torch build)
bit-identity is not promised: float32 kernels of another vector width (AVX2 against AVX-512)
round differently in the last bits, so
the practice-reward statistics (float32 sums) are compared within RELATIVE_TOLERANCE there, and
everything else must still be identical — which holds for a while: the rounding moves the
parameters, and a long run eventually acts differently (a 640-match Pong run re-run on an AVX2
machine first differed at match 117 from its AVX-512 scoring). A difference found on another
machine is said to be that, not tampering; re-run where the entry was scored to decide. Any
failure names the entry, the file or run, and the first differing match.

Held-out runs (leaderboard/heldout.py) are checked against the leaderboard's commitment: the
entry's list hash must be the committed one and its held-out runs the suite's games x the
committed number of seeds; once the version closes and its list is published, the published
file must hash to the commitment.
"""

from __future__ import annotations

import random
import secrets
import shutil
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from practice_bench.backends import LocalBackend, RunLimits
from practice_bench.backends.sandbox import find_sandbox
from practice_bench.match_replay import ReplayMismatch, check_run, frame_actions
from practice_bench.results import read_metrics
from practice_bench.runner import Plan, run_sweep
from practice_bench.suites import get_suite, known_suites

from .entry import EntryError, board_folder, entry_folders, read_actions, read_entry, sha256
from .heldout import (
    HELD_OUT_COLUMN,
    HeldOutError,
    held_out_rows,
    published,
    read_commitment,
    scoring_rows,
)
from .machine import machine, same_machine
from .submission import LEADERBOARDS, SubmissionError, load_submission
from .versions import board_versions

RELATIVE_TOLERANCE = 1e-3  # on another machine, for ROUNDED columns; 1e-6 absolute near 0
ROUNDED = (
    "practice_reward_mean",
    "practice_reward_std",
    "practice_reward_min",
    "practice_reward_max",
)
COMPARED = (  # every per-match metric but the wall time
    "match",
    "match_return",
    "match_length",
    "match_env_steps",
    "practice_env_steps",
    "extra_matches",
    "env_steps",
    "practice_reward_mean",
    "practice_reward_std",
    "practice_reward_min",
    "practice_reward_max",
    "block",
)


@dataclass(frozen=True)
class Verified:
    entry: Path
    checks: tuple[str, ...]  # what was checked, one line each


def all_entries(root: Path = LEADERBOARDS, suite: str | None = None) -> list[Path]:
    names = [suite] if suite else list(known_suites())
    found = []
    for name in names:
        found += entry_folders(board_folder(root, get_suite(name)))
    return found


def unscored_versions(root: Path = LEADERBOARDS, suite: str | None = None) -> list[str]:
    """A line for each shipped suite whose current version's leaderboard has no entries while an
    older version's has: after a version bump, until the submissions are re-scored."""
    lines = []
    for name in [suite] if suite else list(known_suites()):
        shipped = get_suite(name)
        older = [v for v in board_versions(root, shipped.name) if v < shipped.version]
        if older and not entry_folders(board_folder(root, shipped)):
            lines.append(
                f"{shipped.name}-v{shipped.version} has no entries yet ({shipped.name}-v"
                f"{max(older)} holds version {max(older)}'s, which verify no longer checks): "
                "`practice-bench leaderboard rescore --all` scores the submissions on it"
            )
    return lines


def submissions_of(entry: Path) -> Path:
    """The submissions folder beside an entry's leaderboard: ``<root>/submissions``."""
    return Path(entry).resolve().parents[2] / "submissions"


def check_files(folder: Path) -> tuple[dict[str, Any], pd.DataFrame]:
    """An entry's record and metrics after every check but re-running (module docstring)."""
    record_, all_metrics = read_entry(folder)
    metrics = scoring_rows(all_metrics)
    name = folder.name
    submissions = submissions_of(folder)
    if record_.get("entry") != name:
        raise EntryError(f"entry {name}: entry.json names {record_.get('entry')!r}")
    submitted = submissions / name
    if not submitted.is_dir():
        raise EntryError(f"entry {name}: its submission {submitted} is missing")
    files = record_["submission"]["files"]
    for file, digest in files.items():
        path = submitted / file
        if path.is_symlink():
            raise EntryError(
                f"entry {name}: {path} is a symbolic link; a submission's files are its own"
            )
        if not path.is_file() or sha256(path) != digest:
            raise EntryError(
                f"entry {name}: {path} is not the file scored (its SHA-256 differs from "
                "entry.json's); score the submission again"
            )
    extra = sorted(p.name for p in submitted.iterdir() if p.name not in files)
    if extra:
        raise EntryError(
            f"entry {name}: {submitted} holds files the entry was not scored with: {extra}"
        )
    identity = record_["suite"]
    suite = get_suite(record_.get("suite_source", identity["name"]))
    if suite.identity() != identity:
        raise EntryError(
            f"entry {name}: scored on suite {identity}, not on the shipped {suite.identity()}"
        )
    runs = {(run["game"], run["seed"]): run for run in record_["runs"]}
    wanted = {(game, seed) for game in suite.games for seed in suite.seeds}
    if set(runs) != wanted:
        raise EntryError(
            f"entry {name}: its runs {sorted(runs)} are not the suite's {sorted(wanted)}"
        )
    for (game, seed), run in sorted(runs.items()):
        rows = metrics[(metrics["game"] == game) & (metrics["seed"] == seed)]
        expected = suite.games[game].schedule.matches if run["outcome"] == "complete" else 0
        if len(rows) != expected:
            raise EntryError(
                f"entry {name}: run {game} seed {seed} ({run['outcome']}) has {len(rows)} "
                f"matches in metrics.parquet, not {expected}"
            )
    _check_held_out(folder, record_, all_metrics, suite)
    return record_, all_metrics


def _check_held_out(
    folder: Path, record_: dict[str, Any], metrics: pd.DataFrame, suite: Any
) -> None:
    """The entry's held-out runs against the leaderboard's commitment (module docstring)."""
    name, board = folder.name, Path(folder).parent.parent
    held = record_.get("held_out")
    if held is None:
        if HELD_OUT_COLUMN in metrics and bool(metrics[HELD_OUT_COLUMN].any()):
            raise EntryError(f"entry {name}: metrics.parquet has held-out rows, entry.json none")
        return
    try:
        committed = read_commitment(board)
    except HeldOutError as error:
        raise EntryError(f"entry {name}: {error}") from None
    if committed is None or held["sha256"] != committed["sha256"]:
        where = board / "held-out.json"
        raise EntryError(
            f"entry {name}: its held-out runs were scored on the list with SHA-256 "
            f"{held['sha256']}, not on the one {where} commits to "
            f"({committed['sha256'] if committed else 'none'})"
        )
    runs = {(run["game"], run["index"]): run for run in held["runs"]}
    wanted = {(game, index) for game in suite.games for index in range(committed["seeds"])}
    if set(runs) != wanted:
        raise EntryError(
            f"entry {name}: its held-out runs {sorted(runs)} are not the suite's games x the "
            f"{committed['seeds']} committed seeds"
        )
    rows = held_out_rows(metrics)
    for (game, index), run in sorted(runs.items()):
        count = int(((rows["game"] == game) & (rows["seed"] == index)).sum())
        expected = suite.games[game].schedule.matches if run["outcome"] == "complete" else 0
        if count != expected:
            raise EntryError(
                f"entry {name}: held-out run {game} #{index} ({run['outcome']}) has {count} "
                f"matches in metrics.parquet, not {expected}"
            )


def check_board(board: Path) -> list[str]:
    """The leaderboard's own files: a published held-out list must hash to the commitment."""
    try:
        held = published(board)
    except HeldOutError as error:
        raise EntryError(str(error)) from None
    if held is None:
        return []
    return [f"the published held-out list matches its committed SHA-256 ({len(held.seeds)} seeds)"]


def first_difference(
    mine: pd.DataFrame, theirs: pd.DataFrame, tolerance: float = 0.0
) -> str | None:
    """The first match and metric where two runs differ, or None; with ``tolerance``, the
    ROUNDED columns may differ by that much relative (1e-6 absolute)."""
    if len(mine) != len(theirs):
        return f"{len(theirs)} matches where the entry has {len(mine)}"
    for column in COMPARED:
        left = mine[column].to_numpy(dtype=float)
        right = theirs[column].to_numpy(dtype=float)
        if tolerance and column in ROUNDED:
            same = np.isclose(left, right, rtol=tolerance, atol=1e-6, equal_nan=True)
        else:
            same = (left == right) | (np.isnan(left) & np.isnan(right))
        if not same.all():
            row = int(np.flatnonzero(~same)[0])
            return (
                f"match {int(mine['match'].iloc[row])}: {column} is {float(right[row])!r}, the "
                f"entry has {float(left[row])!r}"
            )
    return None


def _jobs_of(record_: dict[str, Any], submission: Any, suite: Any, options: Any, runs: Any) -> Any:
    """The jobs the entry's runs were (game, seed) -> Job, as scoring makes them."""
    from .scoring import make_jobs

    limits = {(run["game"], run["seed"]): run["timeout_s"] for run in runs}
    memory = record_["limits"]["memory_gib"]
    jobs = {}
    for game, seed in sorted(limits):
        (job,) = make_jobs(
            submission,
            suite,
            options,
            lambda g, s: RunLimits(limits[(g, s)], memory),
            (seed,),
            [game],
        )
        jobs[(game, seed)] = job
    return jobs


def rederive(
    folder: Path, record_: dict[str, Any], inspect_method: bool = False
) -> tuple[dict[str, Any] | None, list[str]]:
    """What the entry claims, re-derived from its submission (module docstring), and the checks
    made: its options and flags from the method inspected afresh in the sandbox, where there is
    one (``inspect_method`` needs them: a replay or a re-run uses them); else said. EntryError
    names the first claim that differs."""
    from .scoring import inspect

    name = folder.name
    try:
        submission = load_submission(submissions_of(folder) / name)
    except SubmissionError as error:
        raise EntryError(f"entry {name}: its submission no longer loads: {error}") from None
    claims = {
        "division": (record_.get("division"), submission.division),
        "submission": (record_.get("submission"), submission.to_dict()),
        "method_source": (
            (record_.get("method_source") or {}).get("sha256"),
            submission.source().sha256,
        ),
    }
    for claim, (said, derived) in claims.items():
        if said != derived:
            raise EntryError(
                f"entry {name}: entry.json's {claim} is not what its submission gives "
                f"({str(said)[:120]} against {str(derived)[:120]})"
            )
    if record_.get("sandboxed") is not True:
        raise EntryError(
            f"entry {name}: scored without a sandbox ({record_.get('sandbox')}); a published "
            "entry is scored sandboxed"
        )
    checks = ["division, submission, method digest and sandbox re-derived"]
    sandbox, note = find_sandbox()
    if sandbox is None:
        if inspect_method:
            raise EntryError(f"entry {name}: cannot re-derive its options and flags: {note}")
        return None, [*checks, f"options and flags not re-derived ({note})"]
    suite = get_suite(record_.get("suite_source", record_["suite"]["name"]))
    inspected = inspect(submission, suite, sandbox)
    if inspected["options"] != record_.get("options"):
        raise EntryError(
            f"entry {name}: entry.json's options are not what its method resolves now "
            f"({str(record_.get('options'))[:160]} against {str(inspected['options'])[:160]})"
        )
    flags = {k: inspected[k] for k in ("practises", "plays_extra_matches")}
    if "method_flags" in record_ and record_["method_flags"] != flags:
        raise EntryError(f"entry {name}: entry.json's method flags are not the method's {flags}")
    checks.append("options and flags re-derived from the method inspected in the sandbox")
    return {**inspected, "submission": submission, "suite": suite}, checks


def replay_entry(
    folder: Path, record_: dict[str, Any], metrics: pd.DataFrame, derived: dict[str, Any]
) -> list[str]:
    """Replay every match of every complete run from the entry's recorded actions; the checks
    made. EntryError names the first run whose records the replay does not reproduce."""
    name = folder.name
    actions = read_actions(folder)
    complete = [run for run in record_["runs"] if run["outcome"] == "complete"]
    if actions is None:
        if not complete:
            return ["no complete run to replay"]
        raise EntryError(
            f"entry {name}: holds no recorded actions (scored before every match was "
            "replayed); score it again"
        )
    held = published(Path(folder).parent.parent)
    groups: list[tuple[bool, list[dict[str, Any]], tuple[int, ...] | None]] = [
        (False, record_["runs"], None)
    ]
    if "held_out" in record_ and held is not None:
        groups.append((True, record_["held_out"]["runs"], held.seeds))
    steps = seconds = 0.0
    replayed = 0
    for held_out, runs, seeds in groups:
        runs = [
            {**run, "seed": seeds[run["index"]] if seeds is not None else run["seed"]}
            for run in runs
        ]
        jobs = _jobs_of(record_, derived["submission"], derived["suite"], record_["options"], runs)
        rows = held_out_rows(metrics) if held_out else scoring_rows(metrics)
        table = actions
        if HELD_OUT_COLUMN in table:
            table = table[table[HELD_OUT_COLUMN] == held_out]
        for run in runs:
            if run["outcome"] != "complete":
                continue
            game, seed = run["game"], run["seed"]
            key = run["index"] if held_out else seed
            mine = rows[(rows["game"] == game) & (rows["seed"] == key)]
            streams = frame_actions(table[(table["game"] == game) & (table["seed"] == key)])
            try:
                facts = check_run(
                    jobs[(game, seed)].config,
                    derived["practises"],
                    derived["plays_extra_matches"],
                    streams,
                    mine.to_dict("records"),
                )
            except ReplayMismatch as mismatch:
                which = f"held-out #{key}" if held_out else f"seed {seed}"
                raise EntryError(f"entry {name}: {game} {which} is tampered: {mismatch}") from None
            steps += facts["steps"]
            seconds += facts["seconds"]
            replayed += 1
    found = [f"replayed every match of {replayed} runs ({steps:,.0f} steps, {seconds:.1f} s)"]
    if "held_out" in record_ and held is None:
        found.append("held-out runs are replayed once their list is published")
    return found


def rerun(
    folder: Path,
    record_: dict[str, Any],
    metrics: pd.DataFrame,
    count: int,
    seed: int,
    say: Callable[[str], None],
    derived: dict[str, Any] | None = None,
) -> list[str]:
    """Re-run ``count`` runs of the entry drawn with ``seed``; the checks made (raises on a
    difference)."""
    from .scoring import cache_folder, inspect

    name = folder.name
    sandbox, note = find_sandbox()
    if sandbox is None:
        raise EntryError(f"entry {name}: re-running needs the sandbox it was scored in: {note}")
    if derived is None:
        submission = load_submission(submissions_of(folder) / name)
        suite = get_suite(record_.get("suite_source", record_["suite"]["name"]))
        derived = {
            **inspect(submission, suite, sandbox),
            "submission": submission,
            "suite": suite,
        }
    submission, suite = derived["submission"], derived["suite"]
    complete = sorted(
        (run["game"], run["seed"]) for run in record_["runs"] if run["outcome"] == "complete"
    )
    drawn = random.Random(seed).sample(complete, min(count, len(complete)))
    here = machine()
    identical = same_machine(record_["machine"], here)
    tolerance = 0.0 if identical else RELATIVE_TOLERANCE
    if not identical:
        say(
            f"note: entry {name} was scored on {record_['machine']['cpu_model']} "
            f"({record_['machine']['torch']}); on this machine bit-identity is not promised, "
            f"so the practice-reward statistics are compared within a relative "
            f"{RELATIVE_TOLERANCE:g} and the rest must be identical"
        )
    runs = [run for run in record_["runs"] if (run["game"], run["seed"]) in drawn]
    jobs = _jobs_of(record_, submission, suite, record_["options"], runs)
    checks = []
    out = cache_folder("verify", name)
    shutil.rmtree(out, ignore_errors=True)  # an earlier verify's, stopped half-way
    try:
        from .scoring import replay_check

        plan = Plan(suite, out, tuple(jobs[key] for key in drawn), (), ())
        run_sweep(plan, LocalBackend(1, sandbox=sandbox), check=replay_check(derived))
        for game, run_seed in drawn:
            folder_ = out / jobs[(game, run_seed)].run_id
            if not (folder_ / "complete.json").is_file():
                raise EntryError(f"entry {name}: re-running {game} seed {run_seed} failed")
            again = read_metrics(folder_)
            stored = metrics[(metrics["game"] == game) & (metrics["seed"] == run_seed)]
            difference = first_difference(stored.reset_index(drop=True), again, tolerance)
            if difference is not None:
                why = (
                    ""
                    if identical
                    else f" — on {here['cpu_model']} ({here.get('torch_capability')}), not the "
                    f"{record_['machine']['cpu_model']} "
                    f"({record_['machine'].get('torch_capability')}) it was scored on: float32 "
                    "rounding differs between the two and long runs part ways, so this is not "
                    "evidence of tampering; re-run on a machine like the scorer's to decide"
                )
                raise EntryError(
                    f"entry {name}: re-run of {game} seed {run_seed} differs: {difference}{why}"
                )
            how = "bit for bit" if identical else f"within {RELATIVE_TOLERANCE:g}"
            checks.append(f"re-ran {game} seed {run_seed}: {len(again)} matches identical {how}")
    finally:
        shutil.rmtree(out, ignore_errors=True)
    return checks


def draw_seed() -> int:
    """A fresh seed for the draw of the runs ``verify --rerun`` re-runs: nobody can know it
    before (the command says it, and ``--seed`` repeats it)."""
    return secrets.randbelow(2**32)


def verify(
    folders: Sequence[Path],
    reruns: int = 0,
    seed: int | None = None,
    say: Callable[[str], None] = print,
    replay: bool = False,
    claims: bool = True,
) -> list[Verified]:
    """Check each entry (module docstring); EntryError at the first that fails. ``claims``
    re-derives what each entry claims (False: its files alone; the tests' made-up entries),
    ``replay`` also replays every match of every run (minutes an entry on the quick suite)."""
    verified = []
    boards: dict[Path, list[str]] = {}
    if reruns and seed is None:
        seed = draw_seed()
        say(f"re-running {reruns} runs of each entry, drawn with seed {seed} (--seed repeats)")
    for folder in folders:
        board = Path(folder).resolve().parent.parent
        if board not in boards:
            boards[board] = check_board(board)
        record_, metrics = check_files(folder)
        checks = [
            "files match the manifest",
            "the submission's files match the entry's SHA-256",
            "the suite's digest is the shipped suite's",
            "runs are the suite's games x scoring seeds",
        ]
        if "held_out" in record_:
            checks.append("held-out runs were scored on the committed list")
        checks += boards[board]
        derived = None
        if claims or replay or reruns:
            derived, said = rederive(folder, record_, inspect_method=replay or reruns > 0)
            checks += said
        if replay:
            assert derived is not None
            checks += replay_entry(folder, record_, metrics, derived)
        if reruns:
            assert seed is not None
            checks += rerun(folder, record_, scoring_rows(metrics), reruns, seed, say, derived)
        verified.append(Verified(folder, tuple(checks)))
    return verified
