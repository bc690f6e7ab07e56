"""The corridor's fixed numbers: its cells, where the trash pile and the bin stand, its actions."""

from __future__ import annotations

LENGTH = 8  # cells, X = 0 .. 7
TRASH_X = 0  # the trash pile: an agent here without trash picks some up one step later
BIN_X = LENGTH - 1  # the bin: trash carried here is delivered, and gone one step later

LEFT, RIGHT = 0, 1  # the two actions
ACTION_MEANINGS = ("left", "right")

# The paper's uniform episode lengths, inclusive: the env's default min_length and max_length.
DEFAULT_MIN_LENGTH, DEFAULT_MAX_LENGTH = 45, 50
