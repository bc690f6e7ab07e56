"""PacMan speed: pacman_v1 decisions per second through learner_env, and anchors run alongside.

A *decision* is one pacman action with everything the env does until pacman acts again: the two
DirectionalGhosts' choices and moves (learner_env's default), the collision checks, the rewards,
infos and the observation (pixels, the feature grid, or the quick suite's direction features),
resets included, under uniformly random pacman actions in a match on the default "medium" layout.
Anchors measured in the same run, in alternating rounds: ALE MsPacman-v5 (one step: 4 emulator
frames, grayscale; needs the ``[compare]`` extra), and the bare rules of one pacman_v1 cycle
(pacman's move and both ghosts' DirectionalGhost moves on a PacmanState, no AEC env), which shows
what the adapter and the observation cost on top.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from . import Figure, at_least, benchmark
from .timing import interleaved_rates

ALE_ID = "ALE/MsPacman-v5"
PIXELS_TARGET = 5_000.0
FEATURES_TARGET = 10_000.0


def make_ale_mspacman() -> Any:
    import ale_py
    import gymnasium

    gymnasium.register_envs(ale_py)
    return gymnasium.make(ALE_ID, frameskip=4, obs_type="grayscale").unwrapped


def bare_rules_cycles_per_second(seconds: float, seed: int = 0) -> float:
    """Cycles per second of the rules alone: a random pacman move and two DirectionalGhost moves."""
    from practice_bench.games.pacman.layout import load_layout
    from practice_bench.games.pacman.policies import DirectionalGhost
    from practice_bench.games.pacman.rules import move_ghost, move_pacman
    from practice_bench.games.pacman.state import PLAYING, initial_state

    layout = load_layout("medium")
    rng = np.random.default_rng(seed)
    ghosts = [DirectionalGhost(), DirectionalGhost()]
    for ghost, ghost_rng in zip(ghosts, rng.spawn(2), strict=True):
        ghost.reset(ghost_rng)
    names = ("ghost_0", "ghost_1")
    actions = rng.integers(0, 5, size=4096).tolist()
    state = initial_state(layout, 2)
    cycles = 0
    start = time.perf_counter()
    deadline = start + seconds
    now = start
    while now < deadline:
        for action in actions:
            move_pacman(state, action)
            for index, ghost in enumerate(ghosts):
                move_ghost(state, index, ghost(state, names[index]))
            if state.outcome != PLAYING or state.pacman_moves >= 200:
                state = initial_state(layout, 2)
        cycles += len(actions)
        now = time.perf_counter()
    return cycles / (now - start)


def make_pacman(obs_type: str) -> Any:
    """A match on "medium" with two DirectionalGhosts (default arguments), seen by pacman."""
    from practice_bench.games import learner_env
    from practice_bench.games.pacman.policies import DirectionalGhost

    ghosts = {"ghost_0": DirectionalGhost(), "ghost_1": DirectionalGhost()}
    return learner_env("pacman", policies=ghosts, num_ghosts=2, obs_type=obs_type)


@benchmark("pacman")
def pacman_speed(seconds: float) -> list[Figure]:
    makers: dict[str, Any] = {
        "pacman_pixels": lambda: make_pacman("pixels"),
        "pacman_features": lambda: make_pacman("features"),
        "pacman_directions": lambda: make_pacman("directions"),  # the quick suite's
    }
    ale_note = ALE_ID
    try:
        make_ale_mspacman().close()
    except ImportError as error:
        ale_note = f"not measured: needs ale-py (pip install -e '.[compare]') ({error})"
    else:
        makers["ale_mspacman"] = make_ale_mspacman
    rates = interleaved_rates(makers, seconds)
    pixels = rates["pacman_pixels"]
    features = rates["pacman_features"]
    directions = rates["pacman_directions"]
    ale = rates.get("ale_mspacman")
    bare = bare_rules_cycles_per_second(seconds / 2)
    unit = "steps/s"
    return [
        at_least(
            "pacman_pixels_steps_per_s", pixels, PIXELS_TARGET, unit, "decisions/s (2 ghosts)"
        ),
        at_least(
            "pacman_features_steps_per_s", features, FEATURES_TARGET, unit, "decisions/s (2 ghosts)"
        ),
        at_least(
            "pacman_directions_steps_per_s",
            directions,
            FEATURES_TARGET,
            unit,
            "decisions/s (2 ghosts; the quick suite's 22 direction features)",
        ),
        Figure("ale_mspacman_steps_per_s", ale, unit, note=ale_note),
        Figure(
            "pacman_pixels_over_ale_mspacman",
            None if ale is None else pixels / ale,
            "ratio",
            note="pacman_v1 pixels decisions per ALE MsPacman-v5 step",
        ),
        Figure("pacman_bare_rules_cycles_per_s", bare, unit, note="rules of one cycle, no env"),
        Figure(
            "pacman_features_decision_in_bare_cycles",
            bare / features,
            "ratio",
            note="cost of one features decision in bare rule cycles",
        ),
        Figure(
            "pacman_directions_decision_in_bare_cycles",
            bare / directions,
            "ratio",
            note="cost of one directions decision in bare rule cycles",
        ),
    ]
