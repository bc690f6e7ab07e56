"""Import a submission's method in a process of its own (in the sandbox), and say what it is.

``python -m practice_bench.leaderboard.inspect_method FD`` reads a request from stdin (JSON: the
submission's name, method, the text of its method.py, its options per game, the suite, the
modules it may import) and writes one JSON object to descriptor FD: the method's name, its flags
(whether it practises, whether it plays extra matches) and, for every game of the suite, its
options as a run there resolves them; or the error that makes the submission unscorable (no
method, two, a built-in's name, options that fail their own checks). The scoring driver reads
at most a bounded answer from FD and checks it (leaderboard/scoring.py): it never imports the
submission's code itself, and what the method prints cannot pass for an answer.

In a sandbox the inspection sets itself apart as a run does (backends/isolation.py): the method's
code runs as process 1 of namespaces of its own, without capabilities, under the import guard.
The code is written to the private /tmp and imported from there: a submission's folder (and any
compiled file in it) is never read here.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Any

from practice_bench.backends.protocol import ISOLATE_VARIABLE

INSPECTION_S = 300.0  # importing a method and resolving its options
INSPECTION_GIB = 4.0  # its address space: torch's import alone reserves over 1 GiB


def inspect(request: dict[str, Any]) -> dict[str, Any]:
    import dataclasses
    import tempfile

    from practice_bench.agents.learners import default_learner
    from practice_bench.agents.methods import PracticeMethod
    from practice_bench.agents.methods.loading import _defined_methods, _import
    from practice_bench.agents.methods.registry import METHODS, make_options
    from practice_bench.suites import Suite

    suite = Suite.from_dict(request["suite"])
    code = request["code"]
    if code is None:
        method = METHODS[request["method"]]
    else:
        module_name = f"submission_{request['name']}"
        folder = Path(tempfile.mkdtemp(prefix="inspect_"))
        path = folder / "method.py"
        path.write_text(code)
        module = _import(module_name, path, None)
        defined = _defined_methods(module, module_name)
        named = [m.name for m in defined]
        shown = "method.py"
        if not defined:
            raise ValueError(f"{shown} defines no practice method (a PracticeMethod subclass)")
        if len(defined) > 1:
            raise ValueError(f"{shown} defines {len(defined)} practice methods {named}; one only")
        method = defined[0]
        if not issubclass(method, PracticeMethod) or method.name != request["method"]:
            raise ValueError(
                f"{shown} defines {method.name!r}, but submission.toml says method = "
                f"{request['method']!r}"
            )
    unknown = sorted(set(request["per_game"]) - set(suite.games))
    if unknown:
        raise ValueError(
            f"submission.toml: options for {unknown}, which suite {suite.name!r} lacks"
        )
    resolved = {}
    for game, entry in suite.games.items():
        env_id = entry.schedule.match_env.game
        learner = entry.learner or default_learner(env_id)
        options = {**entry.method_options.get(method.name, {}), **request["options"][game]}
        try:
            made = make_options(method, options, learner, env_id)
        except ValueError as error:
            raise ValueError(f"options for {game}: {error}") from None
        resolved[game] = json.loads(json.dumps(dataclasses.asdict(made)))
    return {
        "ok": True,
        "method": method.name,
        "options": resolved,
        "practises": bool(method.practises),
        "plays_extra_matches": bool(method.plays_extra_matches),
    }


def _answer(request: dict[str, Any]) -> dict[str, Any]:
    from practice_bench.agents.integrity import ImportGuard

    ImportGuard(request["allowed"]).install()
    try:
        return inspect(request)
    except BaseException as error:  # SystemExit and KeyboardInterrupt at import too
        text = f"{type(error).__name__}: {error}".replace("ValueError: ", "")
        return {"ok": False, "error": text[:2000]}


def main() -> None:
    answer_fd = int(sys.argv[1])
    request = json.loads(sys.stdin.read())
    os.dup2(2, 1)  # what the method prints goes to stderr, never to the answer
    if os.environ.get(ISOLATE_VARIABLE) != "1":
        with os.fdopen(answer_fd, "w") as answer:
            answer.write(json.dumps(_answer(request)))
        return
    from practice_bench.backends import isolation
    from practice_bench.backends.limits import RunLimits

    isolation.enter_run_namespaces()  # before anything starts a thread (torch, pandas)
    child = os.fork()
    if child == 0:
        code = 1
        try:
            isolation.seal_run(RunLimits(INSPECTION_S, INSPECTION_GIB).isolation())
            isolation.close_other_descriptors((answer_fd,))
            said = json.dumps(_answer(request))
            with os.fdopen(answer_fd, "w") as answer:
                answer.write(said)
            code = 0
        finally:
            os._exit(code)
    os.close(answer_fd)
    _, status = os.waitpid(child, 0)
    sys.exit(os.waitstatus_to_exitcode(status) & 0xFF)


if __name__ == "__main__":
    main()
