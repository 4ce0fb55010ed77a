"""Blocks found, not cells assumed: each block's top face located in the rectified board, its
pose read, its patch turned upright and centred, and the block assigned to a cell by its centre.

The cell-grid reading cuts a fixed 50 px square per cell: a block turned by 30 degrees or
pushed a third of a cell off its centre shows its letter tilted or half in the neighbour's
square, and the letter network (trained upright and near-centred) misreads it. Here the top
faces come from depth (what is at block-top height, :func:`vgp.vision.observe.top_faces_only`'s
mask), each connected face is fitted with its minimum-area rectangle, and the 50 px patch the
network sees is cut around the face's centre, rotated by its yaw, with everything but the face
painted the board's colour. A square yaw is only known modulo 90 degrees: near +-45 both
candidate turns are read and the more confident wins (disagreeing confident readings: ``?``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import cv2
import numpy as np
from numpy.typing import NDArray

from vgp.vision.cells import CellReading, LetterRecogniser
from vgp.vision.features import CELL_PX, Thresholds, grey_and_chroma
from vgp.world.glyphs import Colour

UInt8Array = NDArray[np.uint8]
FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class BlockPose:
    """One block's top face as found in the rectified board (cell units, top view)."""

    row: int  # the cell its centre lies in
    col: int
    offset: tuple[float, float]  # centre minus the cell's centre [cell sides], right and down
    yaw_deg: float  # turn from the grid in (-45, 45], counter-clockwise in the top view
    side: float  # fitted face side [cell sides]


@dataclass(frozen=True)
class BlockConfig:
    """Which mask components are one block's face, and when the yaw is ambiguous."""

    face_side: float = 0.8  # expected face side [cell sides] (the layout's block / cell)
    side_tolerance: float = 0.22  # accepted relative departure of the fitted sides
    min_area: float = 0.15  # components smaller than this share of a face: specks
    ambiguous_deg: float = 38.0  # |yaw| above this: read both candidate turns
    turn_margin: float = 0.1  # ... and the better must beat the other's confidence by this
    empty_coverage: float = 0.15  # face share of a block-less cell's centre above: "?"
    # A centre this far from its cell's along either axis [cell sides] is near the border of
    # two cells: which one holds the block is not told (the cell reads unknown).
    max_offset: float = 0.38
    colour_empty: float = 0.5  # block-like colour share of an empty cell's centre above: "?"
    blur_mid: tuple[float, float] = (0.085, 0.12)  # mid-grey share: sharp .. blurred
    blur_accept: float = 0.99  # confidence a blurred letter needs


def blur_factor(grey: UInt8Array, rec: LetterRecogniser, cfg: BlockConfig) -> FloatArray:
    """Per upright patch, the factor on its confidence that makes a blurred letter need more.

    A sharp face is black or white with a thin anti-aliased rim round its letter; blur
    widens the rim into mid-grey (the share of mid-grey pixels in the face's centre: <= 0.08
    sharp, 0.11-0.25 at 3 px blur). The network, trained on sharp letters, is then
    over-confident (a blurred Y read T at 0.9): the confidence needed to accept rises from
    the recogniser's ``accept`` to ``cfg.blur_accept`` between ``cfg.blur_mid``'s bounds,
    judged on the larger of the patch's share and the frame's median one.
    """
    th = rec.config.thresholds
    s = grey.shape[1]
    a, b = round(0.2 * s), s - round(0.2 * s)
    g = grey[:, a:b, a:b]
    mid = ((g > th.dark + 15) & (g < th.bright - 15)).mean(axis=(1, 2))
    if len(mid):  # blur is the frame's: a face that happens to look sharp gets no pass
        mid = np.maximum(mid, np.median(mid))
    lo, hi = cfg.blur_mid
    blurred = np.clip((mid - lo) / (hi - lo), 0.0, 1.0)
    need = rec.config.accept + (cfg.blur_accept - rec.config.accept) * blurred
    return np.asarray(rec.config.accept / need, np.float64)


def find_blocks(top: NDArray[np.bool_], rows: int, cols: int,
                cfg: BlockConfig | None = None, margin: int = 0
                ) -> tuple[list[BlockPose], NDArray[np.bool_]]:
    """Block faces in a rectified top-face mask (``(rows + 2 margin) * 50`` by
    ``(cols + 2 margin) * 50``: the board and ``margin`` cells round it; faces whose centre
    is off the board are left out).

    Returns the single-block faces and a (rows, cols) mask of cells a component covers that
    is not one block (two faces touching, a face cut by the image): those cells cannot be told.
    """
    c = cfg or BlockConfig()
    s = CELL_PX
    mask = np.asarray(top, np.uint8)
    # An opening removes the depth's edge pixels and splits faces that touch at a corner.
    mask = np.asarray(cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8)), np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=4)
    face_px = (c.face_side * s) ** 2
    poses: list[BlockPose] = []
    unsure = np.zeros((rows, cols), np.bool_)
    parts: list[tuple[NDArray[np.uint8], int, int, int, int, int]] = []
    for k in range(1, n):
        x0, y0, w, h, area = (int(v) for v in stats[k])
        if area < c.min_area * face_px:
            continue
        sub = np.asarray(labels[y0: y0 + h, x0: x0 + w] == k, np.uint8)
        many = round(area / face_px)
        if many >= 2 and area > 1.5 * face_px:
            parts.extend(_split(sub, many, x0, y0, w, h))
        else:
            parts.append((sub, x0, y0, w, h, area))
    for sub, x0, y0, w, h, area in parts:
        contours, _ = cv2.findContours(sub, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        pts = np.concatenate(contours).reshape(-1, 2).astype(np.float32)
        (cx, cy), (rw, rh), angle = cv2.minAreaRect(pts)
        cx, cy = cx + x0, cy + y0
        lo, hi = (1 - c.side_tolerance) * c.face_side * s, (1 + c.side_tolerance) * c.face_side * s
        fill = area / max(1.0, rw * rh)
        # A face the board's edge cuts (a block hanging over it) has no trustworthy centre.
        cut = x0 == 0 or y0 == 0 or x0 + w == mask.shape[1] or y0 + h == mask.shape[0]
        if cut or not (lo <= rw <= hi and lo <= rh <= hi and fill > 0.8):
            r0, r1 = max(0, y0 // s - margin), min(rows - 1, (y0 + h - 1) // s - margin)
            c0, c1 = max(0, x0 // s - margin), min(cols - 1, (x0 + w - 1) // s - margin)
            unsure[r0: r1 + 1, c0: c1 + 1] = True
            continue
        cx, cy = cx - margin * s, cy - margin * s
        # minAreaRect's angle is clockwise in image coordinates (y down): the top view's
        # counter-clockwise yaw is its negative, folded into (-45, 45].
        yaw = -((float(angle) + 45.0) % 90.0 - 45.0)
        if yaw <= -45.0:
            yaw += 90.0
        r, col = int(cy // s), int(cx // s)
        if not (0 <= r < rows and 0 <= col < cols):
            continue
        poses.append(BlockPose(r, col, ((cx + 0.5) / s - col - 0.5, (cy + 0.5) / s - r - 0.5),
                               yaw, float(math.sqrt(rw * rh)) / s))
    return poses, unsure


def _split(sub: NDArray[np.uint8], many: int, x0: int, y0: int, w: int, h: int
           ) -> list[tuple[NDArray[np.uint8], int, int, int, int, int]]:
    """Touching faces (one component of about ``many`` faces' area) split into ``many`` by
    k-means on their pixels: equal squares meet where the clusters do. Seeded, so repeatable;
    a bad split fails the caller's side check and its cells read unknown."""
    ys, xs = np.nonzero(sub)
    pts = np.stack([xs, ys], axis=1).astype(np.float32)
    cv2.setRNGSeed(0)
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 20, 0.5)
    _, lab, _ = cv2.kmeans(pts, many, None, crit, 2, cv2.KMEANS_PP_CENTERS)
    out = []
    for k in range(many):
        m = np.zeros((h, w), np.uint8)
        sel = lab.ravel() == k
        m[ys[sel], xs[sel]] = 1
        out.append((m, x0, y0, w, h, int(sel.sum())))
    return out


def block_patches(board: UInt8Array, poses: list[BlockPose], yaws: list[float],
                  fill: tuple[int, int, int], cfg: BlockConfig | None = None, margin: int = 0
                  ) -> UInt8Array:
    """(B, 50, 50, 3) upright, centred patches of ``board`` (one per pose, turned by the
    matching ``yaws``), everything outside the face's square painted ``fill``.

    One ``cv2.remap`` cuts them all: each patch pixel's board coordinates come from its
    pose's rotation about the face centre (what ``warpAffine`` per patch did, one call each).
    """
    c = cfg or BlockConfig()
    s = CELL_PX
    b = len(poses)
    if b == 0:
        return np.empty((0, s, s, 3), np.uint8)
    cx = np.array([(margin + p.col + 0.5 + p.offset[0]) * s - 0.5 for p in poses])
    cy = np.array([(margin + p.row + 0.5 + p.offset[1]) * s - 0.5 for p in poses])
    # Patch pixel (u, v) shows the board at the face centre plus (u, v) from the patch
    # centre turned by the yaw (counter-clockwise in the top view, y down).
    a = np.radians(np.asarray(yaws, np.float64))
    cs, sn = np.cos(a)[:, None, None], np.sin(a)[:, None, None]
    d = np.arange(s, dtype=np.float64) - (s / 2 - 0.5)
    du, dv = d[None, None, :], d[None, :, None]
    map_x = (cx[:, None, None] + cs * du + sn * dv).astype(np.float32).reshape(b * s, s)
    map_y = (cy[:, None, None] - sn * du + cs * dv).astype(np.float32).reshape(b * s, s)
    out = np.asarray(cv2.remap(board, map_x, map_y, cv2.INTER_LINEAR,
                               borderMode=cv2.BORDER_CONSTANT, borderValue=fill),
                     np.uint8).reshape(b, s, s, 3)
    half = c.face_side * s / 2 + 1.5  # the face plus its anti-aliased edge
    keep = np.zeros((s, s), np.bool_)
    lo, hi = math.floor(s / 2 - half), math.ceil(s / 2 + half)
    keep[max(0, lo): hi, max(0, lo): hi] = True
    out[:, ~keep] = fill
    return out


def block_coverage(board: UInt8Array, rows: int, cols: int, th: Thresholds) -> FloatArray:
    """(rows, cols): share of each cell's central window that looks like a block face in
    colour (neutral and dark or bright), in a light-normalised rectified RGB board."""
    s = CELL_PX
    grey, chroma = grey_and_chroma(np.ascontiguousarray(board))
    like = (chroma < th.chroma) & ((grey < th.dark) | (grey > th.bright))
    q0, q1 = s // 4, s - s // 4
    win = like.reshape(rows, s, cols, s)[:, q0:q1, :, q0:q1]
    return np.asarray(win.mean(axis=(1, 3)), np.float64)


def read_blocks(rec: LetterRecogniser, board: UInt8Array, top: NDArray[np.bool_], rows: int,
                cols: int, fill: tuple[int, int, int], cfg: BlockConfig | None = None,
                margin: int = 0, colour_cover: FloatArray | None = None
                ) -> tuple[list[list[CellReading]], list[BlockPose]]:
    """Readings of every cell from the blocks found in ``board`` (rectified at block-top
    height, 50 px per cell, ``margin`` cells beyond the board on every side) and its
    top-face mask ``top``; and the blocks' poses.

    A cell holds the block whose face centre lies in it; a cell with two centres, or covered
    by a component that is not one face, is unknown (``occupied``, no letter, confidence 0);
    a cell with no centre is empty unless faces cover its centre (then unknown too), or
    unless ``colour_cover`` (:func:`block_coverage`) says a face is there: depth and colour
    must agree that a cell is empty (a wrongly fitted plane hides block tops from depth).
    """
    c = cfg or BlockConfig()
    s = CELL_PX
    poses, unsure = find_blocks(top, rows, cols, c, margin)
    count = np.zeros((rows, cols), np.int64)
    far = np.zeros((rows, cols), np.bool_)
    for p in poses:
        count[p.row, p.col] += 1
        far[p.row, p.col] |= max(abs(p.offset[0]), abs(p.offset[1])) > c.max_offset
    single = [p for p in poses if count[p.row, p.col] == 1]
    # Near +-45 degrees the face's square does not tell which way the letter is up.
    jobs: list[tuple[int, float]] = []
    for i, p in enumerate(single):
        jobs.append((i, p.yaw_deg))
        if abs(p.yaw_deg) > c.ambiguous_deg:
            jobs.append((i, p.yaw_deg - math.copysign(90.0, p.yaw_deg)))
    readings: dict[tuple[int, int], CellReading] = {}
    if jobs:
        patches = block_patches(board, [single[i] for i, _ in jobs], [y for _, y in jobs], fill,
                                c, margin)
        grey, chroma = grey_and_chroma(np.ascontiguousarray(patches.reshape(-1, s, 3)))
        grey, chroma = grey.reshape(-1, s, s), chroma.reshape(-1, s, s)
        r = rec.read_cells(grey, chroma)
        conf_all = r.confidence * blur_factor(grey, rec, c)
        r = replace(r, confidence=conf_all, accepted=r.occupied & (conf_all >= rec.config.accept))
        best: dict[int, int] = {}
        for j, (i, _) in enumerate(jobs):
            if i not in best or r.confidence[j] > r.confidence[best[i]]:
                best[i] = j
        for i, j in best.items():
            p = single[i]
            others = [k for k, (ii, _) in enumerate(jobs) if ii == i and k != j]
            # The other turn's letter must be clearly less likely (a letter on its side can
            # still look like some letter to the network).
            disagree = any(r.accepted[k] and r.candidate[k] != r.candidate[j]
                           and r.confidence[k] > r.confidence[j] - c.turn_margin
                           for k in others)
            occ = bool(r.occupied[j])
            cand = rec.letters[int(r.candidate[j])] if occ else None
            conf = 0.0 if disagree else float(r.confidence[j])
            readings[(p.row, p.col)] = CellReading(
                p.row, p.col, True,
                (Colour.BLACK if r.black[j] else Colour.WHITE) if occ else None,
                cand if occ and r.accepted[j] and not disagree else None, cand,
                conf if occ else 0.0, float(r.state_confidence[j]))
    # How much face each cell's central window shows (a block-less cell must show none).
    q0, q1 = s // 4, s - s // 4
    inner = top[margin * s: (margin + rows) * s, margin * s: (margin + cols) * s]
    cover = np.asarray(inner, np.float32).reshape(rows, s, cols, s)[:, q0:q1, :, q0:q1]
    cover = cover.mean(axis=(1, 3))
    out: list[list[CellReading]] = []
    for i in range(rows):
        row: list[CellReading] = []
        for j in range(cols):
            got = readings.get((i, j))
            if got is not None and not unsure[i, j] and not far[i, j]:
                row.append(got)
            elif (count[i, j] or unsure[i, j] or cover[i, j] > c.empty_coverage
                  or (colour_cover is not None and colour_cover[i, j] > c.colour_empty)):
                row.append(CellReading(i, j, True, None, None,
                                       got.candidate if got else None, 0.0, 0.0))
            else:
                row.append(CellReading(i, j, False, None, None, None, 1.0, 1.0))
        out.append(row)
    return out, single
