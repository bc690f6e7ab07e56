"""Issue 34's checks of the quick v7 candidate on its evaluation seeds, as Markdown (checks.md
is its output).

    python notebooks/study/v7_candidate/checks.py > notebooks/study/v7_candidate/checks.md
    python notebooks/study/v7_candidate/checks.py DIR   # another evaluation's folder

1. match_only ends at least halfway from the random to the reference player in Pong and PacMan:
   the whole 95 % interval of the mean normalised final (0 = the random player's mean match
   return, 1 = the reference player's, the suite's anchors) above 0.5.
2. The comparisons quick v6 separates with intervals come out the same way: P(> match_only) on
   the final, whose whole interval v6 puts above 0.5 (extra_matches in PacMan) or below it
   (random_reward in PacMan).
The intervals are the report's: 95 % stratified bootstrap, 2,000 resamples, seed 0.
"""

from __future__ import annotations

import sys
from pathlib import Path

from practice_bench.bootstrap import batched_mean, probability_of_improvement, stratified_bootstrap
from practice_bench.report import run_scores
from practice_bench.results import load_results, read_suite_record
from practice_bench.suites import Suite

HERE = Path(__file__).parent
HALFWAY = 0.5
# (game, method, the side of 0.5 that quick v6's whole P(> match_only) interval is on)
V6_SEPARATED = (("pacman", "extra_matches", "above"), ("pacman", "random_reward", "below"))


def main(argv: list[str]) -> int:
    folder = Path(argv[0]) if argv else HERE
    results = load_results(folder)
    # The candidate as its sweep ran it (the harness keeps the suite with its results).
    suite = Suite.from_dict(read_suite_record(folder)["suite"])
    versions = set(results["suite_version"])
    if versions != {suite.version}:
        raise SystemExit(f"{folder} holds quick v{sorted(versions)}, not v{suite.version}")
    scores = run_scores(results)
    lines = [
        f"Checks of quick v{suite.version} (digest {suite.digest}) on seeds "
        f"{', '.join(map(str, suite.seeds))} (`python notebooks/study/v7_candidate/checks.py"
        f"{' ' + argv[0] if argv else ''}`).",
        "",
        "| check | figure [95 % CI] | needed | met |",
        "| --- | --- | --- | --- |",
    ]
    for game in ("pong", "pacman"):
        entry = suite.entry(game)
        low, high = entry.random_score, entry.reference_score
        finals = scores.query("game == @game and method == 'match_only'")["final"].to_numpy()
        normalised = (finals - low) / (high - low)
        estimate = stratified_bootstrap([normalised], batched_mean)
        met = estimate.low > HALFWAY
        lines.append(
            f"| {game}: match_only's normalised final ({len(finals)} seeds; random {low:g}, "
            f"reference {high:g}) | {estimate.value:.3f} [{estimate.low:.3f}, "
            f"{estimate.high:.3f}] | whole interval above {HALFWAY} | {'yes' if met else 'no'} |"
        )
    for game, method, side in V6_SEPARATED:
        mine = scores.query("game == @game and method == @method")["final"].to_numpy()
        base = scores.query("game == @game and method == 'match_only'")["final"].to_numpy()
        estimate = probability_of_improvement([mine], [base])
        met = estimate.low > 0.5 if side == "above" else estimate.high < 0.5
        lines.append(
            f"| {game}: P({method} > match_only) on the final ({len(mine)} against "
            f"{len(base)} seeds) | {estimate.value:.2f} [{estimate.low:.2f}, "
            f"{estimate.high:.2f}] | whole interval {side} 0.5, as in v6 | "
            f"{'yes' if met else 'no'} |"
        )
    print("\n".join(lines))
    return 0 if all(line.endswith("yes |") for line in lines[4:]) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
