"""What each shipped suite has released: its current version's digest (tests fail when content
and digest differ) and each game's score anchors.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from types import MappingProxyType

from .model import GameEntry

# Each game's (random_score, reference_score) in each shipped suite: the mean match return of a
# uniformly random player and of the game's scripted reference player in the suite's match env on
# its seeds, measured as practice_bench.anchors defines (`practice-bench anchors --suite NAME`
# re-measures them; tests/harness/test_anchors.py checks them).
ANCHORS: Mapping[str, Mapping[str, tuple[float, float]]] = MappingProxyType(
    {
        "smoke": {"corridor": (0.58, 3.38), "pong": (-0.8, 0.7), "pacman": (-484.33, 365.4)},
        "quick": {
            "corridor": (0.57, 3.35),
            "pong": (-18.82, 17.44),
            "pacman": (-477.33, 726.03),
        },
        "paper": {
            "corridor": (0.56, 3.34),
            "pong": (-18.96, 17.56),
            "pacman": (-477.23, 729.29),
        },
        "repro": {
            "corridor": (0.56, 3.34),
            "pong": (-18.96, 17.56),
            "pacman": (-477.23, 729.29),
        },
    }
)


def _anchored(suite: str, games: Mapping[str, GameEntry]) -> dict[str, GameEntry]:
    """``games`` with the anchors ANCHORS records for ``suite``."""
    anchors = ANCHORS[suite]
    return {
        name: dataclasses.replace(
            entry, random_score=anchors[name][0], reference_score=anchors[name][1]
        )
        for name, entry in games.items()
    }


# The digest of each shipped suite's current version (tests fail when content and digest differ).
RELEASED: Mapping[str, tuple[int, str]] = MappingProxyType(
    {
        "smoke": (3, "2658eb8d39e141d4"),
        "quick": (7, "0df89ee7d5265f58"),
        "paper": (3, "f971ec96a8d9ce9a"),
        "repro": (1, "9d4478152d4abb4b"),
    }
)
