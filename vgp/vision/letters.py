"""Synthetic top views of the board: block faces with letters, empty cells, foreign symbols.

The recogniser is trained only on these images, so they must cover what the MuJoCo camera
will show: a block's top face (black with a white letter, or white with a black letter) a
little rotated and shifted in its cell, shadows, visible block sides, a board with grid
lines, uneven light, blur, noise and a slightly wrong rectification. Everything is drawn from
one ``numpy.random.Generator`` so a seed fixes the data set.

Images are RGB ``uint8`` (MuJoCo's order); ``cv2`` only draws, so the order does not matter
to it. The clean glyphs (:func:`clean_glyph`) are the letters the scene paints on its blocks:
:mod:`vgp.world.glyphs` holds them as an atlas, ``glyph_atlas()`` saved with
``numpy.savez_compressed``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from vgp.vision import VisionError
from vgp.world.glyphs import FACE_LEVELS, GLYPH_PX, Colour

Image = NDArray[np.uint8]

BLACK_LETTERS: tuple[str, ...] = ("A", "V", "S", "K", "P", "F")
WHITE_LETTERS: tuple[str, ...] = ("X", "Y", "Z", "T", "U", "W")
LETTERS: tuple[str, ...] = BLACK_LETTERS + WHITE_LETTERS
#: The paper's mixed pieces labelling; the port domain allows any letter on any block.
LETTER_COLOURS: dict[str, Colour] = {
    **dict.fromkeys(BLACK_LETTERS, Colour.BLACK),
    **dict.fromkeys(WHITE_LETTERS, Colour.WHITE),
}

SHAPES: tuple[str, ...] = (
    "circle", "ring", "triangle", "square", "plus", "star", "diamond", "bars", "arrow", "blank",
)
#: Symbols that are not one of the twelve letters: the recogniser must reject them.
UNKNOWN_SYMBOLS: tuple[str, ...] = (
    tuple(c for c in "BCDEGHIJLMNOQR" if c not in LETTERS) + tuple("0123456789") + SHAPES
)

_FONTS: tuple[int, ...] = (
    cv2.FONT_HERSHEY_SIMPLEX,
    cv2.FONT_HERSHEY_DUPLEX,
    cv2.FONT_HERSHEY_COMPLEX,
    cv2.FONT_HERSHEY_TRIPLEX,
)
_SUPERSAMPLE = 3


@dataclass(frozen=True)
class Block:
    """A block seen from above: its symbol, face colour and pose in its cell.

    ``dx``/``dy`` are the offset of the face centre from the cell centre [cells], +x right,
    +y down (image rows); ``angle_deg`` is the yaw, counter-clockwise in the image.
    """

    symbol: str
    colour: Colour
    dx: float = 0.0
    dy: float = 0.0
    angle_deg: float = 0.0


@dataclass(frozen=True)
class CellTruth:
    """What a cell really holds, for training labels and tests.

    ``kind`` is ``"empty"``, ``"block"`` (a block resting in this cell) or ``"ambiguous"``
    (part of a block that sits half-way between this cell and a neighbour); ``offset`` is
    then the distance of that block's centre from this cell's centre [cells].
    """

    kind: str
    colour: Colour | None = None
    symbol: str | None = None
    offset: float = 0.0


@dataclass(frozen=True)
class Augment:
    """Ranges of the random variation; ``Augment.none()`` renders a clean board."""

    face_frac: tuple[float, float] = (0.68, 0.86)  # face side / cell side
    glyph_frac: tuple[float, float] = (0.45, 0.68)  # glyph height / face side
    stroke_frac: tuple[float, float] = (0.045, 0.09)  # stroke width / face side
    glyph_shift: float = 0.05  # [face sides]
    angle_deg: float = 12.0
    offset: float = 0.10  # placement error [cells]
    gain: tuple[float, float] = (0.88, 1.12)
    bias: float = 6.0  # [grey levels]
    gradient: float = 0.08  # relative brightness change across the board
    channel_gain: float = 0.04
    blur_sigma: tuple[float, float] = (0.0, 1.0)  # [px at 50 px per cell]
    noise_sigma: tuple[float, float] = (0.0, 6.0)  # [grey levels]
    corner_jitter: float = 0.05  # rectification error per board corner [cells]
    shadow: float = 0.35  # max darkening of the board next to a block
    side_px: float = 3.0  # max visible width of a block's side [px at 50 px per cell]

    @staticmethod
    def none() -> Augment:
        """No variation: a centred, upright, noise-free rendering (for textures and tests)."""
        return Augment(
            face_frac=(0.78, 0.78), glyph_frac=(0.6, 0.6), stroke_frac=(0.07, 0.07),
            glyph_shift=0.0, angle_deg=0.0, offset=0.0, gain=(1.0, 1.0), bias=0.0,
            gradient=0.0, channel_gain=0.0, blur_sigma=(0.0, 0.0), noise_sigma=(0.0, 0.0),
            corner_jitter=0.0, shadow=0.0, side_px=0.0,
        )


def _uniform(rng: np.random.Generator, lo_hi: tuple[float, float]) -> float:
    lo, hi = lo_hi
    return float(rng.uniform(lo, hi)) if hi > lo else float(lo)


def _pick(rng: np.random.Generator | None, lo_hi: tuple[float, float]) -> float:
    """A random value in the range, or its low end for a clean rendering."""
    return _uniform(rng, lo_hi) if rng is not None else float(lo_hi[0])


def _face_levels(colour: Colour, rng: np.random.Generator | None) -> tuple[float, float]:
    """Grey level of the face and of the ink drawn on it."""
    if rng is None:
        return FACE_LEVELS[colour]
    if colour is Colour.BLACK:
        return rng.uniform(12, 55), rng.uniform(215, 250)
    return rng.uniform(215, 248), rng.uniform(8, 50)


def _draw_shape(mask: NDArray[np.uint8], name: str, size: int, thick: int) -> None:
    """Draw a non-letter symbol into a square ``size`` mask (255 = ink)."""
    c = size // 2
    r = int(size * 0.42)
    if name == "circle":
        cv2.circle(mask, (c, c), int(r * 0.8), 255, -1, cv2.LINE_AA)
    elif name == "ring":
        cv2.circle(mask, (c, c), r, 255, thick, cv2.LINE_AA)
    elif name == "triangle":
        pts = np.array([[c, c - r], [c + r, c + r], [c - r, c + r]], np.int32)
        cv2.polylines(mask, [pts], True, 255, thick, cv2.LINE_AA)
    elif name == "square":
        cv2.rectangle(mask, (c - r, c - r), (c + r, c + r), 255, thick, cv2.LINE_AA)
    elif name == "plus":
        cv2.line(mask, (c, c - r), (c, c + r), 255, thick, cv2.LINE_AA)
        cv2.line(mask, (c - r, c), (c + r, c), 255, thick, cv2.LINE_AA)
    elif name == "star":
        ang = [math.pi / 2 + k * 4 * math.pi / 5 for k in range(5)]
        pts = np.array([[c + r * math.cos(a), c - r * math.sin(a)] for a in ang], np.int32)
        cv2.polylines(mask, [pts], True, 255, thick, cv2.LINE_AA)
    elif name == "diamond":
        pts = np.array([[c, c - r], [c + r, c], [c, c + r], [c - r, c]], np.int32)
        cv2.fillPoly(mask, [pts], 255, cv2.LINE_AA)
    elif name == "bars":
        for y in (c - r // 2, c + r // 2):
            cv2.line(mask, (c - r, y), (c + r, y), 255, thick, cv2.LINE_AA)
    elif name == "arrow":
        cv2.arrowedLine(mask, (c - r, c + r), (c + r, c - r), 255, thick, cv2.LINE_AA, 0, 0.4)
    elif name != "blank":
        raise VisionError(f"unknown symbol {name!r}; symbols are letters, digits or {SHAPES}")


def _glyph_mask(
    symbol: str, side: int, aug: Augment, rng: np.random.Generator | None
) -> NDArray[np.uint8]:
    """Ink mask (0..255) of ``symbol`` centred on a face of ``side`` pixels."""
    glyph_h = side * _pick(rng, aug.glyph_frac)
    thick = max(1, round(side * _pick(rng, aug.stroke_frac)))
    big = 2 * side
    work = np.zeros((big, big), np.uint8)
    if len(symbol) == 1:
        font = _FONTS[int(rng.integers(len(_FONTS)))] if rng is not None else _FONTS[0]
        (_, base_h), _ = cv2.getTextSize(symbol, font, 1.0, 1)
        scale = glyph_h / base_h
        (tw, th), _ = cv2.getTextSize(symbol, font, scale, thick)
        org = ((big - tw) // 2, (big + th) // 2)
        cv2.putText(work, symbol, org, font, scale, 255, thick, cv2.LINE_AA)
    else:
        _draw_shape(work, symbol, int(glyph_h), thick)
    out = np.zeros((side, side), np.uint8)
    x0, y0, bw, bh = cv2.boundingRect(work)
    if bw == 0 or bh == 0:
        return out
    crop = work[y0 : y0 + bh, x0 : x0 + bw]
    h, w = crop.shape
    if h > side or w > side:  # a wide glyph: shrink to fit the face
        f = min(side / h, side / w) * 0.95
        size = (max(1, int(w * f)), max(1, int(h * f)))
        crop = np.asarray(cv2.resize(crop, size, interpolation=cv2.INTER_AREA), np.uint8)
        h, w = crop.shape
    shift = aug.glyph_shift * side
    sx, sy = rng.uniform(-shift, shift, 2) if rng is not None and shift > 0 else (0.0, 0.0)
    top = int(np.clip(round((side - h) / 2 + sy), 0, side - h))
    left = int(np.clip(round((side - w) / 2 + sx), 0, side - w))
    out[top : top + h, left : left + w] = crop
    return out


def clean_glyph(symbol: str, side_px: int = GLYPH_PX) -> NDArray[np.uint8]:
    """Ink mask (0..255) of ``symbol`` on a clean face of ``side_px`` (``Augment.none()``: the
    first font, centred, the middle of the training's glyph sizes and stroke widths)."""
    return _glyph_mask(symbol, side_px, Augment.none(), None)


def glyph_atlas() -> dict[str, NDArray[np.uint8]]:
    """The twelve letters' clean glyphs at ``GLYPH_PX``: the atlas the scene paints from
    (``vgp/data/glyphs.npz``, :mod:`vgp.world.glyphs`)."""
    return {letter: clean_glyph(letter) for letter in LETTERS}


def _render_face(
    block: Block, side: int, aug: Augment, rng: np.random.Generator | None
) -> NDArray[np.float32]:
    """Grey-level face image (float) at ``side`` pixels, antialiased by supersampling."""
    ss = side * _SUPERSAMPLE
    mask = _glyph_mask(block.symbol, ss, aug, rng)
    small = cv2.resize(mask, (side, side), interpolation=cv2.INTER_AREA).astype(np.float32)
    face, ink = _face_levels(block.colour, rng)
    return np.float32(face) + np.float32(ink - face) * (small / np.float32(255.0))


@dataclass(frozen=True)
class _BoardLook:
    base: NDArray[np.float32]  # RGB of the board
    line: NDArray[np.float32]  # RGB of the grid lines
    line_px: int
    grain: float


def _board_look(rng: np.random.Generator | None) -> _BoardLook:
    """Board colour: wood, green felt, blue or neutral mid grey (never near black or white)."""
    if rng is None:
        base = np.array([185, 135, 85], np.float32)
        return _BoardLook(base, base * 0.6, 1, 0.0)
    kind = int(rng.integers(4))
    if kind == 0:  # wood
        base = np.array([rng.uniform(165, 205), rng.uniform(115, 150), rng.uniform(55, 95)])
    elif kind == 1:  # green
        base = np.array([rng.uniform(40, 80), rng.uniform(110, 150), rng.uniform(50, 90)])
    elif kind == 2:  # blue
        base = np.array([rng.uniform(50, 90), rng.uniform(90, 130), rng.uniform(150, 190)])
    else:  # grey
        base = np.full(3, rng.uniform(115, 130))
    line = base * rng.uniform(0.45, 0.75) if rng.random() < 0.8 else np.minimum(base * 1.3, 255)
    return _BoardLook(
        base.astype(np.float32), line.astype(np.float32), int(rng.integers(1, 3)),
        float(rng.uniform(0, 8)),
    )


def _f32(a: object) -> NDArray[np.float32]:
    return np.asarray(a, np.float32)


def _paste(canvas: NDArray[np.float32], patch: NDArray[np.float32], alpha: NDArray[np.float32],
           x0: int, y0: int) -> None:
    """Alpha-blend ``patch`` (h, w, 3 or 1) into ``canvas`` at (x0, y0), clipped to it."""
    h, w = alpha.shape
    ch, cw = canvas.shape[:2]
    ax0, ay0 = max(0, -x0), max(0, -y0)
    ax1, ay1 = min(w, cw - x0), min(h, ch - y0)
    if ax1 <= ax0 or ay1 <= ay0:
        return
    a = alpha[ay0:ay1, ax0:ax1, None]
    region = canvas[y0 + ay0 : y0 + ay1, x0 + ax0 : x0 + ax1]
    region[...] = region * (1 - a) + patch[ay0:ay1, ax0:ax1] * a


def render_board(
    grid: Sequence[Sequence[Block | None]],
    rng: np.random.Generator | None = None,
    cell_px: int = 50,
    augment: Augment | None = None,
) -> Image:
    """Rectified top view (RGB) of a board; ``rng=None`` gives a clean deterministic image.

    Stands in for the MuJoCo camera until the rendered pipeline exists: ``cells.py`` takes
    either image the same way.
    """
    rows = len(grid)
    cols = len(grid[0]) if rows else 0
    if rows == 0 or cols == 0 or any(len(r) != cols for r in grid):
        raise VisionError(f"board grid must be a non-empty rectangle, got {rows} rows")
    aug = augment if augment is not None else (Augment() if rng is not None else Augment.none())
    s = float(cell_px)
    h, w = rows * cell_px, cols * cell_px
    look = _board_look(rng)
    canvas = np.empty((h, w, 3), np.float32)
    canvas[...] = look.base
    if rng is not None and look.grain > 0:  # wood-like stripes and blotches
        freq = rng.uniform(0.05, 0.3)
        phase = rng.uniform(0, 2 * math.pi)
        xs = np.arange(w, dtype=np.float32)
        stripes = np.sin(xs * freq + phase + 0.5 * np.sin(xs * 0.013))[None, :, None]
        canvas += look.grain * stripes
        blotch = cv2.resize(rng.normal(0, 1, (max(2, rows), max(2, cols))).astype(np.float32),
                            (w, h), interpolation=cv2.INTER_CUBIC)
        canvas += look.grain * blotch[:, :, None]
    for i in range(rows + 1):
        y = min(h - 1, i * cell_px)
        cv2.line(canvas, (0, y), (w - 1, y), look.line.tolist(), look.line_px)
    for j in range(cols + 1):
        x = min(w - 1, j * cell_px)
        cv2.line(canvas, (x, 0), (x, h - 1), look.line.tolist(), look.line_px)

    face_frac = _pick(rng, aug.face_frac)
    light_dir = rng.uniform(-1, 1, 2) if rng is not None else np.zeros(2)
    placed: list[tuple[NDArray[np.float32], NDArray[np.float64], int, int, int, float, float]] = []
    for r, row in enumerate(grid):
        for c, block in enumerate(row):
            if block is None:
                continue
            size_jitter = rng.uniform(0.98, 1.02) if rng is not None else 1.0
            side = max(4, round(s * face_frac * size_jitter))
            cx = (c + 0.5 + block.dx) * s
            cy = (r + 0.5 + block.dy) * s
            half = side * 0.75 + 4
            x0, y0 = int(cx - half), int(cy - half)
            rot = np.asarray(cv2.getRotationMatrix2D(((side - 1) / 2, (side - 1) / 2),
                                                     block.angle_deg, 1.0), np.float64)
            rot[:, 2] += np.array([cx - x0 - (side - 1) / 2, cy - y0 - (side - 1) / 2])
            placed.append((_render_face(block, side, aug, rng), rot, x0, y0, int(2 * half) + 1,
                           cx, cy))
    if rng is not None and aug.shadow > 0:  # soft shadows, away from the light, under all
        for face, rot, x0, y0, n, _, _ in placed:
            sh = rot.copy()
            sh[:, 2] += -light_dir * rng.uniform(1, 4) * s / 50
            ones = np.ones(face.shape, np.float32)
            sa = _f32(cv2.GaussianBlur(cv2.warpAffine(ones, sh, (n, n)), (0, 0), 1.5 * s / 50))
            depth = np.float32(rng.uniform(0, aug.shadow))
            _paste(canvas, np.zeros((n, n, 1), np.float32), sa * depth, x0, y0)
    for face, rot, x0, y0, n, cx, cy in placed:
        ones = np.ones(face.shape, np.float32)
        if rng is not None and aug.side_px > 0:  # a visible side, toward the camera
            toward = (np.array([w / 2 - cx, h / 2 - cy]) / max(w, h)) * 2
            sr = rot.copy()
            sr[:, 2] += toward * aug.side_px * rng.uniform(0, 1) * s / 50
            side_alpha = _f32(cv2.warpAffine(ones, sr, (n, n), flags=cv2.INTER_LINEAR))
            tone = face.mean() * rng.uniform(0.6, 0.85)
            _paste(canvas, np.full((n, n, 1), tone, np.float32), side_alpha, x0, y0)
        alpha = _f32(cv2.warpAffine(ones, rot, (n, n), flags=cv2.INTER_LINEAR))
        face_img = _f32(cv2.warpAffine(face, rot, (n, n), flags=cv2.INTER_LINEAR,
                                       borderMode=cv2.BORDER_REPLICATE))
        _paste(canvas, face_img[:, :, None], alpha, x0, y0)

    if rng is not None:
        canvas = _photometric(canvas, rng, aug, s)
    return np.asarray(np.clip(canvas + 0.5, 0, 255), np.uint8)


def _photometric(canvas: NDArray[np.float32], rng: np.random.Generator, aug: Augment,
                 cell_px: float) -> NDArray[np.float32]:
    """Rectification error, light, blur and sensor noise over the whole board."""
    h, w = canvas.shape[:2]
    j = aug.corner_jitter * cell_px
    if j > 0:
        src = np.array([[0, 0], [w, 0], [w, h], [0, h]], np.float32)
        dst = src + rng.uniform(-j, j, (4, 2)).astype(np.float32)
        m = cv2.getPerspectiveTransform(src, dst)
        canvas = _f32(cv2.warpPerspective(canvas, m, (w, h), flags=cv2.INTER_LINEAR,
                                          borderMode=cv2.BORDER_REPLICATE))
    gain = _uniform(rng, aug.gain)
    xx = np.linspace(-0.5, 0.5, w, dtype=np.float32)[None, :]
    yy = np.linspace(-0.5, 0.5, h, dtype=np.float32)[:, None]
    d = rng.uniform(-1, 1, 2).astype(np.float32) * np.float32(2 * aug.gradient * rng.uniform())
    ramp = xx * d[0] + yy * d[1]
    chan = 1 + rng.uniform(-aug.channel_gain, aug.channel_gain, 3).astype(np.float32)
    canvas = canvas * (gain * (1 + ramp))[:, :, None] * chan + rng.uniform(-aug.bias, aug.bias)
    sigma = _uniform(rng, aug.blur_sigma) * cell_px / 50
    if sigma > 0.05:
        canvas = _f32(cv2.GaussianBlur(canvas, (0, 0), sigma))
    noise = _uniform(rng, aug.noise_sigma)
    if noise > 0:
        canvas += np.float32(noise) * rng.standard_normal(canvas.shape, dtype=np.float32)
    return canvas.astype(np.float32)


def blocks_from_rows(rows: Sequence[str]) -> list[list[Block | None]]:
    """``["A.X", ".V."]`` → a grid of centred upright blocks in the paper's colours."""
    grid: list[list[Block | None]] = []
    for text in rows:
        row: list[Block | None] = []
        for ch in text:
            if ch == ".":
                row.append(None)
            elif ch in LETTER_COLOURS:
                row.append(Block(ch, LETTER_COLOURS[ch]))
            else:
                raise VisionError(f"unknown letter {ch!r} in board row {text!r}")
        grid.append(row)
    return grid


@dataclass(frozen=True)
class BoardMix:
    """Probabilities of what a random cell holds (the rest is empty)."""

    letter: float = 0.6
    unknown: float = 0.1
    halfway: float = 0.1  # a block half-way between this cell and an empty neighbour
    wrong_colour: float = 0.15  # of letters: drawn on the other colour (port domain)
    halfway_range: tuple[float, float] = (0.3, 0.7)  # [cells]


def random_board(
    rng: np.random.Generator, rows: int, cols: int, mix: BoardMix | None = None,
    aug: Augment | None = None, symbols: Sequence[str] = UNKNOWN_SYMBOLS,
) -> tuple[list[list[Block | None]], list[list[CellTruth]]]:
    """A random board and, per cell, what it really holds."""
    mix = mix or BoardMix()
    aug = aug or Augment()
    grid: list[list[Block | None]] = [[None] * cols for _ in range(rows)]
    truth = [[CellTruth("empty") for _ in range(cols)] for _ in range(rows)]
    taken = np.zeros((rows, cols), bool)

    def pose() -> tuple[float, float, float]:
        o = aug.offset
        return (float(rng.uniform(-o, o)), float(rng.uniform(-o, o)),
                float(rng.uniform(-aug.angle_deg, aug.angle_deg)))

    for idx in rng.permutation(rows * cols):
        r, c = divmod(int(idx), cols)
        if taken[r, c]:
            continue
        u = rng.random()
        if u < mix.letter:
            letter = LETTERS[int(rng.integers(len(LETTERS)))]
            colour = LETTER_COLOURS[letter]
            if rng.random() < mix.wrong_colour:
                colour = Colour.WHITE if colour is Colour.BLACK else Colour.BLACK
            dx, dy, a = pose()
            grid[r][c] = Block(letter, colour, dx, dy, a)
            truth[r][c] = CellTruth("block", colour, letter)
            taken[r, c] = True
        elif u < mix.letter + mix.unknown:
            sym = symbols[int(rng.integers(len(symbols)))]
            colour = Colour.BLACK if rng.random() < 0.5 else Colour.WHITE
            dx, dy, a = pose()
            grid[r][c] = Block(sym, colour, dx, dy, a)
            truth[r][c] = CellTruth("block", colour, sym)
            taken[r, c] = True
        elif u < mix.letter + mix.unknown + mix.halfway:
            free = [(dr, dc) for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0))
                    if 0 <= r + dr < rows and 0 <= c + dc < cols and not taken[r + dr, c + dc]]
            if not free:
                continue
            dr, dc = free[int(rng.integers(len(free)))]
            t = float(rng.uniform(*mix.halfway_range))
            all_syms = LETTERS + tuple(symbols)
            sym = all_syms[int(rng.integers(len(all_syms)))]
            colour = LETTER_COLOURS.get(sym, Colour.BLACK if rng.random() < 0.5 else Colour.WHITE)
            ox, oy, a = pose()
            dx = dc * t + (ox if dc == 0 else 0.0)
            dy = dr * t + (oy if dr == 0 else 0.0)
            grid[r][c] = Block(sym, colour, dx, dy, a)
            for rr, cc, off in ((r, c, t), (r + dr, c + dc, 1 - t)):
                truth[rr][cc] = CellTruth("ambiguous", colour, sym, off)
                taken[rr, cc] = True
        taken[r, c] = True
    return grid, truth
