"""The Observed World Model: what the top camera shows after a plan step.

Mixed pieces: the board is found in the RGB image (:mod:`vgp.vision.board`), rectified at the
height of the block tops to 50 px per cell and read cell by cell by the letter recogniser
(:mod:`vgp.vision.cells`). The result is a grid of letters in the scenario's own terms, with a
confidence per cell; cells the recogniser is unsure of are *flagged*, occupied cells whose
block cannot be read (a foreign symbol, a block half-way between cells) are *unknown*, and
cells outside the image are *unseen*.

Port: the paper's top-level 2D mapping (which container is on top of each stack) and, beyond
it, each stack's height from the depth image, so the observed port is 3D: a stack of height
``h`` has its top container read at tier ``h`` and ``h - 1`` containers under it that the
camera cannot identify. A large container is recognised by its top spanning two neighbouring
stacks of one height with no gap between them in depth. Containers wear the mixed pieces'
12 letters, assigned to their names by :func:`vgp.world.port_layout.container_labels`; the
letter read and the top's size give back the container's name.

Vision reads a :class:`vgp.world.camera.Frame` (an image and the camera model it was taken
with) against the scene's layout (:mod:`vgp.world.layout`, :mod:`vgp.world.port_layout`);
where the image comes from (the simulator's camera, ``vgp.exec.camera``) is the caller's.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from vgp.model.mixed_pieces import Cell, Grid, MixedPiecesScenario
from vgp.model.port import PortScenario, Size
from vgp.vision import VisionError
from vgp.vision._blas import single_thread_blas
from vgp.vision.blocks import BlockConfig, BlockPose, block_coverage, read_blocks
from vgp.vision.board import (
    BoardFit,
    BoardNotFound,
    Plane,
    board_mask,
    find_board,
    fit_depth_plane,
    height_image,
    nominal_fit,
    plane_from_pose,
    rectified_heights,
    rectify,
    refine_with_plane,
    world_points,
)
from vgp.vision.cells import LetterRecogniser, board_planes
from vgp.vision.features import CELL_PX
from vgp.vision.register import register_footprint
from vgp.world.camera import Frame, GridGeometry
from vgp.world.layout import BoardLayout, board_geometry
from vgp.world.port_layout import (
    PortLayout,
    container_labels,
    containers_by_label,
    port_geometry,
)

UNKNOWN_TOKEN = "?"


@dataclass(frozen=True)
class CellObservation:
    """One cell of the board as seen."""

    row: int
    col: int
    occupied: bool
    colour: str | None  # "black" | "white" when occupied
    letter: str | None  # accepted letter, None when empty, unreadable or unseen
    candidate: str | None  # the network's best letter, whatever its confidence
    confidence: float  # of the whole reading (occupancy, colour, letter)
    seen: bool = True  # False: (partly) outside the image
    flagged: bool = False  # confidence below the recogniser's acceptance
    # The block found in the cell (depth frames): its centre's offset from the cell centre
    # [mm, right and down in the top view] and its yaw [deg, counter-clockwise, -45..45].
    offset_mm: tuple[float, float] | None = None
    yaw_deg: float | None = None

    @property
    def token(self) -> str:
        """The scenario text token: letter, ``.`` (empty) or ``?`` (cannot tell)."""
        if not self.seen:
            return UNKNOWN_TOKEN
        if not self.occupied:
            return "." if not self.flagged else UNKNOWN_TOKEN
        return self.letter or UNKNOWN_TOKEN


@dataclass(frozen=True)
class Observation:
    """The observed mixed-pieces board."""

    cells: tuple[tuple[CellObservation, ...], ...]
    fit: BoardFit
    processing_s: float  # board finding, rectification and reading (no rendering)
    height_m: float = 0.0  # of the plane read (the block tops) above the board
    frame: Frame | None = field(default=None, repr=False, compare=False)
    rectified: NDArray[np.uint8] | None = field(default=None, repr=False, compare=False)

    @property
    def grid(self) -> Grid:
        """Accepted letters; ``None`` for empty cells and for cells that cannot be read."""
        return tuple(tuple(c.letter if c.occupied and c.seen else None for c in row)
                     for row in self.cells)

    @property
    def unknown(self) -> tuple[Cell, ...]:
        """Cells whose content cannot be told (occupied but unread, unsure, or unseen)."""
        return tuple((c.row, c.col) for row in self.cells for c in row
                     if c.token == UNKNOWN_TOKEN)

    @property
    def flagged(self) -> tuple[Cell, ...]:
        """Cells read with a confidence below the acceptance threshold."""
        return tuple((c.row, c.col) for row in self.cells for c in row if c.flagged)

    def text(self) -> str:
        """The grid as the scenario's ``initial:`` block: letters, ``.`` and ``?``."""
        return "\n".join(" ".join(c.token for c in row) for row in self.cells) + "\n"

    def off_centre(self, tolerance_mm: float) -> tuple[Cell, ...]:
        """Cells whose found block's centre is farther than ``tolerance_mm`` from the cell's
        (a misplacement the monitor may correct; only frames with depth find blocks)."""
        return tuple((c.row, c.col) for row in self.cells for c in row
                     if c.offset_mm is not None and math.hypot(*c.offset_mm) > tolerance_mm)

    def to_json(self) -> dict[str, Any]:
        return {
            "domain": "mixed_pieces",
            "grid": self.text().splitlines(),
            "cells": [
                {"cell": f"c-{c.row}-{c.col}", "token": c.token, "occupied": c.occupied,
                 "colour": c.colour, "letter": c.letter, "candidate": c.candidate,
                 "confidence": round(c.confidence, 4), "seen": c.seen, "flagged": c.flagged,
                 "offset_mm": list(c.offset_mm) if c.offset_mm else None, "yaw_deg": c.yaw_deg}
                for row in self.cells for c in row],
            "board_corners_px": np.round(self.fit.corners_px, 2).tolist(),
            "board_from_image": self.fit.from_image,
            "reprojection_px": round(self.fit.reprojection_px, 3),
            "processing_ms": round(1000 * self.processing_s, 2),
        }


# ---------------------------------------------------------------------------------- geometry


def cells_in_view(fit: BoardFit, height_m: float, margin_px: float = 1.0) -> NDArray[np.bool_]:
    """(rows, cols): whether each cell's square at ``height_m`` lies inside the image."""
    px = fit.cell_corners_px(height_m)
    w, h = fit.intrinsics.width, fit.intrinsics.height
    inside = (px[..., 0] >= margin_px) & (px[..., 0] <= w - 1 - margin_px) & \
        (px[..., 1] >= margin_px) & (px[..., 1] <= h - 1 - margin_px)
    return np.asarray(inside[:-1, :-1] & inside[1:, :-1] & inside[:-1, 1:] & inside[1:, 1:])


# ----------------------------------------------------------------------------- mixed pieces


#: What a pixel that is no block top is painted (the synthetic training boards' clean tan).
BOARD_FILL = (185, 135, 85)


#: Share of the block height above which a pixel shows a block's top face.
TOP_SHARE = 0.75


def top_faces_only(board: NDArray[np.uint8], heights_m: NDArray[np.float32], top_m: float,
                   share: float = TOP_SHARE) -> NDArray[np.uint8]:
    """Paint the board colour over every pixel not at block-top height (``share`` of it).

    Depth tells top faces from everything else the colour image shows around them: block
    sides, shadows, grid lines, the table past the board's edge. Letters are printed on the
    faces, so they stay.
    """
    top = np.asarray(heights_m > share * top_m, np.uint8)  # NaN (no depth) counts as low
    out = np.empty_like(board)
    out[:] = BOARD_FILL
    cv2.copyTo(board, top, out)  # 5x faster than boolean indexing
    return out


#: Colour of the board (75th percentile per channel of its pixels, so grid lines do not
#: count) in a nominally lit render of the ``vgp.exec`` board texture; what
#: ``light_normalised`` restores.
BOARD_RGB_SEEN = (196.0, 170.0, 128.0)
BOARD_GREY = 173.0  # its grey level


def light_gain(rgb: NDArray[np.uint8], fit: BoardFit, per_channel: bool = True
               ) -> NDArray[np.float64]:
    """Per-channel gains that bring the board's own pixels (``fit.mask``) to their nominal
    colour ``BOARD_RGB_SEEN`` (ones when too few are seen), clipped to 0.3..3.5; with
    ``per_channel`` False one gain for all, from the grey level (the port's mask is floor
    and deck, of other colours than the board).

    The board is the colour reference in view: a dim light, a bright one and a colour cast
    are all undone by it, so block faces come back neutral black and white.
    """
    ones = np.ones(3)
    if fit.mask is None:
        return ones
    sel = fit.mask[::4, ::4] > 0
    if sel.sum() < 50:
        return ones
    small = np.ascontiguousarray(rgb[::4, ::4])
    if not per_channel:
        grey = cv2.cvtColor(small, cv2.COLOR_RGB2GRAY)[sel]
        g = BOARD_GREY / max(1.0, float(np.percentile(grey, 75)))
        return np.full(3, float(np.clip(g, 0.6, 1.8)))
    seen = np.maximum(1.0, np.percentile(small[sel], 75, axis=0))
    return np.asarray(np.clip(np.array(BOARD_RGB_SEEN) / seen, 0.3, 3.5), np.float64)


def light_normalised(board: NDArray[np.uint8], rgb: NDArray[np.uint8], fit: BoardFit,
                     gain: NDArray[np.float64] | None = None) -> NDArray[np.uint8]:
    """``board`` scaled per channel so the board's own pixels have their nominal colour:
    block faces are lit like the board, so a dim or bright light or a cast does not push
    white faces below the recogniser's ``bright`` threshold (or black ones above ``dark``,
    or either past its ``chroma``)."""
    g = light_gain(rgb, fit) if gain is None else gain
    if float(np.abs(g - 1).max()) < 0.02:
        return board
    return np.asarray(cv2.transform(board, np.diag(g).astype(np.float32)), np.uint8)


#: Pixel step of the port's depth points (stack heights, large containers).
PORT_DEPTH_STEP = 2

#: Cells of view beyond the board's edge where blocks are looked for.
BLOCK_MARGIN = 1


def _grown(geom: GridGeometry, margin: int) -> GridGeometry:
    """``geom`` with ``margin`` more cells on every side."""
    corner = geom.world(np.array([-float(margin)]), np.array([-float(margin)]))[0, :2]
    return replace(geom, rows=geom.rows + 2 * margin, cols=geom.cols + 2 * margin,
                   corner_m=(float(corner[0]), float(corner[1])))


def _pose_fields(pose: BlockPose | None, cell_m: float
                 ) -> tuple[tuple[float, float] | None, float | None]:
    """A found block's offset from its cell centre [mm, right and down in the top view] and
    its yaw [deg], as a :class:`CellObservation` stores them."""
    if pose is None:
        return None, None
    return ((round(1000 * cell_m * pose.offset[0], 1), round(1000 * cell_m * pose.offset[1], 1)),
            round(pose.yaw_deg, 1))


def read_board(frame: Frame, layout: BoardLayout, recogniser: LetterRecogniser | None = None
               ) -> Observation:
    """Find, rectify and read the mixed-pieces board in one frame."""
    with single_thread_blas():  # a frame's small products lose to BLAS threads
        return _read_board(frame, layout, recogniser)


def _read_board(frame: Frame, layout: BoardLayout, recogniser: LetterRecogniser | None
                ) -> Observation:
    rec = recogniser or LetterRecogniser.load()
    t0 = time.perf_counter()
    geom = board_geometry(layout)
    fit = find_board(frame.rgb, geom, frame.intrinsics, frame.nominal_pose)
    top = layout.block_size_m
    plane = None
    if frame.depth is not None:
        plane = fit_depth_plane(frame.depth, fit, below_m=top / 2)
        fit = refine_with_plane(fit, plane)  # the tilt and height from depth
    poses: dict[Cell, BlockPose] = {}
    if frame.depth is not None and plane is not None:
        # Depth gives each block's top face: read blocks where they are, turned upright. The
        # view reaches a cell beyond the board, so a block hanging over its edge is whole.
        m = BLOCK_MARGIN
        wide = replace(fit, geometry=_grown(geom, m))
        board = light_normalised(np.asarray(rectify(frame.rgb, wide, top), np.uint8),
                                 frame.rgb, fit)
        inner = board[m * CELL_PX: (m + layout.rows) * CELL_PX,
                      m * CELL_PX: (m + layout.cols) * CELL_PX]
        looks = block_coverage(inner, layout.rows, layout.cols, rec.config.thresholds)
        heights = rectified_heights(frame.depth, wide, plane, top)
        board = top_faces_only(board, heights, top)
        found, blocks = read_blocks(rec, board, heights > TOP_SHARE * top, layout.rows,
                                    layout.cols, BOARD_FILL,
                                    BlockConfig(face_side=layout.block_size_m /
                                                layout.cell_size_m), margin=m,
                                    colour_cover=looks)
        readings = found
        poses = {(b.row, b.col): b for b in blocks}
        board = board[m * CELL_PX: (m + layout.rows) * CELL_PX,
                      m * CELL_PX: (m + layout.cols) * CELL_PX]
    else:
        board = light_normalised(np.asarray(rectify(frame.rgb, fit, top), np.uint8), frame.rgb,
                                 fit)
        readings = rec.read_board(board, layout.rows, layout.cols)
    seen = cells_in_view(fit, top)
    accept = rec.config.accept
    cells = tuple(
        tuple(
            CellObservation(
                r.row, r.col, r.occupied, r.colour.value if r.colour else None, r.letter,
                r.candidate, r.confidence if seen[r.row, r.col] else 0.0,
                bool(seen[r.row, r.col]), r.confidence < accept or not seen[r.row, r.col],
                *_pose_fields(poses.get((r.row, r.col)), layout.cell_size_m))
            for r in row)
        for row in readings)
    return Observation(cells, fit, time.perf_counter() - t0, top, frame, board)


def observe(frame: Frame, scenario: MixedPiecesScenario | PortScenario,
            layout: BoardLayout | PortLayout, *, recogniser: LetterRecogniser | None = None
            ) -> Observation | PortObservation:
    """The Observed World Model of one frame of the scenario's scene, laid out as ``layout``
    (a :class:`BoardLayout` for mixed pieces, a :class:`PortLayout` for the port).

    Raises :class:`vgp.vision.board.BoardNotFound` when the board is not in view.
    """
    if isinstance(scenario, PortScenario):
        if not isinstance(layout, PortLayout):
            raise VisionError(f"a port is observed with its PortLayout, not a "
                              f"{type(layout).__name__}")
        return read_port(frame, scenario, layout, recogniser)
    if not isinstance(layout, BoardLayout):
        raise VisionError(f"a mixed-pieces board is observed with its BoardLayout, not a "
                          f"{type(layout).__name__}")
    return read_board(frame, layout, recogniser)


# --------------------------------------------------------------------------------------- port


@dataclass(frozen=True)
class StackObservation:
    """One stack (bay, column) of the port as seen from above."""

    bay: int
    column: int
    height: int  # containers in the stack (tiers filled), from depth
    height_m: float  # measured top above the floor [m]
    top: str | None  # the scenario's name of the top container, when its label is read
    letter: str | None  # the letter read on the top face, if any
    colour: str | None  # "black" | "white" of the top face
    confidence: float  # of the top's reading (1.0 for an empty stack seen clearly)
    size: Size | None = None  # of the top container: large when it spans two stacks
    seen: bool = True
    partner: int | None = None  # the other column of a large top container

    @property
    def flagged(self) -> bool:
        return not self.seen or (self.height > 0 and self.top is None)


@dataclass(frozen=True)
class PortObservation:
    """The observed port: every stack's height and top container."""

    stacks: Mapping[tuple[int, int], StackObservation]  # by (bay, column), 1-based
    depth: int
    width: int
    max_height: int
    fit: BoardFit
    processing_s: float
    frame: Frame | None = field(default=None, repr=False, compare=False)

    def heights(self) -> dict[tuple[int, int], int]:
        return {k: s.height for k, s in self.stacks.items()}

    def tops(self) -> dict[tuple[int, int], str | None]:
        return {k: s.top for k, s in self.stacks.items() if s.height > 0}

    def text(self) -> str:
        """Side views as the scenario's ``bays:`` block: a stack's top container by its name
        (``?`` when unread), the containers under it ``?`` (the camera cannot see them)."""
        blocks = []
        for b in range(1, self.depth + 1):
            grid: dict[tuple[int, int], str] = {}
            for w in range(1, self.width + 1):
                s = self.stacks[(b, w)]
                for t in range(1, s.height + 1):
                    grid[(t, w)] = UNKNOWN_TOKEN
                if s.height > 0:
                    grid[(s.height, w)] = s.top or UNKNOWN_TOKEN
            pad = max([1, *(len(v) for v in grid.values())])
            rows = [f"# bay {b}"]
            top_tier = max([self.max_height, *(t for t, _ in grid)])
            for t in range(top_tier, 0, -1):
                rows.append(" ".join(grid.get((t, w), ".").ljust(pad)
                                     for w in range(1, self.width + 1)).rstrip())
            blocks.append("\n".join(rows) + "\n")
        return "\n".join(blocks)

    def to_json(self) -> dict[str, Any]:
        return {
            "domain": "port",
            "bays": self.text().splitlines(),
            "stacks": [
                {"bay": s.bay, "column": s.column, "height": s.height,
                 "height_m": round(s.height_m, 4), "top": s.top, "letter": s.letter,
                 "colour": s.colour, "size": s.size.value if s.size else None,
                 "confidence": round(s.confidence, 4), "seen": s.seen}
                for s in self.stacks.values()],
            "board_corners_px": np.round(self.fit.corners_px, 2).tolist(),
            "pose_from": self.fit.source,
            "reprojection_px": round(self.fit.reprojection_px, 3),
            "processing_ms": round(1000 * self.processing_s, 2),
        }


@dataclass(frozen=True)
class HeightMap:
    """Per cell of the floor grid: the most common tier seen in its centre, and more."""

    tiers: NDArray[np.int64]  # (rows, cols) mode of round(height / pitch)
    height_m: NDArray[np.float64]  # mean height of the points in the mode
    support: NDArray[np.float64]  # share of the centre's points in the mode
    count: NDArray[np.int64]  # points seen in the centre


def stack_heights(points_m: NDArray[np.float64], geom: GridGeometry, pitch_m: float,
                  max_tier: int, window: float = 0.5, min_points: int = 20) -> HeightMap:
    """Stack heights from world points (..., 3) of a depth image.

    A point counts for the cell under it (by its world x, y) when it lies in the cell's
    central ``window`` (share of the side): the top face of a stack covers that window, and
    the walls of neighbouring stacks stand outside it. Its tier is ``round(z / pitch)`` above
    the board plane; the cell's height is the mode (a taller neighbour occluding part of the
    window takes points away, it does not add wrong ones).
    """
    pts = points_m.reshape(-1, 3)
    u, v = geom.cell_of(pts[:, 0], pts[:, 1])
    z = pts[:, 2] - geom.plane_z_m
    cu, cv = np.floor(u), np.floor(v)
    half = window / 2
    ok = (cu >= 0) & (cu < geom.cols) & (cv >= 0) & (cv < geom.rows) & \
        (np.abs(u - cu - 0.5) < half) & (np.abs(v - cv - 0.5) < half) & np.isfinite(z)
    tier = np.clip(np.rint(z[ok] / pitch_m), 0, max_tier + 1).astype(np.int64)
    cell = (cv[ok] * geom.cols + cu[ok]).astype(np.int64)
    n_t = max_tier + 2
    n_cells = geom.rows * geom.cols
    key = cell * n_t + tier
    hist = np.bincount(key, minlength=n_cells * n_t).reshape(n_cells, n_t)
    zsum = np.bincount(key, weights=z[ok], minlength=n_cells * n_t).reshape(n_cells, n_t)
    mode = hist.argmax(axis=1)
    cnt = hist.sum(axis=1)
    top = hist[np.arange(n_cells), mode]
    mean = zsum[np.arange(n_cells), mode] / np.maximum(top, 1)
    shape = (geom.rows, geom.cols)
    return HeightMap(
        tiers=np.where(cnt >= min_points, mode, -1).reshape(shape),
        height_m=mean.reshape(shape),
        support=(top / np.maximum(cnt, 1)).reshape(shape),
        count=cnt.reshape(shape),
    )


def _joined(points_m: NDArray[np.float64], geom: GridGeometry, pitch_m: float,
            hm: HeightMap) -> NDArray[np.bool_]:
    """(rows, cols - 1): whether the tops of stacks (r, c) and (r, c + 1) are one surface
    (a large container): the strip between them stands at their height, not lower."""
    pts = points_m.reshape(-1, 3)
    u, v = geom.cell_of(pts[:, 0], pts[:, 1])
    z = pts[:, 2] - geom.plane_z_m
    bu = np.rint(u)  # nearest column boundary
    cv = np.floor(v)
    ok = (bu >= 1) & (bu < geom.cols) & (cv >= 0) & (cv < geom.rows) & \
        (np.abs(u - bu) < 0.06) & (np.abs(v - cv - 0.5) < 0.25) & np.isfinite(z)
    idx = (cv[ok] * (geom.cols - 1) + bu[ok] - 1).astype(np.int64)
    n = geom.rows * (geom.cols - 1)
    tier = np.rint(z[ok] / pitch_m)
    left = hm.tiers[:, :-1].ravel()
    same = tier == left[idx]
    hits = np.bincount(idx, weights=same.astype(np.float64), minlength=n)
    cnt = np.bincount(idx, minlength=n)
    frac = hits / np.maximum(cnt, 1)
    t = hm.tiers
    both = (t[:, :-1] == t[:, 1:]) & (t[:, :-1] > 0)
    return np.asarray(both & (frac.reshape(t.shape[0], -1) > 0.8) &
                      (cnt.reshape(t.shape[0], -1) >= 4))


def _tier_view(rgb: NDArray[np.uint8], depth: NDArray[np.float32], fit: BoardFit,
               plane: Plane, height_m: float, top_share: float) -> NDArray[np.uint8]:
    """The grid's top view at ``height_m`` with half a cell more on the right (a large
    container's crop is centred on two cells), every pixel lower than ``top_share *
    height_m`` painted the board colour (``top_faces_only``)."""
    g = fit.geometry
    wide = replace(g, cols=g.cols + 1)
    wide_fit = BoardFit(fit.corners_px, fit.pose, fit.intrinsics, wide, fit.reprojection_px)
    view = np.asarray(rectify(rgb, wide_fit, height_m), np.uint8)
    heights = rectified_heights(depth, wide_fit, plane, height_m)
    return top_faces_only(view, heights, height_m, top_share)


def _port_fit(frame: Frame, layout: PortLayout, geom: GridGeometry) -> tuple[BoardFit, Plane]:
    """The camera pose for a port frame and the floor plane in its camera frame.

    First from depth (:func:`vgp.vision.register.register_footprint`: the ground plane, then
    the floor and deck footprint), which stacks cannot hide; else from the floor's outline;
    else the calibrated pose (flagged: ``fit.from_image`` is False), heights still measured
    from the plane seen in depth.
    """
    assert frame.depth is not None
    prior = frame.nominal_pose
    if prior is None:
        prior = find_board(frame.rgb, geom, frame.intrinsics, None).pose
    try:
        reg = register_footprint(frame.rgb, frame.depth, frame.intrinsics, prior,
                                 geom.plane_z_m, [layout.floor_xy(), layout.deck_xy()],
                                 layout.pitch_m)
    except BoardNotFound:
        pass
    else:
        fit = BoardFit(reg.pose.project(geom.corners(), frame.intrinsics), reg.pose,
                       frame.intrinsics, geom, 0.0, True, mask=reg.board, source="depth")
        return fit, reg.plane
    try:
        fit = find_board(frame.rgb, geom, frame.intrinsics, prior)
    except BoardNotFound:
        nominal = nominal_fit(geom, frame.intrinsics, prior)
        window = np.zeros(frame.rgb.shape[:2], np.uint8)
        cv2.fillConvexPoly(window, np.round(nominal.corners_px).astype(np.int32), 255)
        mask = np.asarray(cv2.bitwise_and(board_mask(frame.rgb), window), np.uint8)
        fit = replace(nominal, mask=mask)
    try:
        plane = fit_depth_plane(frame.depth, fit)
    except BoardNotFound:
        plane = plane_from_pose(fit.pose, geom.plane_z_m)
    return fit, plane


def read_port(frame: Frame, scenario: PortScenario, layout: PortLayout,
              recogniser: LetterRecogniser | None = None) -> PortObservation:
    """Stack heights (depth) and top labels (RGB) of every stack of the port."""
    if frame.depth is None:
        raise VisionError("observing the port needs the depth image")
    with single_thread_blas():  # a frame's small products lose to BLAS threads
        return _read_port(frame, scenario, layout, recogniser)


def _read_port(frame: Frame, scenario: PortScenario, layout: PortLayout,
               recogniser: LetterRecogniser | None) -> PortObservation:
    assert frame.depth is not None
    rec = recogniser or LetterRecogniser.load()
    t0 = time.perf_counter()
    geom = port_geometry(layout)
    fit, plane = _port_fit(frame, layout, geom)
    # Every other pixel: a stack's central window still holds over a hundred points, and
    # the depth pipeline costs a quarter.
    step = PORT_DEPTH_STEP
    pts = world_points(frame.depth, fit.pose, fit.intrinsics, step)
    pts[..., 2] = geom.plane_z_m + height_image(frame.depth, plane, fit.intrinsics, step)
    pitch = layout.pitch_m
    hm = stack_heights(pts, geom, pitch, scenario.max_height, min_points=20 // step ** 2)
    joined = _joined(pts, geom, pitch, hm)
    rows, cols = geom.rows, geom.cols
    partner: dict[tuple[int, int], int] = {}
    for r in range(rows):
        c = 0
        while c < cols - 1:
            if joined[r, c]:
                partner[(r, c)], partner[(r, c + 1)] = c + 1, c
                c += 2
            else:
                c += 1
    # One crop per top face: small containers by their cell, large ones centred on the two;
    # only the top face kept (depth) and lit as the board (as the mixed pieces' cells).
    gain = light_gain(frame.rgb, fit, per_channel=False)
    crops: list[NDArray[np.uint8]] = []
    owners: list[tuple[int, int]] = []
    tops: dict[int, NDArray[np.uint8]] = {}  # per tier: the whole grid's top view there
    s = CELL_PX
    for r in range(rows):
        for c in range(cols):
            h = int(hm.tiers[r, c])
            if h <= 0 or partner.get((r, c), c + 1) < c:
                continue
            if h not in tops:
                # One top view per tier seen, the top faces of that tier cut from it.
                tops[h] = _tier_view(frame.rgb, frame.depth, fit, plane, h * pitch,
                                     (h - 0.3) / h)  # 0.3 tier below the top: no top face
            view = tops[h]
            if (r, c) in partner:
                # Centred on the two cells, whose half-cell shift is 25 px of the view.
                crop = view[r * s: (r + 1) * s, c * s + s // 2: (c + 1) * s + s // 2].copy()
                # Paint out the face's far ends: the reader knows square faces in a cell.
                gap = round(0.1 * CELL_PX)
                crop[:, :gap] = BOARD_FILL
                crop[:, CELL_PX - gap :] = BOARD_FILL
            else:
                crop = view[r * s: (r + 1) * s, c * s: (c + 1) * s]
            crops.append(light_normalised(crop, frame.rgb, fit, gain))
            owners.append((r, c))
    # The letter on a top face names a container through the scene's labelling
    # (``container_labels``): by the letter and the top's size, unless two containers of
    # that size wear it (then the stack's ``letter`` is known and its ``top`` is not).
    by_label = containers_by_label(scenario.containers)
    labels = container_labels(c.name for c in scenario.containers)
    worn = {(labels[c.name], c.size) for c in scenario.containers}
    readings: dict[tuple[int, int], tuple[str | None, str | None, float]] = {}
    if crops:
        grey, chroma = board_planes(np.concatenate(crops, axis=0), len(crops), 1)
        br = rec.read_cells(grey, chroma)
        for k, (r, c) in enumerate(owners):
            letter = rec.letters[int(br.candidate[k])] if br.accepted[k] else None
            colour = ("black" if br.black[k] else "white") if br.occupied[k] else None
            readings[(r, c)] = (letter, colour, float(br.confidence[k]))
    seen = cells_in_view(fit, 0.0)
    stacks: dict[tuple[int, int], StackObservation] = {}
    for r in range(rows):
        for c in range(cols):
            bay, column = geom.rows - r, c + 1
            h = int(hm.tiers[r, c])
            visible = bool(seen[r, c]) and h >= 0
            owner = (r, min(c, partner.get((r, c), c)))
            letter, colour, conf = readings.get(owner, (None, None, 1.0 if h == 0 else 0.0))
            large = (r, c) in partner
            size = Size.LARGE if large else Size.SMALL
            found = by_label.get((letter, size)) if letter else None
            if letter and (letter, size) not in worn:
                conf = 0.0  # no container of this size wears the letter: a misreading
            stacks[(bay, column)] = StackObservation(
                bay, column, max(h, 0), float(hm.height_m[r, c]),
                found, letter, colour,
                conf * float(hm.support[r, c]) if visible else 0.0,
                (Size.LARGE if large else Size.SMALL) if h > 0 else None, visible,
                partner[(r, c)] + 1 if large else None)
    return PortObservation(stacks, layout.depth, layout.width, scenario.max_height, fit,
                           time.perf_counter() - t0, frame)


# -------------------------------------------------------------------------------- annotation


def annotate(obs: Observation | PortObservation, scale: int = 1) -> NDArray[np.uint8]:
    """The camera image with the found board, cells, letters and confidences (paper Fig. 7).

    Green: accepted reading; orange: flagged (low confidence); red: unknown or unseen.
    Returns RGB.
    """
    if obs.frame is None:
        raise VisionError("the observation keeps no image to annotate")
    img = np.ascontiguousarray(obs.frame.rgb.copy())
    if scale > 1:
        img = np.ascontiguousarray(cv2.resize(img, None, fx=scale, fy=scale,
                                              interpolation=cv2.INTER_NEAREST))
    fit = obs.fit
    s = float(scale)

    cv2.polylines(img, [np.round(fit.corners_px * s).astype(np.int32)], True, (0, 120, 255), 2,
                  cv2.LINE_AA)
    geom = fit.geometry
    if isinstance(obs, Observation):
        grid = fit.cell_corners_px(obs.height_m)
        for row in obs.cells:
            for cell in row:
                _cell_box(img, grid, cell.row, cell.col, s, _colour(cell.token, cell.flagged))
                label = cell.token if cell.token != "." else ""
                if cell.occupied or cell.flagged:
                    label = f"{label} {cell.confidence:.2f}".strip()
                if label:
                    _tag(img, label, grid[cell.row : cell.row + 2, cell.col : cell.col + 2], s)
        return img
    for (bay, column), st in obs.stacks.items():
        r, c = geom.rows - bay, column - 1
        grid = fit.cell_corners_px(st.height * geom.cell_m)
        token = st.top or (UNKNOWN_TOKEN if st.height > 0 else ".")
        _cell_box(img, grid, r, c, s, _colour(token, st.flagged))
        text = f"{token} h{st.height} {st.confidence:.2f}" if st.height else "h0"
        _tag(img, text, grid[r : r + 2, c : c + 2], s)
    return img


def _tag(img: NDArray[np.uint8], text: str, corners: NDArray[np.float64], s: float) -> None:
    """``text`` on a dark tag in the cell's top-left corner: beside the block, whose own
    letter stays readable in the middle."""
    quad = corners.reshape(-1, 2) * s
    x0, y0 = (round(float(v)) + 2 for v in quad.min(axis=0))
    font, scale, thick = cv2.FONT_HERSHEY_SIMPLEX, 0.42 * s, max(1, round(s))
    (tw, th), base = cv2.getTextSize(text, font, scale, thick)
    cv2.rectangle(img, (x0, y0), (x0 + tw + 2, y0 + th + base + 1), (20, 20, 20), -1)
    cv2.putText(img, text, (x0 + 1, y0 + th + 1), font, scale, (255, 255, 255), thick,
                cv2.LINE_AA)


def _colour(token: str, flagged: bool) -> tuple[int, int, int]:
    if token == UNKNOWN_TOKEN:
        return (230, 30, 30)
    return (255, 150, 0) if flagged else (40, 200, 40)


def _cell_box(img: NDArray[np.uint8], grid: NDArray[np.float64], r: int, c: int, s: float,
              colour: tuple[int, int, int]) -> None:
    quad = np.array([grid[r, c], grid[r, c + 1], grid[r + 1, c + 1], grid[r + 1, c]]) * s
    inset = quad.mean(axis=0) + (quad - quad.mean(axis=0)) * 0.92
    cv2.polylines(img, [np.round(inset).astype(np.int32)], True, colour, 1, cv2.LINE_AA)
