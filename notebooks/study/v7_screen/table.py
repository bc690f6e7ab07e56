"""Markdown table of trials.jsonl (trial.py's whole runs), in the order they were run.

python notebooks/study/v7_screen/table.py
"""

from __future__ import annotations

import json
from pathlib import Path

HERE = Path(__file__).parent


def main() -> None:
    print("| candidate | game | method | seed | changes to v6 | CPU s | env steps | normalised |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for text in (HERE / "trials.jsonl").read_text().splitlines():
        line = json.loads(text)
        changes = json.dumps(line["changes"], separators=(",", ":"))
        print(
            f"| `{line['name']}` | {line['game']} | {line['method']} | {line['seed']} | "
            f"`{changes}` | {line['cpu_s']:.0f} | {line['env_steps']:,} | "
            f"{line['normalised']:.3f} |"
        )


if __name__ == "__main__":
    main()
