"""Markdown tables of trials.jsonl (trial.py's whole runs), in the order they were run.

python notebooks/study/v7_screen/table.py                     # every run
python notebooks/study/v7_screen/table.py --grouped --from 36   # a row a name, runs 36 on
python notebooks/study/v7_screen/table.py --file notebooks/study/v8_screen/trials.jsonl
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

HERE = Path(__file__).parent


def trials(start: int, path: Path = HERE / "trials.jsonl") -> list[dict[str, Any]]:
    """The runs of ``path`` from line ``start`` (1 is the first) on."""
    lines = path.read_text().splitlines()
    return [json.loads(text) for text in lines[start - 1 :]]


def every_run(lines: list[dict[str, Any]]) -> None:
    print(
        "| candidate | game | method | seed | changes (to v6 unless `base`) | CPU s | env steps "
        "| normalised |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for line in lines:
        changes = json.dumps(line["changes"], separators=(",", ":"))
        print(
            f"| `{line['name']}` | {line['game']} | {line['method']} | {line['seed']} | "
            f"`{changes}` | {line['cpu_s']:.0f} | {line['env_steps']:,} | "
            f"{line['normalised']:.3f} |"
        )


def grouped(lines: list[dict[str, Any]]) -> None:
    """A row for each (name, game, method): its seeds' normalised finals, their mean, and the
    mean CPU seconds and env steps of a run."""
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for line in lines:
        groups.setdefault((line["name"], line["game"], line["method"]), []).append(line)
    print("| candidate | game | method | seeds | normalised finals | mean | CPU s a run |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for (name, game, method), runs in groups.items():
        finals = [run["normalised"] for run in runs]
        seeds = ", ".join(str(run["seed"]) for run in runs)
        spent = sum(run["cpu_s"] for run in runs) / len(runs)
        print(
            f"| `{name}` | {game} | {method} | {seeds} | "
            f"{', '.join(f'{value:.3f}' for value in finals)} | "
            f"{sum(finals) / len(finals):.3f} | {spent:.0f} |"
        )


def main(argv: list[str]) -> None:
    start = int(argv[argv.index("--from") + 1]) if "--from" in argv else 1
    path = Path(argv[argv.index("--file") + 1]) if "--file" in argv else HERE / "trials.jsonl"
    (grouped if "--grouped" in argv else every_run)(trials(start, path))


if __name__ == "__main__":
    main(sys.argv[1:])
