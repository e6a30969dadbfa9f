"""Colour words for what perception sees: the nearest of a few basic colour names to an RGB
colour, measured in CIELAB (opencv's conversion), where equal distances look about equally
different."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

COLOUR_WORDS: dict[str, tuple[int, int, int]] = {
    "red": (200, 30, 40),
    "orange": (240, 140, 30),
    "yellow": (240, 220, 40),
    "green": (60, 170, 70),
    "blue": (40, 100, 220),
    "purple": (130, 60, 170),
    "pink": (240, 130, 180),
    "brown": (140, 90, 50),
    "white": (240, 240, 235),
    "grey": (128, 128, 128),
    "black": (20, 20, 20),
}
"""The colour words and a typical sRGB colour of each [0-255]."""


def _lab(rgb: np.ndarray) -> np.ndarray:
    """(N, 3) sRGB in [0, 1] -> (N, 3) CIELAB."""
    pixels = np.asarray(rgb, dtype=np.float32).reshape(1, -1, 3)
    return np.asarray(cv2.cvtColor(pixels, cv2.COLOR_RGB2LAB)).reshape(-1, 3)


_WORDS = tuple(COLOUR_WORDS)
_REFERENCE = _lab(np.array(list(COLOUR_WORDS.values()), dtype=np.float32) / 255.0)


def colour_word(rgb: Sequence[float]) -> str:
    """The colour word nearest to ``rgb`` (red, green, blue in [0, 1]; an alpha after them is
    ignored)."""
    lab = _lab(np.asarray(rgb[:3], dtype=np.float32).reshape(1, 3))[0]
    return _WORDS[int(np.argmin(np.linalg.norm(_REFERENCE - lab, axis=1)))]
