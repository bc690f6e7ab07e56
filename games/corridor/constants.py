"""The corridor's fixed geometry: its cells and where the trash pile and the bin stand."""

from __future__ import annotations

LENGTH = 8  # cells, X = 0 .. 7
TRASH_X = 0  # the trash pile: an agent here without trash picks some up one step later
BIN_X = LENGTH - 1  # the bin: trash carried here is delivered, and gone one step later
