"""Read a rectified top view of the board: per cell, occupied or not, colour, letter, confidence.

The camera image must first be turned into a top view whose cells are an exact grid
(``rectify_board``); ``LetterRecogniser.read_board`` then scales it to 50 px per cell, cuts
all cells and classifies them in one batch, so a whole frame costs a few milliseconds.

Confidence is what the replanner should trust: a reading whose ``letter`` is ``None`` on an
occupied cell means "a block is there, but I cannot tell which" (a foreign symbol, a block
half-way between cells, a letter on the wrong colour of block, an unsure network).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from vgp.vision import VisionError
from vgp.vision.features import (
    CELL_PX,
    FEATURE_COUNT,
    FEATURE_VERSION,
    CellFeatures,
    Thresholds,
    analyse_cells,
    cell_features,
    grey_and_chroma,
    split_cells,
)
from vgp.vision.letters import LETTER_COLOURS
from vgp.vision.mlp import MLP, load_mlp
from vgp.world.glyphs import Colour

#: Class name of the network's reject output (foreign symbols, blocks half-way).
UNKNOWN = "?"
DEFAULT_MODEL = Path(__file__).resolve().parent.parent / "data" / "letters_mlp.npz"
UInt8Array = NDArray[np.uint8]
FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class CellReading:
    """What one cell shows.

    ``letter`` is the accepted letter (``None`` when empty or rejected); ``candidate`` the
    network's best letter whatever its confidence, for diagnosis. ``confidence`` covers the
    whole reading (occupancy, colour and letter); ``state_confidence`` only occupancy and
    colour.
    """

    row: int
    col: int
    occupied: bool
    colour: Colour | None
    letter: str | None
    candidate: str | None
    confidence: float
    state_confidence: float


@dataclass(frozen=True)
class RecogniserConfig:
    """Decision thresholds on top of the network.

    ``letter_colours`` is the labelling to enforce (the paper's mixed pieces by default;
    ``None`` for the port domain, where any letter may be on any block): a letter read on
    the other colour has its confidence multiplied by ``wrong_colour_factor``. A face
    centroid further than ``centroid_ok`` cell sides from the cell centre lowers confidence,
    down to zero at ``centroid_bad`` (a block half-way between cells).
    """

    thresholds: Thresholds = field(default_factory=Thresholds)
    accept: float = 0.8
    letter_colours: Mapping[str, Colour] | None = field(
        default_factory=lambda: dict(LETTER_COLOURS))
    wrong_colour_factor: float = 0.2
    centroid_ok: float = 0.15
    centroid_bad: float = 0.22


@dataclass(frozen=True)
class BatchReading:
    """Array form of the readings of ``B`` cells (what ``read_cells`` computes)."""

    occupied: NDArray[np.bool_]
    black: NDArray[np.bool_]
    state_confidence: FloatArray
    candidate: NDArray[np.int64]  # index into LetterRecogniser.letters
    letter_confidence: FloatArray  # of the candidate, after all checks
    confidence: FloatArray
    accepted: NDArray[np.bool_]  # occupied and confidence >= accept
    proba: FloatArray  # (B, C) the network's output


def rectify_board(image: UInt8Array, corners_px: NDArray[np.floating], rows: int, cols: int,
                  cell_px: int = CELL_PX) -> UInt8Array:
    """Warp the board quadrilateral of a camera image to a top view of square cells.

    ``corners_px`` are the image positions of the board's outer corners in the order
    top-left, top-right, bottom-right, bottom-left (as seen in the rectified view). Finding
    them (from the MuJoCo camera pose or markers) is the caller's job.
    TODO(lead): corner detection / projection from the simulated camera.
    """
    src = np.asarray(corners_px, np.float32).reshape(4, 2)
    w, h = cols * cell_px, rows * cell_px
    dst = np.array([[0, 0], [w, 0], [w, h], [0, h]], np.float32)
    m = cv2.getPerspectiveTransform(src, dst)
    return np.asarray(cv2.warpPerspective(image, m, (w, h), flags=cv2.INTER_LINEAR), np.uint8)


def board_planes(board: UInt8Array, rows: int, cols: int) -> tuple[UInt8Array, UInt8Array]:
    """Grey and chroma cells ``(rows*cols, 50, 50)`` of a rectified RGB top view."""
    if board.ndim != 3 or board.shape[2] != 3:
        raise VisionError(f"expected an H x W x 3 RGB board image, got shape {board.shape}")
    if rows < 1 or cols < 1:
        raise VisionError(f"board must have at least one row and column, got {rows}x{cols}")
    h, w = board.shape[:2]
    if (h, w) != (rows * CELL_PX, cols * CELL_PX):
        # Area averaging only pays for large reductions (it costs 5x more than linear).
        interp = cv2.INTER_AREA if h > 2 * rows * CELL_PX else cv2.INTER_LINEAR
        board = np.asarray(cv2.resize(board, (cols * CELL_PX, rows * CELL_PX),
                                      interpolation=interp), np.uint8)
    grey, chroma = grey_and_chroma(np.ascontiguousarray(board))
    return split_cells(grey, rows, cols), split_cells(chroma, rows, cols)


class LetterRecogniser:
    """The trained network plus the occupancy, colour and geometry checks around it."""

    def __init__(self, net: MLP, config: RecogniserConfig | None = None) -> None:
        if net.n_inputs != FEATURE_COUNT or net.meta.get("feature_version") != FEATURE_VERSION:
            raise VisionError(
                f"letter model has {net.n_inputs} inputs, feature version "
                f"{net.meta.get('feature_version')}; this code needs {FEATURE_COUNT} inputs, "
                f"version {FEATURE_VERSION}: retrain with `vgp vision train`")
        if UNKNOWN not in net.classes:
            raise VisionError(f"letter model has no reject class {UNKNOWN!r}: {net.classes}")
        self.net = net
        self.config = config or RecogniserConfig()
        self.letters = tuple(c for c in net.classes if c != UNKNOWN)
        self._letter_cols = np.array([net.classes.index(c) for c in self.letters])
        colours = self.config.letter_colours
        self._expect = np.array([
            -1 if colours is None or c not in colours else int(colours[c] is Colour.BLACK)
            for c in self.letters])

    @classmethod
    def load(cls, path: Path | None = None, config: RecogniserConfig | None = None
             ) -> LetterRecogniser:
        """The shipped model (``vgp/data/letters_mlp.npz``) or the one at ``path``."""
        p = path or DEFAULT_MODEL
        if not p.is_file():
            raise VisionError(f"{p}: no letter model; run `vgp vision train -o {p}`")
        return cls(_load_cached(p, p.stat().st_mtime_ns), config)

    def decide(self, cells: CellFeatures) -> BatchReading:
        """Decide every cell of an analysed batch."""
        cfg = self.config
        th = cfg.thresholds
        cov = cells.coverage.astype(np.float64)
        occupied = cov >= th.occupied
        occ_conf = np.clip(np.abs(cov - th.occupied) / th.sure, 0, 1)
        partial = np.clip((cells.area - th.empty_area) / (th.partial_area - th.empty_area), 0, 1)
        occ_conf = np.where(occupied, occ_conf, np.minimum(occ_conf, 1 - partial))
        black = cells.is_black
        margin = np.abs(cells.dark - cells.bright).astype(np.float64)
        col_conf = np.where(occupied, np.clip(margin / th.colour_margin, 0, 1), 1.0)
        state = occ_conf * col_conf

        proba = self.net.proba(cells.x)
        lp = proba[:, self._letter_cols]
        cand = lp.argmax(axis=1)
        conf = lp[np.arange(len(cand)), cand]
        d = np.abs(cells.centroid).max(axis=1).astype(np.float64)
        conf = conf * np.clip((cfg.centroid_bad - d) / (cfg.centroid_bad - cfg.centroid_ok), 0, 1)
        expect = self._expect[cand]
        wrong = (expect >= 0) & (expect != black.astype(np.int64))
        conf = np.where(wrong, conf * cfg.wrong_colour_factor, conf)
        conf = np.where(cells.ink < th.min_ink, 0.0, conf)
        total = np.where(occupied, state * conf, state)
        return BatchReading(
            occupied=occupied, black=black, state_confidence=state, candidate=cand,
            letter_confidence=conf, confidence=total,
            accepted=occupied & (total >= cfg.accept), proba=proba,
        )

    def read_cells(self, grey: UInt8Array, chroma: UInt8Array) -> BatchReading:
        """Readings of ``(B, 50, 50)`` grey/chroma cells."""
        return self.decide(cell_features(analyse_cells(grey, chroma, self.config.thresholds)))

    def read_board(self, board: UInt8Array, rows: int, cols: int) -> list[list[CellReading]]:
        """Readings of every cell of a rectified RGB top view, row by row."""
        r = self.read_cells(*board_planes(board, rows, cols))
        out: list[list[CellReading]] = []
        for i in range(rows):
            row: list[CellReading] = []
            for j in range(cols):
                k = i * cols + j
                occ = bool(r.occupied[k])
                cand = self.letters[int(r.candidate[k])] if occ else None
                row.append(CellReading(
                    row=i, col=j, occupied=occ,
                    colour=(Colour.BLACK if r.black[k] else Colour.WHITE) if occ else None,
                    letter=cand if r.accepted[k] else None, candidate=cand,
                    confidence=float(r.confidence[k]),
                    state_confidence=float(r.state_confidence[k]),
                ))
            out.append(row)
        return out


@lru_cache(maxsize=4)
def _load_cached(path: Path, mtime_ns: int) -> MLP:
    """One load per file version (the network is shared: do not modify it)."""
    return load_mlp(path)
