"""The games' drawing helpers: frames written as PNG files atomically."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from practice_bench.games.render import save_png


def test_a_png_is_written_whole_or_not_at_all(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    path = tmp_path / "frame.png"
    save_png(np.zeros((4, 6, 3), dtype=np.uint8), path)
    before = path.read_bytes()
    assert before[:8] == b"\x89PNG\r\n\x1a\n"
    save_png(np.full((4, 6), 255, dtype=np.uint8), tmp_path / "gray.png")
    assert (tmp_path / "gray.png").read_bytes()[:4] == b"\x89PNG"

    def crash(source: str, target: str) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", crash)  # the write stops before its rename
    with pytest.raises(OSError, match="No space left"):
        save_png(np.full((4, 6, 3), 255, dtype=np.uint8), path)
    assert path.read_bytes() == before, "the old frame is kept whole"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frame.png", "gray.png"], "no leftovers"
