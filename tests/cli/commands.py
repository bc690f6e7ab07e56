"""Command lines the bad-input tests share: a smoke corridor sweep, a smoke suite file changed."""

from __future__ import annotations

import json
from pathlib import Path


def corridor(out: Path | str, *args: str) -> list[str]:
    return ["run", "--suite", "smoke", "--games", "corridor", "--methods", "match_only",
            "--seeds", "0", "--out", str(out), *args]  # fmt: skip


def smoke_file(tmp_path: Path, change) -> Path:  # type: ignore[no-untyped-def]
    from practice_bench.suites import get_suite

    data = json.loads(get_suite("smoke").to_json())
    change(data)
    path = tmp_path / "suite.json"
    path.write_text(json.dumps(data))
    return path
