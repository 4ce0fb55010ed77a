"""The letters printed on the blocks' and containers' top faces, as the scene paints them.

A top face is a ``GLYPH_PX`` square of one grey level (black or white) with the letter in the
other. The letters' ink masks are the atlas ``vgp/data/glyphs.npz``, drawn once by vision's
glyph renderer (:func:`vgp.vision.letters.glyph_atlas`, OpenCV's Hershey font with the clean
rendering's sizes): the scene's letters are those the recogniser was trained on, and neither
the scene nor this module needs OpenCV. A test keeps the atlas equal to vision's drawing.
"""

from __future__ import annotations

from enum import Enum
from functools import cache
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from vgp.errors import VgpError

Image = NDArray[np.uint8]

GLYPH_PX = 128  # side of a face in the atlas [px]
GLYPH_ATLAS = Path(__file__).resolve().parents[1] / "data" / "glyphs.npz"


class Colour(Enum):
    """Colour of a block's top face."""

    BLACK = "black"
    WHITE = "white"


#: Grey levels (face, ink) of a clean face: a white letter on black, a black one on white.
FACE_LEVELS: dict[Colour, tuple[float, float]] = {
    Colour.BLACK: (30.0, 235.0),
    Colour.WHITE: (230.0, 25.0),
}


class GlyphError(VgpError):
    """A symbol the glyph atlas does not hold, or an atlas that cannot be read."""


@cache
def _atlas() -> dict[str, NDArray[np.uint8]]:
    try:
        with np.load(GLYPH_ATLAS) as z:
            return {k: np.asarray(z[k], np.uint8) for k in z.files}
    except (OSError, ValueError) as e:
        raise GlyphError(f"cannot read the glyph atlas {GLYPH_ATLAS}: {e}") from None


def glyph_mask(symbol: str) -> NDArray[np.uint8]:
    """Ink mask (``GLYPH_PX`` square, 0..255, 255 = ink) of ``symbol`` centred on a face;
    ``"blank"`` has no ink."""
    if symbol == "blank":
        return np.zeros((GLYPH_PX, GLYPH_PX), np.uint8)
    atlas = _atlas()
    if symbol not in atlas:
        raise GlyphError(f"no glyph for {symbol!r}; the atlas holds {' '.join(sorted(atlas))}")
    return atlas[symbol]


def shade(mask: NDArray[np.uint8], colour: Colour) -> Image:
    """A face (RGB) of ``colour`` with ink where ``mask`` says (0..255)."""
    face, ink = FACE_LEVELS[colour]
    grey = face + (ink - face) * (mask.astype(np.float32) / 255.0)
    return np.repeat(np.clip(grey, 0, 255).astype(np.uint8)[:, :, None], 3, axis=2)


def face_texture(symbol: str, colour: Colour) -> Image:
    """A clean top face (RGB, ``GLYPH_PX`` square, image up = the letter's up): ``symbol`` (a
    letter of the atlas, or ``"blank"``) on a ``colour`` face."""
    return shade(glyph_mask(symbol), colour)
