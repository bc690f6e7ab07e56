"""Sweeps: a suite's games x methods x seeds planned into runs, run on a backend, stored.

The flow of ``practice-bench run``::

    plan = plan_sweep(suite, out, games, methods, seeds)   # validates everything, writes nothing
    summary = run_sweep(plan, LocalBackend(workers=2))     # or RayBackend(address)

:func:`plan_sweep` refuses a results directory of another suite (or version, or overrides),
skips complete runs (after checking their metrics files and that their config is the one it
would run now) and plans the rest: new runs, failed ones and unfinished ones, each from the
start. :func:`run_sweep` writes the suite record and each run's config.json, hands the runs to
the backend (practice_bench.backends), and stores each outcome as it arrives: metrics and
completion marker, or the error.
"""

from __future__ import annotations

import hashlib
import json
import re
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from practice_bench.backends import Backend, Job, Outcome, ProgressFn
from practice_bench.backends.limits import RunLimits
from practice_bench.provenance import library_versions
from practice_bench.results import (
    RUNS_FILE,
    SUITE_FILE,
    ResultsError,
    check_writable,
    clear_run,
    is_packed,
    mark_complete,
    mark_failed,
    read_config,
    read_metrics,
    read_suite_record,
    run_directory,
    run_folders,
    run_status,
    write_actions,
    write_config,
    write_metrics,
    write_suite_record,
)
from practice_bench.results_lock import results_lock
from practice_bench.suites import GameEntry, Suite, SuiteError
from practice_bench.threads import torch_threads

# --- one run's config ----------------------------------------------------------------------------

LABEL_PATTERN = re.compile(r"[A-Za-z0-9_.+=,\[\]-]{1,120}")
# Parts of config.json that do not make a run another run: the code and libraries that made it
# (a drift note), and the limits it ran under.
NOT_IDENTITY = ("versions", "limits")
# Parts that do make another run, but the same benchmark run of changed code or data:
# `--rerun-changed` runs them again.
CHANGEABLE = ("method_source", "env_files")


@dataclass(frozen=True)
class Variant:
    """A method as a sweep runs it: its registered name, its options over the suite's, and the
    label its runs are stored and reported under (the method's name when it has no options)."""

    method: str
    options: Mapping[str, Any] = field(default_factory=dict)
    label: str = ""

    def __post_init__(self) -> None:
        label = self.label or derived_label(self.method, self.options)
        if not LABEL_PATTERN.fullmatch(label):
            raise ValueError(
                f"label {label!r} is not allowed: 1-120 letters, digits and _ . + = , [ ] -"
                + ("; name the variant with --label" if not self.label else "")
            )
        object.__setattr__(self, "label", label)


def derived_label(method: str, options: Mapping[str, Any]) -> str:
    """``meta_gradient[learning_rate=0.001]`` for a method run with options of its own."""
    if not options:
        return method

    def plain(value: Any) -> str:
        return value if isinstance(value, str) else json.dumps(value, separators=(",", ":"))

    return f"{method}[{','.join(f'{k}={plain(v)}' for k, v in sorted(options.items()))}]"


def make_run_config(
    entry: GameEntry, method: str, seed: int, options: Mapping[str, Any] = {}
) -> Any:
    """The training.RunConfig of ``method`` on ``entry``'s game under ``seed``, with ``options``
    over the suite's options of the method.

    Raises ValueError naming an unknown method, learner or option.
    """
    from practice_bench.training import RunConfig

    return RunConfig(
        entry.schedule,
        method,
        seed,
        {**entry.method_options.get(method, {}), **(options or {})},
        entry.learner,
        dict(entry.learner_options),
    )


def recorded_config(
    config: Any, suite: Suite, label: str | None = None, limits: RunLimits | None = None
) -> dict[str, Any]:
    """The run's config as config.json records it: the resolved spec, its label, the suite, the
    env ids, the method's code, the torch threads, the limits and the versions."""
    from practice_bench.agents.methods.loading import method_source

    return record(
        config.to_dict(), suite, label or config.method, method_source(config.method), limits
    )


def record(
    config: Mapping[str, Any],
    suite: Suite,
    label: str,
    source: Any,
    limits: RunLimits | None = None,
) -> dict[str, Any]:
    """config.json of a run whose resolved config (RunConfig.to_dict()) is ``config`` and whose
    method's code is ``source`` (agents.methods.MethodSource)."""
    from practice_bench.games import get_game

    resolved = json.loads(json.dumps(config))  # tuples become lists, as read back
    schedule = resolved["schedule"]
    return {
        **resolved,
        "label": label,
        "game": get_game(schedule["match_env"]["game"]).name,
        "suite": suite.identity(),
        "env_versions": {
            "match_env": schedule["match_env"]["game"],
            "practice_env": schedule["practice_env"]["game"],
        },
        "env_files": {where: env_files(schedule[where]) for where in ("match_env", "practice_env")},
        "method_source": source.to_dict(),
        "torch_threads": torch_threads(),
        "limits": (limits or RunLimits()).to_dict(),
        "versions": library_versions(),
    }


def env_files(env: Mapping[str, Any]) -> dict[str, dict[str, str]]:
    """The files an env reads (PacMan's layout), each with its path and the SHA-256 of its
    content: a file edited after a run makes another run of it."""
    from practice_bench.games import get_game

    files = get_game(env["game"]).data_files(env["kwargs"])
    return {
        name: {"path": str(path), "sha256": hashlib.sha256(Path(path).read_bytes()).hexdigest()}
        for name, path in sorted(files.items())
    }


def _comparable(config: Mapping[str, Any], leave_out: Sequence[str] = ()) -> dict[str, Any]:
    skip = (*NOT_IDENTITY, *leave_out)
    return {key: value for key, value in config.items() if key not in skip}


def with_later_defaults(previous: Mapping[str, Any]) -> dict[str, Any]:
    """A recorded run config with the learner and method settings added since it was recorded
    filled in at their defaults: an option added later (whose default is the behaviour before
    it, as every new option's must be) does not make a complete run a different one."""
    import dataclasses

    from practice_bench.agents.learners import get_learner
    from practice_bench.agents.methods.registry import get_method

    filled = dict(previous)
    defaults: dict[str, dict[str, Any]] = {}
    try:
        spec = get_learner(previous["learner"])
        defaults["learner_options"] = spec.config_to_dict(spec.config())
        options = get_method(previous["method"]).Options
        defaults["method_options"] = json.loads(json.dumps(dataclasses.asdict(options())))
    except (KeyError, TypeError, ValueError):  # unknown now: compared as recorded
        return filled
    for key, known in defaults.items():
        recorded = previous.get(key)
        if isinstance(recorded, dict):
            filled[key] = {**{k: v for k, v in known.items() if k not in recorded}, **recorded}
    return filled


def _differences(old: Any, new: Any, prefix: str = "") -> list[str]:
    if isinstance(old, dict) and isinstance(new, dict):
        found = []
        for key in sorted(set(old) | set(new)):
            found += _differences(old.get(key), new.get(key), f"{prefix}{key}.")
        return found
    return [] if old == new else [f"{prefix.rstrip('.')}: {old!r} -> {new!r}"]


def _short_hashes(text: str) -> str:
    """``text`` with every hexadecimal digest in it cut to its first 12 digits."""
    return re.sub(r"\b([0-9a-f]{12})[0-9a-f]{12,}\b", r"\1…", text)


# --- planning ------------------------------------------------------------------------------------


def expected_steps(config: Mapping[str, Any]) -> int:
    """A rough size of a run, to order runs by: its matches, each one step plus, for a method that
    practises or plays extra matches, its practice budgets in env steps (an episode counted at
    the practice env's max_cycles)."""
    from practice_bench.agents.methods.registry import get_method
    from practice_bench.games import get_game

    schedule = config["schedule"]
    method = get_method(config["method"])
    if not (method.practises or method.plays_extra_matches):
        return int(schedule["matches"])
    practice_env = schedule["practice_env"]
    episode = get_game(practice_env["game"]).episode_steps(practice_env["kwargs"])
    practice = sum(
        budget["amount"] * (episode if budget["unit"] == "episodes" else 1)
        for budget in (schedule["practice_before"], schedule["practice_after"])
    )
    return int(schedule["matches"]) * (1 + practice)


@dataclass(frozen=True)
class Plan:
    suite: Suite
    out: Path
    jobs: tuple[Job, ...]  # to run: new, failed or unfinished
    complete: tuple[str, ...]  # run ids already complete, skipped
    retried: tuple[str, ...]  # run ids of jobs that failed or were left unfinished before
    # Complete runs made with other code or libraries, and what differs: kept, but worth a word.
    drifted: tuple[tuple[str, str], ...] = ()
    # Complete runs of a method whose code (or an env's data file) changed since, run again.
    rerun: tuple[tuple[str, str], ...] = ()

    @property
    def total(self) -> int:
        return len(self.jobs) + len(self.complete)


SHOWN_RUNS = 10  # runs an error or note names one by one before it gives only a count


def check_results_directory(out: Path, suite: Suite) -> None:
    """Refuse a results directory that holds another suite's results or a packed study, is not a
    directory or cannot be written."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ResultsError(f"--out {str(out)!r} is a file, not a results directory")
    check_writable(out, "--out")
    if not out.exists():
        return
    if is_packed(out):
        raise ResultsError(
            f"{out} is a packed study ({RUNS_FILE}: practice-bench results pack), finished: a "
            "sweep writes run folders, never into a pack; use another --out"
        )
    record = read_suite_record(out)
    if record is None:
        if run_folders(out):
            raise ResultsError(
                f"{out} holds runs without a {SUITE_FILE} (made by another version of "
                "practice-bench?); use another --out"
            )
        return
    theirs = record.get("identity", {})
    ours = suite.identity()
    if {k: theirs.get(k) for k in ours} != ours:
        overrides = theirs.get("overrides") or {}
        made = (
            f"suite {theirs.get('name')!r} v{theirs.get('version')} (digest "
            f"{theirs.get('digest')})"
            + (f" with overrides {json.dumps(overrides)}" if overrides else "")
        )
        raise ResultsError(
            f"{out} holds results of {made}; this sweep is {suite.describe()}. Results of "
            "different suites, versions or overrides are never mixed: use another --out"
        )


def plan_sweep(
    suite: Suite,
    out: Path,
    games: Sequence[str] | None = None,
    methods: Sequence[str | Variant] | None = None,
    seeds: Sequence[int] | None = None,
    rerun_changed: bool = False,
    limits: RunLimits | None = None,
) -> Plan:
    """Validate a sweep and decide which runs it executes; writes nothing.

    ``games`` default to the suite's; ``methods`` (names, or :class:`Variant`s with options of
    their own) to the suite's (also for ["all"]); ``seeds`` to the suite's. A complete run whose
    method code or env data has changed since is refused, or with ``rerun_changed`` run again.
    Raises ValueError (SuiteError, ResultsError) naming what is not allowed.
    """
    from practice_bench.agents.methods.loading import method_source, source_code
    from practice_bench.agents.methods.registry import get_method

    out = Path(out)
    entries = [suite.entry(game) for game in (games or list(suite.games))]
    for entry in entries:
        entry.schedule.check_envs()  # builds each env once: a bad argument fails here, named
    if methods is None or list(methods) == ["all"]:
        methods = list(suite.methods)
    variants = [m if isinstance(m, Variant) else Variant(m) for m in methods]
    for variant in variants:
        get_method(variant.method)  # raises, naming the known methods and how to add one
    labels = [variant.label for variant in variants]
    if len(set(labels)) != len(labels):
        raise ValueError(f"labels {labels} repeat: give each variant a --label of its own")
    code = {v.method: source_code(method_source(v.method)) for v in variants}  # checks each
    seeds = list(suite.seeds if seeds is None else seeds)
    if not seeds:
        raise SuiteError("no seeds given")
    check_results_directory(out, suite)
    jobs, complete, retried = [], [], []
    drifted: list[tuple[str, str]] = []
    changed: list[tuple[str, str]] = []
    for entry in entries:
        for variant in variants:
            for seed in seeds:
                config = make_run_config(entry, variant.method, seed, variant.options)
                recorded = recorded_config(config, suite, variant.label, limits)
                run_id = f"{recorded['game']}/{variant.label}/seed_{seed}"
                folder = run_directory(out, recorded["game"], variant.label, seed)
                status = run_status(folder)
                if status == "complete":
                    previous = with_later_defaults(read_config(folder))
                    changes = _differences(
                        _comparable(previous, CHANGEABLE), _comparable(recorded, CHANGEABLE)
                    )
                    if changes:
                        raise ResultsError(
                            f"{folder} holds a complete run with a different config "
                            f"({'; '.join(changes[:3])}); use another --out"
                        )
                    read_metrics(folder)  # raises, naming a damaged metrics file
                    edits = _differences(
                        {key: previous.get(key) for key in CHANGEABLE},
                        {key: recorded.get(key) for key in CHANGEABLE},
                    )
                    if edits:
                        changed.append((run_id, "; ".join(edits)))
                        if not rerun_changed:
                            continue
                    else:
                        complete.append(run_id)
                        drift = _differences(previous.get("versions", {}), recorded["versions"])
                        if drift:
                            drifted.append((run_id, "; ".join(drift)))
                        continue
                elif status is not None:
                    retried.append(run_id)
                matches = config.schedule.matches
                jobs.append(Job(run_id, config.to_dict(), recorded, matches, code[variant.method]))
    if changed and not rerun_changed:
        # The fix first; then what changed, each change once (runs usually share one) with its
        # hashes cut short; then the runs by name, a bounded number of them.
        kinds = list(dict.fromkeys(_short_hashes(what)[:300] for _, what in changed))
        more_kinds = f" (and {len(kinds) - 3} other changes)" if len(kinds) > 3 else ""
        named = ", ".join(run_id for run_id, _ in changed[:SHOWN_RUNS])
        more = f" and {len(changed) - SHOWN_RUNS} more" if len(changed) > SHOWN_RUNS else ""
        raise ResultsError(
            f"{len(changed)} complete runs under {out} were made with other code or data than "
            f"this sweep's; rerun them with --rerun-changed, or use another --out. What "
            f"changed: {'; '.join(kinds[:3])}{more_kinds}. The runs: {named}{more}"
        )
    # Longest first, so that no worker is left with a long run while the others sit idle.
    jobs.sort(key=lambda job: -expected_steps(job.config))
    return Plan(
        suite, out, tuple(jobs), tuple(complete), tuple(retried), tuple(drifted), tuple(changed)
    )


# --- executing ----------------------------------------------------------------------------------


@dataclass
class SweepSummary:
    total: int
    skipped: int
    completed: list[str] = field(default_factory=list)
    failed: list[tuple[str, str]] = field(default_factory=list)  # (run_id, error)
    seconds: float = 0.0
    cpu_seconds: float = 0.0  # the runs' own, as their workers measured them


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


class RunRejected(ValueError):
    """A check of run_sweep's caller refused a run's outcome (the leaderboard's replay found it
    tampered with): the run is stored as failed with this message."""


# check(job, outcome) -> facts for the completion marker; RunRejected fails the run instead.
CheckFn = Callable[[Job, Outcome], Mapping[str, Any]]


def run_sweep(
    plan: Plan,
    backend: Backend,
    on_progress: ProgressFn | None = None,
    on_outcome: Callable[[Outcome], None] | None = None,
    check: CheckFn | None = None,
) -> SweepSummary:
    """Execute a plan on ``backend``, storing every outcome as it arrives (after ``check``, where
    given, has accepted it)."""
    start = time.perf_counter()
    summary = SweepSummary(plan.total, len(plan.complete))
    if not plan.jobs:
        return summary
    backend.prepare()  # an unreachable cluster fails here, before anything is written
    with results_lock(plan.out):
        _run_locked(plan, backend, summary, on_progress, on_outcome, check)
    summary.seconds = time.perf_counter() - start
    return summary


def _run_locked(
    plan: Plan,
    backend: Backend,
    summary: SweepSummary,
    on_progress: ProgressFn | None,
    on_outcome: Callable[[Outcome], None] | None,
    check: CheckFn | None = None,
) -> None:
    if read_suite_record(plan.out) is None:
        write_suite_record(
            plan.out,
            {
                "identity": plan.suite.identity(),
                "suite": plan.suite.to_dict(),
                "created": _now(),
                "versions": library_versions(),
            },
        )
    check_results_directory(plan.out, plan.suite)
    rerun = {run_id for run_id, _ in plan.rerun}
    # A run another sweep completed since the plan was made is kept, never run over.
    jobs = [
        job
        for job in plan.jobs
        if job.run_id in rerun or run_status(plan.out / job.run_id) != "complete"
    ]
    summary.skipped += len(plan.jobs) - len(jobs)
    by_id = {job.run_id: job for job in jobs}
    for job in jobs:
        folder = plan.out / job.run_id
        clear_run(folder)
        write_config(folder, job.recorded)
    for outcome in backend.execute(jobs, on_progress or (lambda *_: None)):
        job = by_id[outcome.run_id]
        folder = plan.out / job.run_id
        facts = {
            "seconds": round(outcome.seconds, 3),
            "finished": _now(),
            "backend": backend.describe(),
            "worker": dict(outcome.worker),
        }
        error = outcome.error
        summary.cpu_seconds += float(outcome.worker.get("cpu_seconds") or 0.0)
        if not outcome.failed and (outcome.records is None or len(outcome.records) != job.matches):
            error = f"the run returned {outcome.matches_done} of {job.matches} matches"
        if error is None and check is not None:
            try:
                facts.update(check(job, outcome))
            except RunRejected as rejected:
                error = str(rejected)
        if error is not None:
            mark_failed(
                folder,
                {
                    **facts,
                    "error": error,
                    "traceback": outcome.traceback,
                    "matches_done": outcome.matches_done,
                    "matches": job.matches,
                },
            )
            summary.failed.append((job.run_id, error))
        else:
            stored = write_metrics(folder, outcome.records or [])
            if outcome.actions is not None:
                stored.update(write_actions(folder, outcome.actions))
            mark_complete(folder, {**facts, **stored, "matches": job.matches})
            summary.completed.append(job.run_id)
        if on_outcome is not None:
            on_outcome(outcome)
