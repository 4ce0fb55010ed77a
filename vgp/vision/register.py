"""Register the port from depth: the camera pose from the ground plane and the port's footprint.

Stacks hide much of the port floor's outline, so the outline finder of :mod:`vgp.vision.board`
often sees too little of it (and a tall stack at the edge leans over it in the image). Depth
sees through that:

1. *Ground plane*: the table, the port floor and the ship's deck are one plane, and it fills
   most of the image. It is fitted to the depth image from the nominal pose's guess,
   iteratively trimmed to the points near it; it gives the camera's tilt and height.
2. *Footprint*: every pixel that is floor-coloured (``board_mask``), deck-coloured (blue) or
   stands above the plane (a container) is put at its world (x, y): an orthographic top view,
   in which tall stacks do not lean outwards, rasterised at 1/40 of a cell as the share of
   each raster cell's points that are footprint. Its union is the floor rectangle and the
   deck rectangle; raster cells no point falls in (the floor a stack hides from the camera)
   are unknown and left out, not taken for background (that would pull the footprint).
3. *Rigid fit*: the camera's remaining error, its x, y and yaw, is the rigid motion of the
   ground plane that best lays the footprint expected from the layout (drawn with exact,
   sub-cell edges) over the one seen: OpenCV's ECC on blurred images, the shift alone
   first, then shift and turn, coarse to fine. Its correlation tells a good fit.

Measured on the benchmark's random ports with 2 cm / 2 deg camera error: the pose is right
to about 1 mm and 0.1 deg (0.4 deg at worst, on narrow ports whose far edge a tall stack
hides).

The pose then has the tilt and height of the plane, and the x, y and yaw of the footprint.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from vgp.vision.board import BoardNotFound, DetectConfig, Plane, board_mask, plane_from_pose
from vgp.world.camera import CameraPose, Intrinsics

FloatArray = NDArray[np.float64]
UInt8Array = NDArray[np.uint8]
Rect = tuple[float, float, float, float]  # x_min, x_max, y_min, y_max [m]


@dataclass(frozen=True)
class RegisterConfig:
    """Parameters of the depth registration."""

    step: int = 2  # pixel subsampling of the footprint
    plane_step: int = 4  # pixel subsampling of the plane fit
    first_tol_m: float = 0.025  # points this near the guessed plane start its fit
    min_tol_m: float = 0.003  # the trimmed fit keeps points within 3 RMS, at least this
    raised_m: float = 0.006  # a point this high above the plane stands on it: a container
    res_share: float = 1 / 40  # raster cell [pitch]
    min_res_m: float = 0.0025
    pad_m: float = 0.08  # raster margin around the expected footprint
    deck_hue: tuple[int, int] = (100, 130)  # OpenCV hue 0..180 of the deck's blue
    deck_min_saturation: int = 80
    min_correlation: float = 0.75
    coarse: int = 4  # raster cells of the coarse stages, in fine ones
    blur_m: tuple[float, ...] = (0.02, 0.005, 0.0025)  # ECC blur: coarse, then fine stages
    ecc_iterations: int = 30
    ecc_eps: float = 1e-5  # ECC stops when its correlation gains less than this


@dataclass(frozen=True)
class Registration:
    """The pose recovered from depth, and how well it fits."""

    pose: CameraPose
    plane: Plane  # the ground plane in the camera frame
    correlation: float  # ECC correlation of the footprints, 0..1
    shift_m: tuple[float, float]  # correction of the tilt-corrected prior, world x, y
    yaw_deg: float
    board: UInt8Array  # board-coloured pixels of the image (255)


def camera_points(depth_m: NDArray[np.floating], intr: Intrinsics, step: int
                  ) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Camera-frame points (3, N) of every ``step``-th pixel (row-major) and their validity.

    Coordinates are rows, not columns: selections and means along a contiguous axis are
    several times faster than on (N, 3) rows.
    """
    d = np.asarray(depth_m[::step, ::step], np.float64)
    rx = (np.arange(0, depth_m.shape[1], step) - intr.cx) / intr.fx
    ry = (np.arange(0, depth_m.shape[0], step) - intr.cy) / intr.fy
    pts = np.empty((3, d.size), np.float64)
    pts[0] = (d * rx[None, :]).ravel()
    pts[1] = (d * ry[:, None]).ravel()
    pts[2] = d.ravel()
    return pts, (np.isfinite(d) & (d > 0)).ravel()


def ground_plane(depth_m: NDArray[np.floating], intr: Intrinsics, prior: CameraPose,
                 plane_z_m: float, cfg: RegisterConfig | None = None) -> Plane:
    """The dominant plane (table, floor, deck) in the camera frame, from depth."""
    cfg = cfg or RegisterConfig()
    pts, ok = camera_points(depth_m, intr, cfg.plane_step)
    pts = np.compress(ok, pts, axis=1)
    if pts.shape[1] < 100:
        raise BoardNotFound("no depth to fit the ground plane to")
    guess = plane_from_pose(prior, plane_z_m)
    h = guess.normal @ pts + guess.offset
    # Most of the view is table: the median moves the guess onto it (a camera height error).
    h0 = float(np.median(h))
    keep = np.abs(h - h0) < cfg.first_tol_m
    normal, offset, rms = guess.normal, guess.offset - h0, 0.0
    for _ in range(4):
        sel = np.compress(keep, pts, axis=1)  # C-ordered, unlike pts[:, keep]
        if sel.shape[1] < 100:
            raise BoardNotFound("too few points near the ground plane")
        centre = sel.mean(axis=1)
        q = sel - centre[:, None]
        _, vecs = np.linalg.eigh(q @ q.T)
        normal = vecs[:, 0]
        if normal @ guess.normal < 0:
            normal = -normal
        offset = -float(normal @ centre)
        r = normal @ pts + offset
        rms = float(np.sqrt(np.mean(np.compress(keep, r) ** 2)))
        keep = np.abs(r) < max(3 * rms, cfg.min_tol_m)
    if offset <= 0:
        raise BoardNotFound("the ground plane fitted to depth is not under the camera")
    return Plane(np.asarray(normal, np.float64), offset, rms)


def _rotation_between(a: FloatArray, b: FloatArray) -> FloatArray:
    """The smallest rotation taking unit vector ``a`` to unit vector ``b``."""
    axis = np.cross(a, b)
    s, c = float(np.linalg.norm(axis)), float(a @ b)
    if s < 1e-12:
        return np.eye(3)
    rv = axis / s * math.atan2(s, c)
    rot, _ = cv2.Rodrigues(rv)
    return np.asarray(rot, np.float64)


def level_pose(prior: CameraPose, plane: Plane, plane_z_m: float) -> CameraPose:
    """``prior`` turned so the world's up is the plane's normal and lifted to the plane's
    distance; its x, y and yaw stay as they were."""
    up_cam = prior.rotation @ np.array([0.0, 0.0, 1.0])
    rot = _rotation_between(up_cam, plane.normal) @ prior.rotation
    centre = prior.centre.copy()
    centre[2] = plane_z_m + plane.offset
    return CameraPose(rot, -rot @ centre)


def _coverage(lo: float, hi: float, origin: float, res: float, n: int) -> FloatArray:
    """Share of each of ``n`` raster cells (from ``origin``, ``res`` wide) inside [lo, hi]."""
    edges = origin + res * np.arange(n + 1, dtype=np.float64)
    return np.asarray(np.clip(np.minimum(hi, edges[1:]) - np.maximum(lo, edges[:-1]), 0, res)
                      / res, np.float64)


def _raster(rects: Sequence[Rect], origin: tuple[float, float], res: float,
            shape: tuple[int, int]) -> NDArray[np.float32]:
    """Area share of each raster cell covered by the (disjoint) rectangles: exact edges."""
    img = np.zeros(shape, np.float64)
    for x0, x1, y0, y1 in rects:
        img += np.outer(_coverage(y0, y1, origin[1], res, shape[0]),
                        _coverage(x0, x1, origin[0], res, shape[1]))
    return np.asarray(np.clip(img, 0, 1), np.float32)


def _ecc(template: NDArray[np.float32], seen_known: NDArray[np.float32],
         known: NDArray[np.float32], warp: NDArray[np.float32],
         stages: Sequence[tuple[float, int]], cfg: RegisterConfig
         ) -> tuple[float, NDArray[np.float32]]:
    """ECC stages (blur sigma [raster cells], motion) from ``warp``: the correlation and the
    warp (template raster -> seen raster). ``seen_known`` is the seen image times ``known``,
    the share of known points: the seen image is blurred over known cells only."""
    corr = 0.0
    for sigma, motion in stages:
        t = cv2.GaussianBlur(template, (0, 0), sigma)
        weight = cv2.GaussianBlur(known, (0, 0), sigma)
        s = np.asarray(cv2.GaussianBlur(seen_known, (0, 0), sigma) / np.maximum(weight, 1e-3),
                       np.float32)
        # Known: at least half the density of points seen where they are dense (fine cells
        # are smaller than the points' spacing, so many visible cells hold none).
        dense = float(np.percentile(weight[weight > 1e-3], 75)) if np.any(weight > 1e-3) else 1.0
        mask = np.asarray((weight > 0.5 * dense) * 255, np.uint8)
        try:
            corr, found = cv2.findTransformECC(
                t, s, warp, motion,
                (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, cfg.ecc_iterations,
                 cfg.ecc_eps), mask)
        except cv2.error as e:
            raise BoardNotFound(f"the port's footprint does not fit: {e.msg}") from None
        warp = np.asarray(found, np.float32)
    return float(corr), warp


def register_footprint(rgb: UInt8Array, depth_m: NDArray[np.floating], intr: Intrinsics,
                       prior: CameraPose, plane_z_m: float, rects: Sequence[Rect],
                       pitch_m: float, cfg: RegisterConfig | None = None,
                       detect: DetectConfig | None = None) -> Registration:
    """The camera pose that lays the footprint ``rects`` (world rectangles at ``plane_z_m``:
    the port floor and the deck) over the one seen in ``rgb`` and ``depth_m``.

    Raises :class:`BoardNotFound` when no plane or no footprint of the expected shape is seen.
    """
    cfg = cfg or RegisterConfig()
    plane = ground_plane(depth_m, intr, prior, plane_z_m, cfg)
    pose1 = level_pose(prior, plane, plane_z_m)
    pts, ok = camera_points(depth_m, intr, cfg.step)
    pts = np.compress(ok, pts, axis=1)
    world = pose1.rotation.T @ (pts - pose1.translation[:, None])
    height = plane.normal @ pts + plane.offset
    board = board_mask(rgb, detect)
    hsv = cv2.cvtColor(np.ascontiguousarray(rgb[:: cfg.step, :: cfg.step]), cv2.COLOR_RGB2HSV)
    deck = cv2.inRange(hsv, np.array([cfg.deck_hue[0], cfg.deck_min_saturation, 25], np.uint8),
                       np.array([cfg.deck_hue[1], 255, 255], np.uint8))
    coloured = (board[:: cfg.step, :: cfg.step] > 0) | (deck > 0)
    # A container's walls count down to the floor: only the ones facing away from the
    # camera's axis show, and leaving them out would pull the footprint towards it.
    fg = coloured.ravel()[ok] | (height > max(cfg.raised_m, 4 * plane.rms_m))

    res = max(cfg.min_res_m, cfg.res_share * pitch_m)
    xs0 = min(r[0] for r in rects) - cfg.pad_m
    xs1 = max(r[1] for r in rects) + cfg.pad_m
    ys0 = min(r[2] for r in rects) - cfg.pad_m
    ys1 = max(r[3] for r in rects) + cfg.pad_m
    f = cfg.coarse
    shape = (f * math.ceil((ys1 - ys0) / res / f), f * math.ceil((xs1 - xs0) / res / f))
    origin = (xs0, ys0)
    # The share of each raster cell's points that belong to the footprint: a soft image whose
    # edges fall between cells as the true ones do.
    ix = np.floor((world[0] - xs0) / res).astype(np.int64)
    iy = np.floor((world[1] - ys0) / res).astype(np.int64)
    inside = (ix >= 0) & (ix < shape[1]) & (iy >= 0) & (iy < shape[0])
    flat = iy[inside] * shape[1] + ix[inside]
    n_all = np.bincount(flat, minlength=shape[0] * shape[1]).reshape(shape)
    n_fg = np.bincount(flat, weights=fg[inside].astype(np.float64),
                       minlength=shape[0] * shape[1]).reshape(shape)
    seen = np.asarray(np.where(n_all > 0, n_fg / np.maximum(n_all, 1), 0.0), np.float32)
    # Cells no point fell in are unknown, not background: the floor a stack hides from the
    # camera, gaps between sparse points. They take no part in the fit.
    valid = np.asarray(n_all > 0, np.float32)
    template = _raster(rects, origin, res, shape)
    if float(seen.sum()) < 0.3 * float(template.sum()):
        raise BoardNotFound("the port's footprint is not in the depth image")

    # Coarse to fine: ``coarse`` times larger raster cells first, the shift alone (ECC turns
    # about the raster's corner, far from the footprint, and would trade a turn for part of
    # a large shift), then shift and turn; then the full raster.
    small = (shape[1] // f, shape[0] // f)
    t4, s4, v4 = (np.asarray(cv2.resize(x, small, interpolation=cv2.INTER_AREA), np.float32)
                  for x in (template, seen * valid, valid))
    warp = _ecc(t4, s4, v4, np.eye(2, 3, dtype=np.float32),
                [(cfg.blur_m[0] / (f * res), cv2.MOTION_TRANSLATION),
                 (cfg.blur_m[0] / (f * res), cv2.MOTION_EUCLIDEAN)], cfg)[1]
    # Coarse pixel j is centred on fine pixel f j + (f - 1) / 2.
    c = np.full(2, (f - 1) / 2)
    warp = np.column_stack([warp[:, :2], f * warp[:, 2] + c - warp[:, :2] @ c]).astype(np.float32)
    corr, warp = _ecc(template, seen * valid, valid, warp,
                      [(b / res, cv2.MOTION_EUCLIDEAN) for b in cfg.blur_m[1:]], cfg)
    if corr < cfg.min_correlation:
        raise BoardNotFound(f"the port's footprint fits badly (correlation {corr:.2f})")
    # warp: raster of the true world -> raster of the levelled pose's world.
    a = np.asarray(warp[:, :2], np.float64)
    o = np.array(origin) + res / 2  # the centre of raster cell (0, 0)
    b = res * np.asarray(warp[:, 2], np.float64) + o - a @ o
    a3 = np.eye(3)
    a3[:2, :2] = a
    b3 = np.array([b[0], b[1], 0.0])
    rot = pose1.rotation @ a3
    pose = CameraPose(rot, pose1.rotation @ b3 + pose1.translation)
    yaw = math.degrees(math.atan2(float(a[1, 0]), float(a[0, 0])))
    return Registration(pose, plane, float(corr), (float(b[0]), float(b[1])), yaw, board)
