"""A prefix of one quick-suite run in this process: its CPU seconds and a digest of its match
returns and final parameters, to compare two trees of the code side by side, bit for bit.

    python notebooks/study/v7_screen/prefix_digest.py pacman meta_gradient 100 [kept]

``kept`` first sets the allocator as every run's process has it since 2026-12-24
(practice_bench/backends/allocator.py; a tree before that has no such module).
"""

from __future__ import annotations

import hashlib
import sys
import time

from practice_bench.suites import get_suite
from practice_bench.threads import set_torch_threads
from practice_bench.training import RunConfig, Session


def main() -> None:
    game, method, matches = sys.argv[1], sys.argv[2], int(sys.argv[3])
    if "kept" in sys.argv[4:]:
        from practice_bench.backends.allocator import keep_freed_memory

        assert keep_freed_memory()
    set_torch_threads()
    entry = get_suite("quick").games[game]
    config = RunConfig(
        schedule=entry.schedule.replace(matches=matches),
        method=method,
        seed=100,
        learner=entry.learner,
        learner_options=dict(entry.learner_options),
        method_options=dict(entry.method_options.get(method, {})),
    )
    session = Session(config)
    digest = hashlib.sha256()
    started = time.process_time()
    for block in range(session.blocks):
        for record in session.play_block(block):
            digest.update(repr(record.match_return).encode())
    spent = time.process_time() - started
    for parameter in session.learner.params.values():
        digest.update(parameter.detach().numpy().tobytes())
    print(
        f"{game} {method} {matches}: {spent:.2f} s CPU {session.env_steps} steps "
        f"{1e6 * spent / session.env_steps:.1f} us/step digest {digest.hexdigest()[:16]}"
    )


if __name__ == "__main__":
    main()
