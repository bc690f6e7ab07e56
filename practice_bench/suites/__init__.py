"""Suites: frozen, versioned, JSON-serialisable benchmark specs (smoke, quick, paper, repro).

A :class:`Suite` fixes everything a sweep depends on but the seed: for each game its schedule
(match and practice envs with their kwargs, the budgets), the learner and its options, and each
method's options; plus the methods and the seeds a plain ``practice-bench run --suite NAME`` runs.

=========  =====================================================================================
suite      what it is for
=========  =====================================================================================
smoke      seconds per run, for tests: a few matches of every game, A2C on 2 envs
quick      a CPU: features observations, budgets for the whole suite (3 games x 5 methods x
           5 seeds) on 2 cores with ``--workers 2`` (``make bench``; docs/harness/suites.md has
           its time)
paper      the paper's setting: pixels, its schedules and replay buffers, 10 seeds (a GPU or a
           cluster)
repro      the reproduction study's frozen settings (docs/study/index.md): features, the
           paper's practice budgets, the settings tuned on seeds 100-109, 7 methods (the five and
           the zero_reward and oracle_reward controls), evaluation seeds 0-9; hours on 2 cores,
           resumable
=========  =====================================================================================

**Versions.** A suite's *content* (games, methods, seeds; not its description) has a digest, the
first 16 hex digits of the SHA-256 of its canonical JSON. :data:`RELEASED` records the digest of
each suite's current version, and tests/harness/test_suites.py fails when the content changes
without a version bump. Results record the suite's name, version and digest (and the env ids,
versioned, in every schedule), and a results directory refuses a sweep of another suite or
version.

**Overrides.** ``practice-bench run --matches N --method-option ... --learner-option ...`` runs a
suite with overrides: :meth:`Suite.with_overrides` returns a copy whose content, and so digest,
differs, and which records the overrides, so such results are never mixed with the plain suite's.

A suite can also be read from a JSON file (``--suite my_suite.json``) in the format of
``Suite.to_json()`` (``practice-bench list --suite quick`` prints one).

**Layout.** ``model`` (Suite, GameEntry), ``schedules`` (the paper's schedules and the
pieces every catalogue shares), one catalogue per shipped suite (``smoke``, ``quick``,
``paper``, ``repro``: each the one place its suite's numbers live) and ``released``
(each suite's released digest and score anchors). Changing a catalogue changes the suite's
digest: bump its version and record the new digest in ``RELEASED`` (the test says which).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable
from pathlib import Path

from . import paper, quick, repro, smoke
from .model import ALL_METHODS, SEEDS, GameEntry, Suite, SuiteError
from .released import ANCHORS, RELEASED
from .schedules import PACMAN_MATCHES, PONG_MATCHES, SCHEDULED, paper_schedule

__all__ = [
    "ALL_METHODS",
    "ANCHORS",
    "PACMAN_MATCHES",
    "PONG_MATCHES",
    "RELEASED",
    "SCHEDULED",
    "SEEDS",
    "GameEntry",
    "Suite",
    "SuiteError",
    "get_suite",
    "known_suites",
    "paper_schedule",
    "shipped_suites",
]

_BUILDERS: dict[str, Callable[[], Suite]] = {
    "smoke": smoke.suite,
    "quick": quick.suite,
    "paper": paper.suite,
    "repro": repro.suite,
}


def known_suites() -> tuple[str, ...]:
    return tuple(_BUILDERS)


@functools.cache
def _shipped(name: str) -> Suite:
    return _BUILDERS[name]()


def get_suite(name: str | Path) -> Suite:
    """A shipped suite by name, or a suite from a JSON file (a path ending in .json), which is
    validated whole (:meth:`Suite.validate`; the shipped ones are, by the tests)."""
    text = str(name)
    if text in _BUILDERS:
        return _shipped(text)
    if text.endswith(".json"):
        path = Path(text)
        try:
            return Suite.from_json(path.read_text()).validate()
        except OSError as error:
            raise SuiteError(f"cannot read suite file {text!r}: {error.strerror}") from None
        except ValueError as error:  # SuiteError, or a ScheduleError from a schedule in it
            raise SuiteError(f"suite file {text!r}: {error}") from None
    raise SuiteError(
        f"unknown suite {text!r}; known suites: {', '.join(known_suites())} (or a .json file)"
    )


def shipped_suites() -> Iterable[Suite]:
    return (get_suite(name) for name in known_suites())
