"""Drawing helpers shared by the games. pygame is imported here, late, and only for drawing."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np


def import_pygame() -> Any:
    """Import pygame, or say clearly how to get it; games call this only when drawing."""
    try:
        import pygame
    except ImportError as error:  # pragma: no cover - pygame is a declared dependency
        raise ImportError(
            "rendering needs pygame: pip install pygame (observations do not need it)"
        ) from error
    return pygame


_fonts: dict[int, Any] = {}


def font(size: int) -> Any:
    """pygame's default font at ``size``, cached; rebuilt after anyone called ``pygame.quit()``
    (other envs do, in their ``close``), which invalidates every Font object made before."""
    pygame = import_pygame()
    if not pygame.font.get_init():
        pygame.font.init()
        _fonts.clear()
    if size not in _fonts:
        _fonts[size] = pygame.font.Font(None, size)
    return _fonts[size]


def surface_to_rgb(surface: Any) -> np.ndarray:
    """A pygame Surface as an H x W x 3 uint8 array (pygame stores columns first)."""
    pygame = import_pygame()
    return np.ascontiguousarray(np.transpose(pygame.surfarray.pixels3d(surface), (1, 0, 2)))


class HumanWindow:
    """A pygame window that shows rgb frames at a fixed rate (render_mode="human")."""

    def __init__(self, title: str, fps: int, scale: int = 1) -> None:
        self._pygame = import_pygame()
        self._title = title
        self._fps = fps
        self._scale = scale
        self._screen: Any = None
        self._clock: Any = None

    def show(self, frame: np.ndarray) -> None:
        pygame = self._pygame
        height, width = frame.shape[:2]
        size = (width * self._scale, height * self._scale)
        if self._screen is None:
            pygame.display.init()
            pygame.display.set_caption(self._title)
            self._screen = pygame.display.set_mode(size)
            self._clock = pygame.time.Clock()
        surface = pygame.surfarray.make_surface(np.transpose(frame, (1, 0, 2)))
        if self._scale != 1:
            surface = pygame.transform.scale(surface, size)
        self._screen.blit(surface, (0, 0))
        pygame.event.pump()
        pygame.display.flip()
        self._clock.tick(self._fps)

    def close(self) -> None:
        if self._screen is not None:
            self._pygame.display.quit()
            self._screen = None


def save_png(frame: np.ndarray, path: Any) -> None:
    """Write an H x W x 3 (or H x W grayscale) uint8 frame to a PNG file, atomically: a
    temporary file beside it, renamed over it (the harness's atomic_write is not importable
    from the games, which depend on nothing of the harness)."""
    from matplotlib import image

    path = Path(path)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(handle)
    try:
        if frame.ndim == 2:
            image.imsave(temporary, frame, cmap="gray", vmin=0, vmax=255, format="png")
        else:
            image.imsave(temporary, frame, format="png")
        os.chmod(temporary, 0o644)  # as an ordinary file, not mkstemp's owner-only 0600
        descriptor = os.open(temporary, os.O_RDONLY)
        try:  # on disk before the rename, so that a crash leaves the old file or the new one
            os.fsync(descriptor)
        finally:
            os.close(descriptor)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
