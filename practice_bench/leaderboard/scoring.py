"""Scoring a submission: every game x scoring seed of the leaderboard's suite, re-run, contained,
and every match replayed.

``practice-bench leaderboard score SUBMISSION --suite quick`` runs the submission's method on the
same seeds and budgets as the baselines and stores the entry (leaderboard/entry.py). Nothing the
submission's code says is believed as said:

* **containment:** every run in the sandbox (backends/sandbox.py: as nobody, without
  capabilities, seeing only the interpreter and the project's code, no network) and in
  namespaces of its own (backends/isolation.py: its processes end with it), under limits on its
  memory (4 GiB: each process's address space and all of them together), its time (TIME_MULTIPLE
  times match_only's wall time on the same game and seed on this machine, from match_only's entry
  or timed first; the same in CPU seconds, threads counted), its processes, files and /tmp, and
  on one torch thread. Without a working sandbox, ``score`` refuses, unless ``unsandboxed`` asks
  for a local trial, whose entry says so and which ``build`` refuses to publish;
* **data only:** a run's outcome crosses as JSON of bounded size, checked field by field
  (backends/messages.py); the method is inspected the same way, in a sandboxed process of its own
  (leaderboard/inspect_method.py), and the driver never imports the submission's code;
* **checks around every hook** (agents/integrity.py): the policy's parameters (a checksum), the
  library functions the learner calls, threads, tracing, child processes and the import guard;
* **replay:** the run records its learner's every action, and the driver replays every match
  of every run in fresh envs seeded as the run's were (practice_bench/match_replay.py); a run whose
  records the replay does not reproduce fails as tampered.

A run that raises, returns non-finite rewards, passes its limits, breaks the protocol or is
tampered with counts in the entry as failed, with its message (cut to FAILURE_CHARACTERS, with
a held-out list's seeds and salt redacted): never dropped, never retried. Runs are staged in a
folder of the user's cache (staging_folder) and the entry is written whole at the end, so an
interrupted ``score`` resumes from its finished runs and leaves nothing in the repository.

With ``--held-out FILE`` (leaderboard/heldout.py) the list's seeds are scored too, in the same
containment, after the list is checked against the leaderboard's committed hash: the entry
records them under ``held_out``, each run by its position in the list (``index``), and their
metrics with ``held_out`` true and that position as the seed, and nothing of theirs that the
method could choose beside its matches (practice rewards, diagnostics, times, error messages),
so no secret seed is published. A version whose suite has a newer one is read-only
(leaderboard/versions.py): nothing is scored into it.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import selectors
import shutil
import subprocess
import sys
import time
from collections.abc import Callable, Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import pandas as pd

from practice_bench import calibration
from practice_bench.backends import (
    Job,
    LocalBackend,
    Outcome,
    RunLimits,
    make_backend,
    workers_of,
)
from practice_bench.backends.messages import clean_text
from practice_bench.backends.sandbox import Sandbox, find_sandbox
from practice_bench.costs import duration, estimate
from practice_bench.match_replay import COMPARED, ReplayMismatch, actions_frame, check_run
from practice_bench.provenance import library_versions
from practice_bench.results import load_status, read_actions, read_config, read_metrics
from practice_bench.runner import NOT_IDENTITY, CheckFn, Plan, RunRejected, record, run_sweep
from practice_bench.suites import Suite, get_suite
from practice_bench.threads import THREADS_VARIABLE, torch_threads

from .entry import read_entry, write_entry
from .heldout import HELD_OUT_COLUMN, HeldOut, check_against_commitment, read_held_out
from .inspect_method import INSPECTION_GIB, INSPECTION_S
from .machine import machine, same_machine
from .submission import LEADERBOARDS, Submission, SubmissionError, allowed_imports, load_submission
from .versions import check_writable

MEMORY_GIB = 4.0
TIME_MULTIPLE = 30.0  # meta_gradient takes about 14 times match_only's time on quick PacMan
TIME_FLOOR_S = 120.0  # no run's limit is shorter (the start of a run, a busy machine)
UNTIMED_S = 4 * 3600.0  # match_only's own limit, and any run's when timing it first fails
REFERENCE = "match_only"
FAILURE_CHARACTERS = 300  # of a failed run's message, as the entry keeps it
INSPECTION_ANSWER = 1 << 20  # bytes of the inspection's answer
STDERR_KEPT = 4096  # bytes of the inspection's stderr kept for its error message
CHECKS = "policy checksum, library and process integrity around every hook, replay of every match"
# Held-out runs publish only what the replay checked (match_replay.COMPARED): what else a run
# reports is the method's to choose, and could carry the secret seed it was given.
KNOWN_FAILURES = ("Timeout", "MemoryError", "WorkerDied", "ProtocolViolation", "IsolationError")


class InspectionError(SubmissionError):
    """The submission's method could not be inspected (it failed to import, its options fail)."""


def _preexec_limits(memory_gib: float, cpu_seconds: float) -> Callable[[], None]:
    def limit() -> None:
        import resource

        cap = int(memory_gib * 1024**3)
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
        resource.setrlimit(resource.RLIMIT_CPU, (int(cpu_seconds), int(cpu_seconds) + 5))
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))

    return limit


def inspect(submission: Submission, suite: Suite, sandbox: Sandbox | None) -> dict[str, Any]:
    """The submission's method name, its flags and its resolved options per game on ``suite``,
    from a sandboxed process of its own (leaderboard/inspect_method.py); its answer arrives on a
    pipe of its own, at most INSPECTION_ANSWER bytes, and is checked here."""
    request = {
        "name": submission.name,
        "method": submission.method,
        "code": submission.code().get("method.py"),
        "options": {game: submission.options_for(game) for game in suite.games},
        "per_game": sorted(k for k, v in submission.options.items() if isinstance(v, Mapping)),
        "suite": json.loads(suite.to_json()),
        "allowed": sorted(allowed_imports()),
    }
    answer_reader, answer_writer = os.pipe()
    command = [
        sys.executable,
        "-m",
        "practice_bench.leaderboard.inspect_method",
        str(answer_writer),
    ]
    if sandbox is not None:
        command = [*sandbox.command(), *command]
    process = subprocess.Popen(
        command,
        stdin=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        pass_fds=(answer_writer,),
        preexec_fn=_preexec_limits(INSPECTION_GIB, INSPECTION_S),
    )
    os.close(answer_writer)
    assert process.stdin is not None and process.stderr is not None
    try:
        process.stdin.write(json.dumps(request).encode())
        process.stdin.close()
    except BrokenPipeError:
        pass
    answer, stderr = _read_bounded(process, answer_reader)
    shown = f"{submission.folder}/method.py" if not submission.builtin else str(submission.folder)
    if answer is None:
        raise InspectionError(f"{shown}: inspecting it took over {INSPECTION_S:g} s")
    try:
        said = json.loads(answer.decode())
    except (UnicodeDecodeError, ValueError, RecursionError):
        tail = clean_text(stderr.decode(errors="replace").strip()[-300:], 300, newlines=False)
        raise InspectionError(
            f"{submission.folder}: inspecting its method failed: {tail}"
        ) from None
    return _checked_answer(said, submission, suite)


def _read_bounded(process: subprocess.Popen[bytes], answer: int) -> tuple[bytes | None, bytes]:
    """The inspection's answer (at most INSPECTION_ANSWER bytes) and the end of its stderr,
    read until it exits; None for the answer where it ran past INSPECTION_S."""
    assert process.stderr is not None
    selector = selectors.DefaultSelector()
    selector.register(answer, selectors.EVENT_READ, "answer")
    selector.register(process.stderr.fileno(), selectors.EVENT_READ, "stderr")
    said, stderr, open_ = b"", b"", 2
    deadline = time.monotonic() + INSPECTION_S
    try:
        while open_:
            left = deadline - time.monotonic()
            if left <= 0:
                process.kill()
                process.wait()
                return None, stderr
            for key, _ in selector.select(timeout=min(left, 1.0)):
                chunk = os.read(key.fd, 1 << 16)
                if not chunk:
                    selector.unregister(key.fd)
                    open_ -= 1
                elif key.data == "answer":
                    said = (said + chunk)[: INSPECTION_ANSWER + 1]
                else:
                    stderr = (stderr + chunk)[-STDERR_KEPT:]
        process.wait(timeout=max(deadline - time.monotonic(), 1.0))
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
    finally:
        selector.close()
        os.close(answer)
    if len(said) > INSPECTION_ANSWER:
        return b"", stderr
    return said, stderr


def _checked_answer(said: Any, submission: Submission, suite: Suite) -> dict[str, Any]:
    """The inspection's answer, checked: its types, its method, options of every game."""
    shown = f"{submission.folder}"
    if not isinstance(said, dict) or not isinstance(said.get("ok"), bool):
        raise InspectionError(f"{shown}: the inspection's answer is not one")
    if not said["ok"]:
        error = said.get("error")
        text = error if isinstance(error, str) else "its inspection failed"
        raise InspectionError(f"{shown}: {clean_text(text, 600, newlines=False)}")
    options = said.get("options")
    if (
        said.get("method") != submission.method
        or not isinstance(said.get("practises"), bool)
        or not isinstance(said.get("plays_extra_matches"), bool)
        or not isinstance(options, dict)
        or set(options) != set(suite.games)
        or not all(isinstance(value, dict) for value in options.values())
        or len(json.dumps(options)) > 1 << 16
    ):
        raise InspectionError(f"{shown}: the inspection's answer is not one for this submission")
    for game, resolved in options.items():
        submitted = json.loads(json.dumps(submission.options_for(game)))
        if any(resolved.get(key) != value for key, value in submitted.items()):
            raise InspectionError(
                f"{shown}: the inspection resolved {game}'s options to {resolved}, not to the "
                f"submitted {submitted}"
            )
    return {
        "method": submission.method,
        "options": options,
        "practises": said["practises"],
        "plays_extra_matches": said["plays_extra_matches"],
    }


def reference_times(board: Path, here: dict[str, Any]) -> dict[tuple[str, int], float] | None:
    """match_only's wall time per (game, seed) from its entry, if scored on this machine."""
    folder = board / "entries" / REFERENCE
    if not folder.is_dir():
        return None
    entry, _ = read_entry(folder)
    if not same_machine(entry["machine"], here):
        return None
    return {
        (run["game"], run["seed"]): run["seconds"]
        for run in entry["runs"]
        if run["outcome"] == "complete"
    }


def _limits_said(jobs: list[Job]) -> str:
    """The runs' own limits in words: a range of times where they differ by run."""
    times = sorted({job.limits.timeout_s for job in jobs if job.limits is not None})
    memory = sorted({job.limits.memory_gib for job in jobs if job.limits is not None})
    if not times:
        return "the backend's limits for every run"
    spread = f"{times[0]:,.0f} s" if len(times) == 1 else f"{times[0]:,.0f}–{times[-1]:,.0f} s"
    return f"each run's time limit {spread}, memory {'/'.join(f'{m:g}' for m in memory)} GiB"


def make_jobs(
    submission: Submission,
    suite: Suite,
    options: Mapping[str, Mapping[str, Any]],
    limits: Callable[[str, int], RunLimits],
    seeds: tuple[int, ...] | None = None,
    games: list[str] | None = None,
) -> list[Job]:
    """A contained job per game x seed (default: every game, the suite's scoring seeds)."""
    from practice_bench.agents.learners import default_learner, get_learner

    source, code = submission.source(), submission.code()
    allowed = tuple(sorted(allowed_imports()))
    jobs = []
    for game in games or list(suite.games):
        entry = suite.games[game]
        learner = entry.learner or default_learner(entry.schedule.match_env.game)
        spec = get_learner(learner)
        learner_options = spec.config_to_dict(spec.make_config(entry.learner_options))
        for seed in suite.seeds if seeds is None else seeds:
            config = {
                "schedule": entry.schedule.to_dict(),
                "method": submission.method,
                "method_options": dict(options[game]),
                "seed": seed,
                "learner": learner,
                "learner_options": learner_options,
            }
            run_limits = limits(game, seed)
            recorded = record(config, suite, submission.name, source, run_limits)
            jobs.append(
                Job(
                    f"{game}/{submission.name}/seed_{seed}",
                    config,
                    recorded,
                    entry.schedule.matches,
                    code,
                    "checksum",
                    run_limits,
                    record_actions=True,
                    allowed_imports=allowed,
                )
            )
    return jobs


def replay_check(inspected: Mapping[str, Any]) -> CheckFn:
    """run_sweep's check: replay the run (practice_bench/match_replay.py); RunRejected for a
    tampered one."""

    def check(job: Job, outcome: Outcome) -> dict[str, Any]:
        if outcome.actions is None:
            raise RunRejected("tampered: the run recorded no actions to replay")
        try:
            facts = check_run(
                job.config,
                inspected["practises"],
                inspected["plays_extra_matches"],
                outcome.actions,
                outcome.records or [],
            )
        except ReplayMismatch as mismatch:
            raise RunRejected(f"tampered: {mismatch}") from None
        return {"replay": facts}

    return check


def containment(
    backend_name: str, unsandboxed: bool, say: Callable[[str], None]
) -> tuple[Sandbox | None, str]:
    """The sandbox scoring runs in; SubmissionError where there is none and ``unsandboxed``
    does not ask for a trial without one."""
    if backend_name != "local":
        sandbox, note = None, f"no sandbox: the {backend_name} backend runs tasks as its workers do"
    else:
        sandbox, note = find_sandbox()
    if sandbox is None and not unsandboxed:
        raise SubmissionError(
            f"scoring refused: {note}. A leaderboard publishes only sandboxed entries; for a "
            "local trial, pass --unsandboxed (its entry is marked so, and build refuses it)"
        )
    if sandbox is None:
        say(f"{note} — an UNSANDBOXED trial: its entry cannot be published")
    else:
        say(note)
    return sandbox, note


def cache_folder(*parts: str) -> Path:
    """A folder of the leaderboard's in the user's cache (XDG_CACHE_HOME, else ~/.cache):
    where runs wait for their entry, outside the repository."""
    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return cache.joinpath("practice-bench", "leaderboard", *parts)


def staging_folder(board: Path, submission: Submission, suite: Suite, held: str | None) -> Path:
    """Where a scoring keeps its finished runs until the entry is written: the user's cache,
    one folder per leaderboard, submission (its files) and suite; an interrupted score resumes
    from it."""
    key = hashlib.sha256(
        json.dumps(
            [str(board.resolve()), dict(submission.files), suite.identity(), held],
            sort_keys=True,
        ).encode()
    ).hexdigest()[:16]
    return cache_folder("scoring", board.name, f"{submission.name}-{key}")


def _made_by(versions: Mapping[str, Any]) -> dict[str, Any]:
    """What made a run's numbers: the source digest and library versions, not the commit (which
    moves with every change to docs or tests)."""
    return {key: value for key, value in versions.items() if key not in ("git_commit", "git_dirty")}


def _resumable(out: Path, jobs: list[Job]) -> tuple[list[Job], list[str]]:
    """The jobs still to run, and the run ids complete in ``out`` with the config they would
    run with now, made by the same code and libraries on a machine that computes as this one
    does (numpy's BLAS kernels included); any other run there is run again, so that an entry
    never holds a run that its own code would not have made."""
    from practice_bench.backends.jobs import machine_facts
    from practice_bench.results import COMPLETE_FILE, run_status

    def identity(config: Mapping[str, Any]) -> dict[str, Any]:
        return {key: value for key, value in config.items() if key not in NOT_IDENTITY}

    here = json.loads(json.dumps(machine_facts()))
    todo, done = [], []
    for job in jobs:
        folder = out / job.run_id
        if run_status(folder) == "complete":
            try:
                read_metrics(folder)  # raises where a file was damaged since
                staged = read_config(folder)
                wanted = json.loads(json.dumps(job.recorded))
                worker = json.loads((folder / COMPLETE_FILE).read_text()).get("worker", {})
                same = (
                    identity(staged) == identity(wanted)
                    and _made_by(staged.get("versions", {})) == _made_by(wanted["versions"])
                    and worker.get("machine") == here
                )
            except (ValueError, KeyError, AttributeError):
                same = False
            if same:
                done.append(job.run_id)
                continue
        todo.append(job)
    return todo, done


def public_error(error: str | None, held: HeldOut | None, held_out_run: bool = False) -> str | None:
    """A failed run's message as the entry publishes it: one line of FAILURE_CHARACTERS at most,
    a held-out list's seeds and salt redacted; for a held-out run only its kind."""
    if error is None:
        return None
    kind = error.partition(":")[0]
    if held_out_run:
        if kind in KNOWN_FAILURES or error.startswith("tampered"):
            return kind
        return "the run raised an error (held-out runs publish no message)"
    text = clean_text(error, 4 * FAILURE_CHARACTERS, newlines=False)
    if held is not None:
        for secret in (held.salt, *map(str, held.seeds)):
            text = text.replace(secret, "[held-out]")
        text = re.sub(r"[0-9a-f]{32,}", "[hex]", text)  # a piece of the salt
    return clean_text(text, FAILURE_CHARACTERS, newlines=False)


def score(
    folder: str | Path,
    suite_name: str = "quick",
    workers: int | None = None,
    backend_name: str = "local",
    address: str | None = None,
    root: Path = LEADERBOARDS,
    replace: bool = False,
    say: Callable[[str], None] = print,
    time_floor_s: float = TIME_FLOOR_S,
    memory_gib: float = MEMORY_GIB,
    held_out: Path | None = None,
    unsandboxed: bool = False,
) -> Path:
    """Score a submission (module docstring); the entry's folder. ``time_floor_s`` and
    ``memory_gib`` are the floor of every run's time limit and its memory; ``held_out`` a
    held-out list file whose seeds are scored too; ``unsandboxed`` allows a trial without a
    sandbox (marked so; never published)."""
    threads = torch_threads()
    if threads != 1:
        # Entries compare across submissions and re-run bit for bit only at one thread a run.
        raise SubmissionError(
            f"{THREADS_VARIABLE}={threads}: scoring runs every run on one torch thread; unset it"
        )
    submission = load_submission(folder)
    suite = get_suite(suite_name)
    overlap = sorted(set(submission.tuning_seeds) & set(suite.seeds))
    if overlap:
        raise SubmissionError(
            f"{submission.folder}/submission.toml: tuning_seeds {overlap} are scoring seeds of "
            f"suite {suite.name!r} ({list(suite.seeds)}); tune on others (100 and up)"
        )
    board = check_writable(root, suite)
    hidden = _held_out_list(held_out, board, suite, submission)
    target = board / "entries" / submission.name
    if target.exists() and not replace:
        raise SubmissionError(f"{target} exists: an entry is scored once (rescore with --replace)")
    sandbox, sandbox_note = containment(backend_name, unsandboxed, say)
    if backend_name == "local":
        backend: Any = LocalBackend(
            workers or 1, sandbox=sandbox, limits=RunLimits(UNTIMED_S, memory_gib)
        )
    else:
        backend = make_backend(backend_name, workers, address, RunLimits(UNTIMED_S, memory_gib))
    try:
        backend.prepare()  # the worker slots start while the method is inspected
        return _score(
            submission, suite, suite_name, board, target, hidden, sandbox, sandbox_note,
            backend, workers, replace, say, time_floor_s, memory_gib,
        )  # fmt: skip
    finally:
        if isinstance(backend, LocalBackend):
            backend.close()


def _score(
    submission: Submission,
    suite: Suite,
    suite_name: str,
    board: Path,
    target: Path,
    hidden: HeldOut | None,
    sandbox: Sandbox | None,
    sandbox_note: str,
    backend: Any,
    workers: int | None,
    replace: bool,
    say: Callable[[str], None],
    time_floor_s: float,
    memory_gib: float,
) -> Path:
    """score's work once its backend is prepared."""
    inspected = inspect(submission, suite, sandbox)
    here = machine()
    times = reference_times(board, here)
    if times is None and submission.method != REFERENCE:
        say(f"timing {REFERENCE} on this machine first, to set the runs' time limits")
        times = _time_reference(suite, workers, sandbox)

    def limits(game: str, seed: int) -> RunLimits:
        if times is not None and (game, seed) not in times and seed not in suite.seeds:
            # A held-out seed: match_only's slowest scoring run of the game sets its limit.
            known = [seconds for (g, _), seconds in times.items() if g == game]
            if known:
                return RunLimits(max(TIME_MULTIPLE * max(known), time_floor_s), memory_gib)
        if times is None or (game, seed) not in times:
            return RunLimits(UNTIMED_S, memory_gib)
        return RunLimits(max(TIME_MULTIPLE * times[(game, seed)], time_floor_s), memory_gib)

    jobs = make_jobs(submission, suite, inspected["options"], limits)
    hidden_jobs = (
        make_jobs(submission, suite, inspected["options"], limits, hidden.seeds) if hidden else []
    )
    out = staging_folder(board, submission, suite, hidden.commitment() if hidden else None)
    todo, done = _resumable(out, jobs + hidden_jobs)
    extra = f" and {len(hidden_jobs)} on held-out seeds" if hidden_jobs else ""
    resumed = f" ({len(done)} finished before, kept from {out})" if done else ""
    say(
        f"scoring {submission.name} on {suite.describe()}: {len(jobs)} runs{extra}{resumed} on "
        f"{backend.describe(per_run=True)}; {_limits_said(jobs + hidden_jobs)}"
    )
    expected = estimate(suite, todo, workers_of(backend))
    if expected is not None and todo:
        expected = calibration.scale(expected)
        say(expected.describe())
    started = time.perf_counter()
    run_sweep(
        Plan(suite, out, tuple(todo), tuple(done), ()), backend, check=replay_check(inspected)
    )
    seconds = time.perf_counter() - started
    runs, frames, actions = _gather(out, jobs, hidden)
    hidden_runs, hidden_frames, hidden_actions = _gather(out, hidden_jobs, hidden, held_out=True)
    if hidden is not None:
        # Held-out runs are known by their position in the list: the seeds stay secret.
        position = {seed: index for index, seed in enumerate(hidden.seeds)}
        for run in hidden_runs:
            run["index"] = position[run.pop("seed")]
        for frame in (*hidden_frames, *hidden_actions):
            frame["seed"] = frame["seed"].map(position)
        frames = [frame.assign(**{HELD_OUT_COLUMN: False}) for frame in frames] + [
            frame.assign(**{HELD_OUT_COLUMN: True}) for frame in hidden_frames
        ]
        actions = [frame.assign(**{HELD_OUT_COLUMN: False}) for frame in actions] + [
            frame.assign(**{HELD_OUT_COLUMN: True}) for frame in hidden_actions
        ]
    metrics = pd.concat(frames, ignore_index=True) if frames else empty_metrics()
    action_table = pd.concat(actions, ignore_index=True) if actions else None
    failed = [run for run in runs if run["outcome"] != "complete"]
    entry = {
        "entry": submission.name,
        "scored": datetime.now(UTC).isoformat(timespec="seconds"),
        "division": submission.division,
        "submission": submission.to_dict(),
        "method_source": submission.source().to_dict(),
        "options": inspected["options"],
        "method_flags": {
            "practises": inspected["practises"],
            "plays_extra_matches": inspected["plays_extra_matches"],
        },
        "suite": suite.identity(),
        "suite_source": suite_name,  # a shipped suite's name, or the suite file scored on
        "env_ids": {
            game: {
                "match_env": e.schedule.match_env.game,
                "practice_env": e.schedule.practice_env.game,
            }
            for game, e in suite.games.items()
        },
        "versions": library_versions(),
        "machine": here,
        "sandboxed": sandbox is not None,
        "sandbox": sandbox_note,
        "checks": CHECKS,
        "limits": {
            "memory_gib": memory_gib,
            "time_multiple_of_match_only": TIME_MULTIPLE,
            "time_floor_s": time_floor_s,
        },
        "runs": runs,
        "seconds": round(seconds, 1),
    }
    if hidden is not None:
        entry["held_out"] = {
            "sha256": hidden.commitment(),
            "seeds": len(hidden.seeds),
            "runs": hidden_runs,
        }
    folder_written = write_entry(target, entry, metrics, replace, action_table)
    shutil.rmtree(out, ignore_errors=True)  # the entry holds it all now
    replay_seconds = sum(run.get("replay_seconds") or 0.0 for run in runs + hidden_runs)
    against = "" if expected is None else f", expected {duration(expected.wall_seconds)}"
    say(
        f"{len(runs) - len(failed)} of {len(runs)} runs complete, {len(failed)} failed "
        f"({seconds:.0f} s{against}; every match replayed in {replay_seconds:.1f} s); entry "
        f"written to {folder_written}"
    )
    for run in failed:
        say(f"failed {run['game']} seed {run['seed']}: {run['error']}")
    if hidden is not None:
        hidden_failed = [run for run in hidden_runs if run["outcome"] != "complete"]
        say(
            f"held-out seeds: {len(hidden_runs) - len(hidden_failed)} of {len(hidden_runs)} runs "
            f"complete, {len(hidden_failed)} failed"
        )
        for run in hidden_failed:
            say(f"failed {run['game']} held-out seed #{run['index']}: {run['error']}")
    return folder_written


def empty_metrics() -> pd.DataFrame:
    """The metrics of an entry whose every run failed: no rows, every column."""
    from practice_bench.training import MatchRecord

    names = [name for name in MatchRecord.__dataclass_fields__ if name != "diagnostics"]
    return pd.DataFrame(
        {name: pd.Series(dtype="float64") for name in ["game", "seed", *names]}
    ).astype({"game": "object", "seed": "int64"})


def _held_out_list(
    path: Path | None, board: Path, suite: Suite, submission: Submission
) -> HeldOut | None:
    """The held-out list at ``path`` checked against the board's commitment; None for none."""
    if path is None:
        return None
    held = read_held_out(path)
    check_against_commitment(held, board, str(path))
    clash = sorted(set(held.seeds) & set(suite.seeds))
    if clash:
        raise SubmissionError(
            f"held-out list {path}: seeds {clash} are scoring seeds of suite {suite.name!r}"
        )
    tuned = sorted(set(held.seeds) & set(submission.tuning_seeds))
    if tuned:
        raise SubmissionError(
            f"held-out list {path}: {submission.folder}/submission.toml tuned on held-out seeds "
            f"{tuned}; its held-out column would not be held out"
        )
    return held


def _gather(
    out: Path, jobs: list[Job], held: HeldOut | None, held_out: bool = False
) -> tuple[list[dict[str, Any]], list[pd.DataFrame], list[pd.DataFrame]]:
    """Each run's outcome facts, and the metrics and recorded actions of the complete ones
    (game and seed first)."""
    status = {
        Path(row.path).relative_to(out).as_posix(): row for row in load_status(out).itertuples()
    }
    runs, frames, actions = [], [], []
    for job in jobs:
        game, _, seed_name = job.run_id.split("/")
        seed = int(seed_name.removeprefix("seed_"))
        row = status.get(job.run_id)
        folder = out / job.run_id
        marker = folder / (
            "complete.json" if row is not None and row.status == "complete" else "failed.json"
        )
        facts = json.loads(marker.read_text()) if marker.is_file() else {}
        outcome = row.status if row is not None else "unfinished"
        run: dict[str, Any] = {"game": game, "seed": seed, "outcome": outcome}
        run["error"] = public_error(facts.get("error"), held, held_out)
        if not held_out:  # times and memory a method could choose, to carry a secret seed
            run.update(
                {
                    "seconds": facts.get("seconds"),
                    "peak_rss_mb": facts.get("worker", {}).get("peak_rss_mb"),
                    "matches_done": facts.get("rows", facts.get("matches_done", 0)),
                    "replay_seconds": facts.get("replay", {}).get("seconds"),
                }
            )
        run["timeout_s"] = job.limits.timeout_s
        runs.append(run)
        if outcome == "complete":
            frame = read_metrics(folder)
            if held_out:
                frame = frame[list(COMPARED)]
            frame.insert(0, "seed", seed)
            frame.insert(0, "game", game)
            frames.append(frame)
            recorded = read_actions(folder) or {}
            table = actions_frame(recorded)
            table.insert(0, "seed", seed)
            table.insert(0, "game", game)
            actions.append(table)
    return runs, frames, actions


def _time_reference(
    suite: Suite, workers: int | None, sandbox: Sandbox | None
) -> dict[tuple[str, int], float]:
    """match_only's wall time per game and seed, run here in the same containment (in the
    user's cache, so that an interrupted timing resumes)."""
    from practice_bench.runner import Variant, plan_sweep

    out = cache_folder("timing", f"{suite.name}-v{suite.version}-{suite.identity()['digest']}")
    plan = plan_sweep(suite, out, None, [Variant(REFERENCE)])
    run_sweep(
        plan,
        LocalBackend(workers or 1, sandbox=sandbox, limits=RunLimits(UNTIMED_S, MEMORY_GIB)),
    )
    times = {}
    for row in load_status(out).itertuples():
        if row.status == "complete":
            times[(row.game, int(row.seed))] = float(row.seconds)
    shutil.rmtree(out, ignore_errors=True)
    return times


def rescore(
    names: list[str] | None,
    suite_name: str = "quick",
    workers: int | None = None,
    root: Path = LEADERBOARDS,
    held_out: Path | None = None,
    say: Callable[[str], None] = print,
    unsandboxed: bool = False,
) -> list[Path]:
    """Score again every submission under ``<root>/submissions`` (or those ``names``) on the
    suite's current version, replacing their entries there; the entries written.

    match_only goes first, since the others' time limits come from its entry. A submission that
    cannot be scored is said and skipped, the others are scored, and a ValueError at the end
    names every one that failed (submissions are code, so each is re-run, never copied over)."""
    suite = get_suite(suite_name)
    board = check_writable(root, suite)
    if held_out is not None:  # once, before any run, rather than once per submission
        check_against_commitment(read_held_out(held_out), board, str(held_out))
    submissions = Path(root) / "submissions"
    found = (
        sorted(path.name for path in submissions.iterdir() if (path / "submission.toml").is_file())
        if submissions.is_dir()
        else []
    )
    if names is not None:
        unknown = sorted(set(names) - set(found))
        if unknown:
            raise SubmissionError(
                f"no submissions {unknown} in {submissions}; there are {found or 'none'}"
            )
        found = [name for name in found if name in names]
    if not found:
        raise SubmissionError(f"{submissions} holds no submissions to re-score")
    order = sorted(found, key=lambda name: (name != REFERENCE, name))
    written, failed = [], []
    for position, name in enumerate(order, 1):
        say(f"[{position}/{len(order)}] re-scoring {name} on {suite.describe()}")
        try:
            written.append(
                score(
                    submissions / name,
                    suite_name,
                    workers,
                    root=root,
                    replace=True,
                    say=say,
                    held_out=held_out,
                    unsandboxed=unsandboxed,
                )
            )
        except ValueError as error:
            say(f"could not re-score {name}: {error}")
            failed.append(f"{name} ({error})")
    if failed:
        raise SubmissionError(
            f"{len(failed)} of {len(order)} submissions not re-scored: {'; '.join(failed)}"
        )
    return written
