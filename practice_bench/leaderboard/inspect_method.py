"""Import a submission's method.py in a process of its own (in the sandbox), and say what it is.

``python -m practice_bench.leaderboard.inspect_method FOLDER SUITE`` prints one JSON object: the
method's name and, for every game of the suite, its options as a run there resolves them; or the
error that makes the submission unscorable (no method, two, a built-in's name, options that fail
their own checks). The scoring driver reads that and never imports the submission's code itself.
"""

from __future__ import annotations

import json
import os
import sys
from typing import Any


def inspect(folder: str, suite_name: str) -> dict[str, Any]:
    from pathlib import Path

    from practice_bench.agents.methods import METHODS, PracticeMethod, make_options
    from practice_bench.agents.methods.loading import _defined_methods, _import
    from practice_bench.agents.registry import default_learner
    from practice_bench.leaderboard.submission import load_submission
    from practice_bench.suites import get_suite

    submission = load_submission(folder)
    suite = get_suite(suite_name)
    if submission.builtin:
        method = METHODS[submission.method]
    else:
        module_name = f"submission_{submission.name}"
        path = Path(folder) / "method.py"
        module = _import(module_name, path, None)
        defined = _defined_methods(module, module_name)
        named = [m.name for m in defined]
        shown = f"{path}"
        if not defined:
            raise ValueError(f"{shown} defines no practice method (a PracticeMethod subclass)")
        if len(defined) > 1:
            raise ValueError(f"{shown} defines {len(defined)} practice methods {named}; one only")
        method = defined[0]
        if not issubclass(method, PracticeMethod) or method.name != submission.method:
            raise ValueError(
                f"{shown} defines {method.name!r}, but submission.toml says method = "
                f"{submission.method!r}"
            )
    unknown = sorted(
        key
        for key, value in submission.options.items()
        if isinstance(value, dict) and key not in suite.games
    )
    if unknown:
        raise ValueError(
            f"submission.toml: options for {unknown}, which suite {suite.name!r} lacks"
        )
    resolved = {}
    for game, entry in suite.games.items():
        env_id = entry.schedule.match_env.game
        learner = entry.learner or default_learner(env_id)
        options = {**entry.method_options.get(method.name, {}), **submission.options_for(game)}
        try:
            resolved[game] = json.loads(
                json.dumps(
                    __import__("dataclasses").asdict(make_options(method, options, learner, env_id))
                )
            )
        except ValueError as error:
            raise ValueError(f"options for {game}: {error}") from None
    return {"ok": True, "method": method.name, "options": resolved}


def main() -> None:
    out = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)  # what the method prints while it is imported goes to stderr
    try:
        answer = inspect(sys.argv[1], sys.argv[2])
    except Exception as error:
        answer = {
            "ok": False,
            "error": f"{type(error).__name__}: {error}".replace("ValueError: ", ""),
        }
    out.write(json.dumps(answer) + "\n")
    out.flush()


if __name__ == "__main__":
    main()
