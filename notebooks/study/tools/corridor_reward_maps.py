"""The corridor's learned practice reward over position x has-trash, by the paper's procedure.

"We do this by pausing the update of the policy at two different points during learning (Match 1
and Match 200), and allowing the intrinsic reward parameters to be updated (via additional samples
of match and practice experience) until they converge" (the paper, "Visualization of learned
intrinsic practice rewards"). For each point this module trains a fresh meta_gradient run (the
same seed) for that many matches, pauses its policy (the value baselines keep learning), keeps
playing the schedule's blocks so that η keeps learning, and reads r_η over the 16 states once the
map stops changing. Run it as::

    practice-bench experiment corridor-reward-maps --out DIR --seeds 0-2 --learning-rate 0.0003

It writes DIR/corridor_reward_maps.png (a heatmap per seed and point: top row carrying trash,
bottom row not, X = 0 .. 7; black lowest, white highest) and DIR/corridor_reward_maps.json (the
maps at the pause and converged, how many paused blocks that took, and whether it converged: no
state moved by more than the tolerance over the last ``check_every`` blocks).
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from practice_bench.games.corridor import LENGTH
from practice_bench.plots import save_figure
from practice_bench.results import atomic_write
from practice_bench.suites import paper_schedule
from practice_bench.training import RunConfig, Session

# The 16 corridor states as observations [X, has_trash]: the trash row first, as the paper draws.
STATES = torch.tensor(
    [[x, trash] for trash in (1.0, 0.0) for x in range(LENGTH)], dtype=torch.float32
)


def reward_map(session: Session) -> np.ndarray:
    """r_η of arriving in each state, in practice: [2, 8], row 0 carrying trash, row 1 not."""
    network = getattr(session.method, "reward_network", None)
    if network is None:
        raise ValueError(f"method {session.config.method!r} has no reward network to map")
    with torch.no_grad():
        return network(STATES, practice=True).squeeze(1).double().numpy().reshape(2, LENGTH)


@dataclasses.dataclass(frozen=True)
class RewardMap:
    """The practice reward at one point of learning."""

    seed: int
    at_match: int  # matches played before the pause
    at_pause: np.ndarray  # [2, 8] the reward as learning left it
    converged: np.ndarray  # [2, 8] after η kept learning with the policy paused
    blocks: int  # paused blocks (practice + match) played
    did_converge: bool  # the last check moved no state by more than the tolerance
    match_return: float  # mean match return of the paused policy over the paused blocks


def converged_reward_map(
    config: RunConfig,
    at_match: int,
    check_every: int = 200,
    tolerance: float = 0.01,
    max_blocks: int = 3000,
    learning_rate: float | None = None,
) -> RewardMap:
    """Train ``config`` for ``at_match`` matches, pause the policy, let η converge; map it.

    Every ``check_every`` paused blocks the map is compared with the previous check; it has
    converged when no state moved by more than ``tolerance``. ``learning_rate`` replaces η's
    step size for the paused phase (default: the method's own).
    """
    session = Session(config)
    try:
        for index in range(at_match):
            session.play_block(index)
        at_pause = reward_map(session)
        session.learner.paused = True
        if learning_rate is not None:
            options = dataclasses.replace(session.method.options, learning_rate=learning_rate)
            session.method.options = options
        previous, blocks, converged, returns = at_pause, 0, False, []
        while blocks < max_blocks and not converged:
            for _ in range(check_every):
                (record,) = session.play_block(at_match + blocks)  # REINFORCE: one per block
                returns.append(record.match_return)
                blocks += 1
            current = reward_map(session)
            converged = float(np.abs(current - previous).max()) <= tolerance
            previous = current
        return RewardMap(
            config.seed, at_match, at_pause, previous, blocks, converged, float(np.mean(returns))
        )
    finally:
        session.close()


def plot_reward_maps(maps: Sequence[RewardMap], path: str | Path, title: str = "") -> Path:
    """Heatmaps of converged practice rewards, values written in the cells: one row of panels per
    seed, one column per point of learning (``maps`` ordered seed by seed, point by point)."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    seeds = list(dict.fromkeys(entry.seed for entry in maps))
    points = list(dict.fromkeys(entry.at_match for entry in maps))
    figure, axes = plt.subplots(
        len(seeds),
        len(points),
        figsize=(6.2 * len(points), 1.9 * len(seeds) + 0.4),
        squeeze=False,
    )
    for entry in maps:
        axis = axes[seeds.index(entry.seed), points.index(entry.at_match)]
        values = entry.converged
        image = axis.imshow(values, cmap="gray", aspect="equal")
        for (row, x), value in np.ndenumerate(values):
            shade = (value - values.min()) / max(np.ptp(values), 1e-12)
            axis.text(
                x,
                row,
                f"{value:+.2f}",
                ha="center",
                va="center",
                fontsize=7,
                color="black" if shade > 0.5 else "white",
            )
        axis.set_xticks(range(LENGTH), [f"X={x}" for x in range(LENGTH)], fontsize=7)
        axis.set_yticks([0, 1], ["trash", "no trash"], fontsize=7)
        state = "converged" if entry.did_converge else "not converged"
        axis.set_title(
            f"seed {entry.seed}, match {entry.at_match}: {state} after {entry.blocks} blocks\n"
            f"paused policy's match return {entry.match_return:.2f}",
            fontsize=8,
        )
        figure.colorbar(image, ax=axis, fraction=0.025, pad=0.02)
    if title:
        figure.suptitle(title, fontsize=10)
    figure.tight_layout()
    path = save_figure(figure, Path(path))
    plt.close(figure)
    return path


def _to_json(maps: Sequence[RewardMap], settings: dict[str, Any]) -> dict[str, Any]:
    return {
        "settings": settings,
        "rows": ["trash", "no trash"],
        "maps": [
            {
                **{
                    k: v
                    for k, v in dataclasses.asdict(m).items()
                    if k not in ("at_pause", "converged")
                },
                "at_pause": m.at_pause.round(4).tolist(),
                "converged": m.converged.round(4).tolist(),
            }
            for m in maps
        ],
    }


def map_rewards(
    out: Path,
    seeds: Sequence[int],
    points: Sequence[int],
    check_every: int = 200,
    tolerance: float = 0.01,
    max_blocks: int = 3000,
    learning_rate: float | None = None,
    match_samples: str = "next",
    say: Any = print,
) -> list[Path]:
    """Map the corridor's learned practice reward of meta_gradient runs at ``points`` (matches
    played before the pause) for each seed; write the PNG and the JSON into ``out``, saying each
    map as it is made through ``say``."""
    if any(point < 0 for point in points):
        raise ValueError(f"points {list(points)}: match counts must be >= 0")

    def config(seed: int) -> RunConfig:
        return RunConfig(
            paper_schedule("corridor", max(points)),
            "meta_gradient",
            seed,
            {"match_samples": match_samples},
        )

    maps = []
    for seed in seeds:
        for point in points:
            entry = converged_reward_map(
                config(seed), point, check_every, tolerance, max_blocks, learning_rate
            )
            maps.append(entry)
            say(
                f"seed {seed}, match {point}: {entry.blocks} paused blocks, "
                f"converged={entry.did_converge}, paused match return {entry.match_return:.2f}"
            )
            for label, row in zip(("trash   ", "no trash"), entry.converged, strict=True):
                say(f"  {label} " + " ".join(f"{v:+.2f}" for v in row))
    png = plot_reward_maps(maps, out / "corridor_reward_maps.png", "meta_gradient practice reward")
    settings = {
        "seeds": list(seeds),
        "at": list(points),
        "check_every": check_every,
        "tolerance": tolerance,
        "max_blocks": max_blocks,
        "learning_rate": learning_rate,
        "match_samples": match_samples,
        "config": config(0).to_dict(),
    }
    table = out / "corridor_reward_maps.json"
    text = json.dumps(_to_json(maps, settings), indent=2)
    atomic_write(table, lambda temporary: temporary.write_text(text))
    return [png, table]
