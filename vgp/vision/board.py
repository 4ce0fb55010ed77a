"""Find the board in a top-camera image, recover the camera pose and rectify the board.

The camera's intrinsics are known (MuJoCo's vertical field of view, square pixels, principal
point at the image centre); its pose may be off by a few degrees and centimetres, so the board
is found from image evidence, not from the nominal pose:

1. *Board pixels*: the board is the one saturated, warm-hued surface in view (tan wood with
   brown grid lines); blocks are neutral black or white, the table grey, the port's ship deck
   blue. A light blur first, so sensor noise on black faces does not look saturated. When
   no board is found so, a colour cast may have turned the table board-coloured: the image
   is white-balanced on the surround (:func:`surround_balanced`) and looked at again.
2. *Outline*: the convex hull of the board pixels inside a generous window around where the
   nominal pose puts the board. Blocks on the edge cells cut notches into the board's outline
   (their top faces overhang its edge in a perspective view), the hull bridges them.
3. *Sides*: a straight line per side fitted to the hull's points away from the corners (a
   block in a corner cell cuts the corner off the hull), inward outliers dropped; the corners
   are the lines' intersections.
4. *Pose*: the four board corners with the intrinsics give the camera pose (planar PnP,
   IPPE), the solution with the camera above the board and nearest the nominal one.

With the pose any plane parallel to the board can be rectified: the block tops (board plane
plus the block height) for reading letters, the container tops of a stack at its height for
the port. ``height_map`` turns a depth image into heights above the board.

Pixel coordinates here are OpenCV's (pixel ``i`` is centred on ``i``, as in
:mod:`vgp.world.camera`); ``vgp.world.layout.top_camera_pixel`` puts pixel centres at
``i + 0.5``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import cast

import cv2
import numpy as np
from numpy.typing import NDArray

from vgp.vision import VisionError
from vgp.vision.features import CELL_PX
from vgp.world.camera import CameraPose, GridGeometry, Intrinsics

FloatArray = NDArray[np.float64]
UInt8Array = NDArray[np.uint8]


class BoardNotFound(VisionError):
    """No board outline in the image (out of view, occluded, too dark)."""


@dataclass(frozen=True)
class DetectConfig:
    """Thresholds of the board detection (HSV in OpenCV units: hue 0..180, S and V 0..255)."""

    hue: tuple[int, int] = (4, 32)  # warm: tan wood and its brown lines
    min_saturation: int = 45
    min_value: int = 28
    blur_px: int = 3
    window: float = 0.35  # search window around the nominal board [its longer side]
    corner_skip: float = 0.14  # share of each side near the corners left out of the fit
    band: float = 0.06  # points farther than this share of the side from it are not its
    inward_px: float = 1.0  # hull points more than this inside a side's line are dropped
    edge_offset_px: float = 0.9  # outward: contour pixel centres to the edge, blur [px]
    min_area: float = 0.12  # board pixels / nominal board area below: not found
    max_reprojection_px: float = 3.0
    surround: float = 0.12  # beyond the nominal board grown by this [its longer side]: table
    # The surround's median (max - min channel) / max above this: a cast, white-balance it
    # (the nominal grey-blue table: 0.08; a warm light's 1.28/0.72 cast: 0.4).
    cast: float = 0.15


@dataclass(frozen=True)
class BoardFit:
    """Where the board is in one image: its corners and the camera pose they give."""

    corners_px: FloatArray  # (4, 2) outer board corners, TL, TR, BR, BL
    pose: CameraPose
    intrinsics: Intrinsics
    geometry: GridGeometry
    reprojection_px: float
    from_image: bool = True  # False: the nominal pose, unchecked
    hull_px: FloatArray = field(default_factory=lambda: np.zeros((0, 2)), repr=False)
    mask: UInt8Array | None = field(default=None, repr=False)  # board pixels seen
    #: How the pose was found: "outline" (``find_board``), "depth" (the port's footprint in
    #: depth, ``vgp.vision.register``) or "nominal" (the calibrated pose, unchecked).
    source: str = "outline"

    def project(self, points_m: NDArray[np.floating]) -> FloatArray:
        return self.pose.project(points_m, self.intrinsics)

    def cell_corners_px(self, height_m: float = 0.0) -> FloatArray:
        """Pixels (rows+1, cols+1, 2) of the grid's line crossings at ``height_m``."""
        g = self.geometry
        vv, uu = np.mgrid[0 : g.rows + 1, 0 : g.cols + 1]
        px = self.project(g.world(uu.astype(float), vv.astype(float), height_m))
        return px.reshape(g.rows + 1, g.cols + 1, 2)


def board_mask(rgb: UInt8Array, cfg: DetectConfig | None = None) -> UInt8Array:
    """255 where a pixel looks like the board (saturated and warm), else 0."""
    cfg = cfg or DetectConfig()
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise VisionError(f"expected an H x W x 3 uint8 RGB image, got {rgb.shape} {rgb.dtype}")
    img = cv2.blur(rgb, (cfg.blur_px, cfg.blur_px)) if cfg.blur_px > 1 else rgb
    hsv = cv2.cvtColor(img, cv2.COLOR_RGB2HSV)
    lo = np.array([cfg.hue[0], cfg.min_saturation, cfg.min_value], np.uint8)
    hi = np.array([cfg.hue[1], 255, 255], np.uint8)
    return np.asarray(cv2.inRange(hsv, lo, hi), np.uint8)


def surround_balanced(rgb: UInt8Array, prior_px: FloatArray | None,
                      cfg: DetectConfig | None = None) -> UInt8Array:
    """``rgb`` white-balanced on what lies well outside the board (grey-world on the
    surround), when that surround looks coloured; else ``rgb`` itself.

    A colour cast (warm light) turns a grey table beige, and the board's warm-hue mask would
    take it. Whatever the table's own colour, the cast is what the surround's mean departs
    from neutral by: removing it leaves the board the one warm surface. A surround that is
    neutral already (the usual case) costs one subsampled median.
    """
    cfg = cfg or DetectConfig()
    if prior_px is None:
        return rgb
    side = max(float(np.linalg.norm(prior_px[(k + 1) % 4] - prior_px[k])) for k in range(4))
    quad = _grow_quad(prior_px, cfg.surround * side)
    step = 8
    small = np.ascontiguousarray(rgb[::step, ::step])
    out = np.full(small.shape[:2], 255, np.uint8)
    cv2.fillConvexPoly(out, np.round(quad / step).astype(np.int32), 0)
    px = small[out > 0].astype(np.float64)
    if len(px) < 50:
        return rgb
    mean = np.median(px, axis=0)
    if float(mean.max() - mean.min()) < cfg.cast * float(mean.max()) or float(mean.min()) < 4:
        return rgb
    gains = np.clip(mean.mean() / mean, 0.5, 2.0)
    return np.asarray(cv2.transform(rgb, np.diag(gains).astype(np.float32)), np.uint8)


def _grow_quad(quad: FloatArray, margin_px: float) -> FloatArray:
    """``quad`` (clockwise or not) with every side moved ``margin_px`` outwards."""
    c = quad.mean(axis=0)
    lines = []
    for k in range(4):
        a, b = quad[k], quad[(k + 1) % 4]
        d = (b - a) / max(float(np.linalg.norm(b - a)), 1e-9)
        n = np.array([d[1], -d[0]])
        if np.dot(n, a - c) < 0:
            n = -n
        lines.append((a + n * margin_px, d))
    out = []
    for k in range(4):
        (p, d), (q, e) = lines[k - 1], lines[k]
        m = np.column_stack([d, -e])
        if abs(np.linalg.det(m)) < 1e-9:
            return np.asarray(c + (quad - c) * 2.0, np.float64)
        t, _ = np.linalg.solve(m, q - p)
        out.append(p + t * d)
    return np.array(out)


def _window(mask: UInt8Array, prior_px: FloatArray | None, grow: float) -> UInt8Array:
    """``mask`` inside the prior's board quad grown by ``grow`` times its longer side on
    every side (the same margin for a long narrow board's short sides)."""
    if prior_px is None:
        return mask
    side = max(float(np.linalg.norm(prior_px[(k + 1) % 4] - prior_px[k])) for k in range(4))
    quad = _grow_quad(prior_px, grow * side)
    roi = np.zeros_like(mask)
    cv2.fillConvexPoly(roi, np.round(quad).astype(np.int32), 255)
    return np.asarray(cv2.bitwise_and(mask, roi), np.uint8)


def _dense_hull(mask: UInt8Array) -> FloatArray:
    """The convex hull of the mask's outline, sampled about every pixel."""
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    if not contours:
        return np.zeros((0, 2))
    pts = np.concatenate([c.reshape(-1, 2) for c in contours]).astype(np.float64)
    hull = cv2.convexHull(pts.astype(np.float32)).reshape(-1, 2).astype(np.float64)
    out: list[FloatArray] = []
    for a, b in zip(hull, np.roll(hull, -1, axis=0), strict=True):
        n = max(1, math.ceil(float(np.linalg.norm(b - a))))
        t = np.arange(n, dtype=np.float64)[:, None] / n
        out.append(a + (b - a) * t)
    return np.concatenate(out)


def _quad_from_edges(hull: FloatArray, reference: FloatArray, max_angle_deg: float = 15.0,
                     min_length_px: float = 10.0) -> FloatArray | None:
    """Corners from the hull's edges that run along the sides of ``reference`` (a quad,
    clockwise): a block on a corner cell cuts the corner off the hull with a slanted edge,
    which is no side; each side's line is fitted to the edges parallel to it on its side of
    the centre. None when a side has no such edge."""
    centre = reference.mean(axis=0)
    cos_max = math.cos(math.radians(max_angle_deg))
    a, b = hull, np.roll(hull, -1, axis=0)
    seg = b - a
    length = np.linalg.norm(seg, axis=1)
    ok = length > 0.5
    a, seg, length = a[ok], seg[ok], length[ok]
    unit = seg / length[:, None]
    mid = a + seg / 2
    lines: list[tuple[FloatArray, FloatArray]] = []
    for k in range(4):
        e = reference[(k + 1) % 4] - reference[k]
        e = e / np.linalg.norm(e)
        n = np.array([e[1], -e[0]])
        if np.dot(n, reference[k] - centre) < 0:
            n = -n
        align = unit @ e
        sel = (np.abs(align) > cos_max) & ((mid - centre) @ n > 0)
        if length[sel].sum() < min_length_px:
            return None
        w = length[sel]
        d = np.where(align[sel, None] >= 0, unit[sel], -unit[sel])
        direction = (d * w[:, None]).sum(axis=0)
        direction /= np.linalg.norm(direction)
        lines.append(((mid[sel] * w[:, None]).sum(axis=0) / w.sum(), direction))
    corners = []
    for k in range(4):
        (p, d), (q, e) = lines[k - 1], lines[k]
        m = np.column_stack([d, -e])
        if abs(np.linalg.det(m)) < 1e-6:
            return None
        t, _ = np.linalg.solve(m, q - p)
        corners.append(p + t * d)
    return np.array(corners)


def _initial_quad(hull: FloatArray, prior_px: FloatArray | None = None) -> FloatArray | None:
    """A first quadrilateral for the board: the hull's edges along the sides of the prior's
    quad (or of the hull's minimum-area rectangle), else a 4-vertex approximation."""
    h32 = hull.astype(np.float32).reshape(-1, 1, 2)
    reference = (_clockwise(prior_px) if prior_px is not None
                 else _clockwise(np.asarray(cv2.boxPoints(cv2.minAreaRect(h32)), np.float64)))
    quad = _quad_from_edges(hull, reference)
    if quad is not None:
        return quad
    perimeter = cv2.arcLength(h32, True)
    for eps in (0.01, 0.02, 0.03, 0.05, 0.08):
        approx = cv2.approxPolyDP(h32, eps * perimeter, True).reshape(-1, 2)
        if len(approx) == 4:
            return approx.astype(np.float64)
    rect = cv2.minAreaRect(h32)
    return np.asarray(cv2.boxPoints(rect), np.float64)


def _clockwise(quad: FloatArray) -> FloatArray:
    c = quad.mean(axis=0)
    ang = np.arctan2(quad[:, 1] - c[1], quad[:, 0] - c[0])  # image y down: clockwise
    return quad[np.argsort(ang)]


@dataclass(frozen=True)
class _Side:
    point: FloatArray  # a point of the fitted line [px]
    direction: FloatArray  # unit
    clipped: bool  # runs along the image border: not the board's edge


def _fit_sides(hull: FloatArray, quad: FloatArray, cfg: DetectConfig, size: tuple[int, int]
               ) -> list[_Side] | None:
    """Refit each side of ``quad`` (clockwise) to the hull points along it."""
    w, h = size
    sides: list[_Side] = []
    centre = quad.mean(axis=0)
    for i in range(4):
        a, b = quad[i], quad[(i + 1) % 4]
        length = float(np.linalg.norm(b - a))
        if length < 10:
            return None
        d = (b - a) / length
        n = np.array([d[1], -d[0]])
        if np.dot(n, a - centre) < 0:
            n = -n
        rel = hull - a
        t = rel @ d / length
        s = rel @ n
        sel = (t > cfg.corner_skip) & (t < 1 - cfg.corner_skip) & \
            (np.abs(s) < max(3.0, cfg.band * length))
        pts = hull[sel]
        if len(pts) < 8:
            return None
        on_border = (pts[:, 0] < 2) | (pts[:, 0] > w - 3) | (pts[:, 1] < 2) | (pts[:, 1] > h - 3)
        clipped = bool(on_border.mean() > 0.5)
        p0, dd = a, d
        for _ in range(3):
            p0 = pts.mean(axis=0)
            _, _, vt = np.linalg.svd(pts - p0, full_matrices=False)
            dd = vt[0] if np.dot(vt[0], d) >= 0 else -vt[0]
            nn = np.array([dd[1], -dd[0]])
            if np.dot(nn, n) < 0:
                nn = -nn
            r = (pts - p0) @ nn
            keep = r > r.max() - max(cfg.inward_px, 0.0) - 0.75
            if keep.all() or keep.sum() < 8:
                break
            pts = pts[keep]
        nn = np.array([dd[1], -dd[0]])
        if np.dot(nn, n) < 0:
            nn = -nn
        offset = 0.0 if clipped else cfg.edge_offset_px
        sides.append(_Side(p0 + nn * offset, dd, clipped))
    return sides


def _intersections(sides: list[_Side]) -> FloatArray | None:
    corners = []
    for i in range(4):
        p, d = sides[i - 1].point, sides[i - 1].direction
        q, e = sides[i].point, sides[i].direction
        m = np.column_stack([d, -e])
        if abs(np.linalg.det(m)) < 1e-6:
            return None
        s, _ = np.linalg.solve(m, q - p)
        corners.append(p + s * d)
    return np.array(corners)


def _pose_from_sides(sides: list[_Side], geom: GridGeometry, intr: Intrinsics,
                     start: CameraPose) -> tuple[CameraPose, float]:
    """Pose whose projected board edges lie on the unclipped fitted sides (sides in the
    order top, right, bottom, left), by damped Gauss-Newton from ``start``; RMS residual [px].

    Three sides fix the pose; weak pulls towards ``start``'s orientation and height keep the
    directions the lines leave loose (which barely move the image) from drifting.
    """
    world = geom.corners()
    edges = [(k, (k + 1) % 4) for k in range(4)]
    lines = []
    for k, s in enumerate(sides):
        if not s.clipped:
            n = np.array([s.direction[1], -s.direction[0]])
            lines.append((edges[k], n, float(n @ s.point)))
    r0, _ = cv2.Rodrigues(start.rotation)
    x = np.concatenate([np.asarray(r0, np.float64).ravel(), start.translation])
    z0 = float(start.centre[2])

    def residual(v: FloatArray) -> FloatArray:
        rot, _ = cv2.Rodrigues(v[:3])
        pose = CameraPose(np.asarray(rot, np.float64), v[3:])
        px = pose.project(world, intr)
        res = [n @ px[a] - c for (a, _), n, c in lines] + [n @ px[b] - c for (_, b), n, c in lines]
        prior = np.concatenate([(v[:3] - np.asarray(r0).ravel()) * 20.0,
                                [(float(pose.centre[2]) - z0) * 20.0]])
        return np.concatenate([np.array(res), prior])

    lam = 1e-3
    r = residual(x)
    for _ in range(30):
        jac = np.empty((len(r), 6))
        for j in range(6):
            dx = np.zeros(6)
            dx[j] = 1e-6
            jac[:, j] = (residual(x + dx) - r) / 1e-6
        a = jac.T @ jac
        step = np.linalg.solve(a + lam * np.diag(np.diag(a) + 1e-9), -jac.T @ r)
        r_new = residual(x + step)
        if r_new @ r_new < r @ r:
            x, r, lam = x + step, r_new, lam * 0.3
            if np.abs(step).max() < 1e-9:
                break
        else:
            lam *= 10
    rot, _ = cv2.Rodrigues(x[:3])
    n_lines = 2 * len(lines)
    return CameraPose(np.asarray(rot, np.float64), x[3:]), float(
        np.sqrt(np.mean(r[:n_lines] ** 2)))


def _order_like(quad: FloatArray, prior_px: FloatArray | None) -> FloatArray:
    """Corners in the order TL, TR, BR, BL: the cyclic order nearest the prior's corners,
    else the one starting nearest the image's top-left."""
    q = _clockwise(quad)
    if prior_px is None:
        start = int(np.argmin(q.sum(axis=1)))
        return np.roll(q, -start, axis=0)
    best = min(range(4), key=lambda k: float(np.linalg.norm(np.roll(q, -k, axis=0) - prior_px)))
    return np.roll(q, -best, axis=0)


def pose_from_corners(corners_px: FloatArray, geom: GridGeometry, intr: Intrinsics,
                      prior: CameraPose | None = None) -> tuple[CameraPose, float]:
    """Camera pose from the image positions of the board's outer corners (TL, TR, BR, BL),
    and the RMS reprojection error [px]; the IPPE solution with the camera above the board
    (and nearest ``prior``, if given)."""
    origin, a = geom.transform_board_to_world()
    local = np.array([[0, 0, 0], [geom.cols, 0, 0], [geom.cols, geom.rows, 0],
                      [0, geom.rows, 0]], np.float64) * geom.cell_m
    n, rvecs, tvecs, errs = cv2.solvePnPGeneric(
        local, np.asarray(corners_px, np.float64).reshape(-1, 1, 2), intr.matrix(), None,
        flags=cv2.SOLVEPNP_IPPE)
    if n == 0:
        raise BoardNotFound("no camera pose fits the board corners")
    candidates: list[tuple[float, CameraPose, float]] = []
    for k in range(n):
        r_local, _ = cv2.Rodrigues(rvecs[k])
        rot = np.asarray(r_local, np.float64) @ a.T
        trans = np.asarray(tvecs[k], np.float64).ravel() - rot @ origin
        pose = CameraPose(rot, trans)
        if pose.centre[2] <= geom.plane_z_m:
            continue
        err = float(np.asarray(errs).ravel()[k]) if errs is not None else 0.0
        score = err + (0.05 * pose.angle_to(prior) if prior is not None else 0.0)
        candidates.append((score, pose, err))
    if not candidates:
        raise BoardNotFound("the board corners put the camera under the board")
    _, pose, err = min(candidates, key=lambda c: c[0])
    return pose, err


def nominal_fit(geom: GridGeometry, intr: Intrinsics, pose: CameraPose) -> BoardFit:
    """The board where the nominal pose puts it (no image evidence)."""
    return BoardFit(pose.project(geom.corners(), intr), pose, intr, geom, 0.0, from_image=False,
                    source="nominal")


def find_board(rgb: UInt8Array, geom: GridGeometry, intr: Intrinsics,
               prior: CameraPose | None = None, cfg: DetectConfig | None = None) -> BoardFit:
    """Locate the board in ``rgb`` and recover the camera pose (see the module docstring).

    ``prior`` (the nominal camera pose) narrows the search and orders the corners; without it
    the whole image is searched and the corner nearest the image's top-left is cell (0, 0)'s.
    Raises :class:`BoardNotFound` when no plausible board outline is seen.
    """
    cfg = cfg or DetectConfig()
    if rgb.shape[:2] != (intr.height, intr.width):
        raise VisionError(f"image is {rgb.shape[1]}x{rgb.shape[0]}, intrinsics are for "
                          f"{intr.width}x{intr.height}")
    prior_px = prior.project(geom.corners(), intr) if prior is not None else None
    try:
        return _find_board(rgb, geom, intr, prior, prior_px, cfg)
    except BoardNotFound:
        balanced = surround_balanced(rgb, prior_px, cfg)
        if balanced is rgb:
            raise
        # A colour cast may have made the table board-coloured: look again without it.
        return _find_board(balanced, geom, intr, prior, prior_px, cfg)


def _find_board(looked: UInt8Array, geom: GridGeometry, intr: Intrinsics,
                prior: CameraPose | None, prior_px: FloatArray | None, cfg: DetectConfig
                ) -> BoardFit:
    """``find_board`` on the colours of ``looked`` (the image or its white-balanced copy)."""
    mask = _window(board_mask(looked, cfg), prior_px, cfg.window)
    area = float(np.count_nonzero(mask))
    expected = (float(cv2.contourArea(prior_px.astype(np.float32))) if prior_px is not None
                else float(mask.size))
    if prior_px is not None and area < cfg.min_area * expected:
        raise BoardNotFound(f"only {area:.0f} board-coloured pixels where the board should be "
                            f"({expected:.0f} expected)")
    # Specks of board colour elsewhere (noise) must not stretch the hull.
    mask = np.asarray(cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8)),
                      np.uint8)
    hull = _dense_hull(mask)
    if len(hull) < 40:
        raise BoardNotFound("no board outline in the image")
    quad = _initial_quad(hull, prior_px)
    if quad is None:
        raise BoardNotFound("the board outline has no four sides")
    quad = _order_like(quad, prior_px)
    size = (intr.width, intr.height)
    sides: list[_Side] = []
    for _ in range(2):
        fitted = _fit_sides(hull, quad, cfg, size)
        corners = _intersections(fitted) if fitted is not None else None
        if fitted is None or corners is None:
            raise BoardNotFound("the board's sides cannot be fitted")
        sides = fitted
        quad = _order_like(corners, prior_px)
    clipped = sum(s.clipped for s in sides)
    if clipped == 0:
        pose, err = pose_from_corners(quad, geom, intr, prior)
    elif clipped == 1 and prior is not None:
        pose, err = _pose_from_sides(sides, geom, intr, prior)
        quad = pose.project(geom.corners(), intr)
    else:
        raise BoardNotFound(f"the board is not in view: {clipped} of its sides are cut by "
                            "the image border")
    if err > cfg.max_reprojection_px:
        raise BoardNotFound(f"the board outline is no rectangle seen in perspective "
                            f"(reprojection {err:.1f} px)")
    return BoardFit(quad, pose, intr, geom, err, True, hull, mask)


def rectify(image: NDArray[np.generic], fit: BoardFit, height_m: float = 0.0,
            cell_px: int = CELL_PX, interpolation: int = cv2.INTER_LINEAR,
            border_value: float = 0.0) -> NDArray[np.generic]:
    """Top view of the plane ``height_m`` above the board: ``rows*cell_px x cols*cell_px``,
    cell (r, c) in ``[r*cell_px, (r+1)*cell_px)``. Works for RGB and single-channel images."""
    g = fit.geometry
    h = _grid_to_pixel(fit, height_m)
    s = 1.0 / cell_px
    rect_to_grid = np.array([[s, 0, 0.5 * s], [0, s, 0.5 * s], [0, 0, 1]], np.float64)
    m = h @ rect_to_grid
    src = cast("NDArray[np.float32]", np.asarray(image))
    out = cv2.warpPerspective(src, m, (g.cols * cell_px, g.rows * cell_px),
                              flags=interpolation | cv2.WARP_INVERSE_MAP,
                              borderMode=cv2.BORDER_CONSTANT, borderValue=border_value)
    return np.asarray(out)


def _grid_to_pixel(fit: BoardFit, height_m: float) -> FloatArray:
    """Homography from grid coordinates [cells] at ``height_m`` to image pixels."""
    g = fit.geometry
    p0 = g.world(np.array([0.0]), np.array([0.0]), height_m)[0]
    pu = g.world(np.array([1.0]), np.array([0.0]), height_m)[0] - p0
    pv = g.world(np.array([0.0]), np.array([1.0]), height_m)[0] - p0
    r, t = fit.pose.rotation, fit.pose.translation
    return np.asarray(fit.intrinsics.matrix() @ np.column_stack([r @ pu, r @ pv, r @ p0 + t]),
                      np.float64)


def world_points(depth_m: NDArray[np.floating], pose: CameraPose, intr: Intrinsics,
                 step: int = 1) -> FloatArray:
    """World points (H / step, W / step, 3) of every ``step``-th pixel of a depth image
    (distance along the camera axis [m])."""
    if depth_m.shape != (intr.height, intr.width):
        raise VisionError(f"depth image is {depth_m.shape}, intrinsics are for "
                          f"{intr.height}x{intr.width}")
    d = np.asarray(depth_m[::step, ::step], np.float64)
    rx = (np.arange(0, intr.width, step) - intr.cx) / intr.fx
    ry = (np.arange(0, intr.height, step) - intr.cy) / intr.fy
    # world = R^T (cam - t), cam = d (rx, ry, 1): per axis an affine map of d rx, d ry, d.
    rot, t = pose.rotation, pose.translation
    out = np.empty((*d.shape, 3), np.float64)
    for k in range(3):
        a, b, c = rot[0, k], rot[1, k], rot[2, k]
        out[..., k] = d * (a * rx[None, :] + b * ry[:, None] + c) - float(rot[:, k] @ t)
    return out


@dataclass(frozen=True)
class Plane:
    """The board plane in the camera frame: ``height(P) = normal . P + offset`` [m]."""

    normal: FloatArray  # unit, towards the camera
    offset: float
    rms_m: float = 0.0


def fit_depth_plane(depth_m: NDArray[np.floating], fit: BoardFit, step: int = 6,
                    below_m: float | None = None) -> Plane:
    """Fit the board plane to the depth of the board pixels the detection saw.

    ``below_m``: first drop the pixels higher than this above the board plane the fit's pose
    gives (block tops a colour cast made board-coloured would otherwise tilt the plane).

    Heights are measured from this plane rather than from the camera pose: for a narrow
    field of view the pose's tilt is poorly fixed by four corners (a tilt and a shift look
    alike), while depth gives the plane directly.
    """
    intr = fit.intrinsics
    if fit.mask is None:
        raise VisionError("the board fit has no board pixels to fit a plane to")
    # Away from the mask's edges: a pixel blending the board with a block beside it is
    # board-coloured in RGB but has the block's depth.
    inner = cv2.erode(fit.mask, np.ones((5, 5), np.uint8))
    m = inner[::step, ::step] > 0
    ys, xs = np.nonzero(m)
    ys, xs = ys * step, xs * step
    d = np.asarray(depth_m, np.float64)[ys, xs]
    ok = np.isfinite(d) & (d > 0)
    if ok.sum() < 50:
        raise BoardNotFound("too few board pixels with depth to fit the board plane")
    xs, ys, d = xs[ok], ys[ok], d[ok]
    pts = np.stack([(xs - intr.cx) / intr.fx * d, (ys - intr.cy) / intr.fy * d, d], axis=1)
    keep = np.ones(len(pts), bool)
    if below_m is not None:
        posed = plane_from_pose(fit.pose, fit.geometry.plane_z_m)
        low = pts @ posed.normal + posed.offset < below_m
        if low.sum() >= 50:
            keep = low
    normal, centre, rms = np.array([0.0, 0.0, -1.0]), pts.mean(axis=0), 0.0
    for _ in range(4):
        sel = pts[keep]
        centre = sel.mean(axis=0)
        q = sel - centre
        _, vecs = np.linalg.eigh(q.T @ q)  # the scatter's least direction: the normal
        normal = vecs[:, 0]
        r = (pts - centre) @ normal
        rms = float(np.sqrt(np.mean(r[keep] ** 2)))
        # Trimmed by the median deviation: robust to a share of outliers (block tops).
        med = float(np.median(r))
        mad = 1.4826 * float(np.median(np.abs(r - med)))
        keep = np.abs(r - med) < max(3 * mad, 0.002)
    offset = -float(normal @ centre)
    if offset < 0:  # the camera (origin) must be above the board
        normal, offset = -normal, -offset
    return Plane(normal, offset, rms)


def refine_with_plane(fit: BoardFit, plane: Plane, max_rms_px: float = 3.0) -> BoardFit:
    """``fit`` with the pose that puts the board's corners on the board plane seen in depth.

    Four corners of a board seen through a narrow lens fix the pose poorly: a small tilt and
    a shift look alike, which hardly moves the board plane's image but moves a plane above it
    (the block tops) by pixels. Depth fixes the tilt and the distance: each corner's ray is
    cut with the depth plane, and the rigid motion from the board's corners in the world to
    these four camera-frame points (Kabsch) is the pose. A result whose corners reproject
    more than ``max_rms_px`` (RMS) from the image's is not used.
    """
    g = fit.geometry
    intr = fit.intrinsics
    uv = np.asarray(fit.corners_px, np.float64)
    rays = np.column_stack([(uv[:, 0] - intr.cx) / intr.fx, (uv[:, 1] - intr.cy) / intr.fy,
                            np.ones(len(uv))])
    den = rays @ plane.normal
    if np.any(den > -1e-9):
        return fit
    cam = rays * (-plane.offset / den)[:, None]
    world = g.corners()
    wc, cc = world.mean(axis=0), cam.mean(axis=0)
    u, _, vt = np.linalg.svd((world - wc).T @ (cam - cc))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    rot = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    pose = CameraPose(np.asarray(rot, np.float64), np.asarray(cc - rot @ wc, np.float64))
    rms = float(np.sqrt(np.mean((pose.project(world, intr) - uv) ** 2)))
    if rms > max_rms_px or pose.centre[2] <= g.plane_z_m:
        return fit
    return BoardFit(fit.corners_px, pose, intr, g, rms, fit.from_image, fit.hull_px, fit.mask,
                    fit.source)


def plane_from_pose(pose: CameraPose, plane_z_m: float) -> Plane:
    """The board plane ``z = plane_z_m`` in the camera frame of ``pose``."""
    n = pose.rotation @ np.array([0.0, 0.0, 1.0])
    return Plane(n, -float(n @ pose.translation) - plane_z_m)


def height_image(depth_m: NDArray[np.floating], plane: Plane, intr: Intrinsics,
                 step: int = 1) -> NDArray[np.float32]:
    """Height above the board plane [m] of every ``step``-th pixel of a depth image."""
    h, w = depth_m.shape
    rx = ((np.arange(0, w, step, dtype=np.float32) - intr.cx) / intr.fx)[None, :]
    ry = ((np.arange(0, h, step, dtype=np.float32) - intr.cy) / intr.fy)[:, None]
    n = plane.normal.astype(np.float32)
    d = np.asarray(depth_m[::step, ::step], np.float32)
    return np.asarray(d * (n[0] * rx + n[1] * ry + n[2]) + np.float32(plane.offset), np.float32)


def rectified_heights(depth_m: NDArray[np.floating], fit: BoardFit, plane: Plane,
                      height_m: float = 0.0, cell_px: int = CELL_PX) -> NDArray[np.float32]:
    """Heights above the board [m] of what each pixel of ``rectify(..., height_m)`` shows.

    The depth image is warped like the colour one (nearest neighbour, so block edges do not
    blend with the board); each depth is measured from the board ``plane`` along its pixel's
    ray (depth is the distance along the optical axis: the point is ``d K^-1 (u, v, 1)``).
    """
    g = fit.geometry
    d = np.asarray(rectify(np.asarray(depth_m, np.float32), fit, height_m, cell_px,
                           cv2.INTER_NEAREST, border_value=0.0), np.float32)
    h = _grid_to_pixel(fit, height_m)
    s = 1.0 / cell_px
    m = h @ np.array([[s, 0, 0.5 * s], [0, s, 0.5 * s], [0, 0, 1]], np.float64)
    # The ray's direction is smooth over the board: computed on a coarse grid, then resized.
    n = 9
    ys, xs = np.meshgrid(np.linspace(0, g.rows * cell_px - 1, n),
                         np.linspace(0, g.cols * cell_px - 1, n), indexing="ij")
    den = m[2, 0] * xs + m[2, 1] * ys + m[2, 2]
    u = (m[0, 0] * xs + m[0, 1] * ys + m[0, 2]) / den
    v = (m[1, 0] * xs + m[1, 1] * ys + m[1, 2]) / den
    intr = fit.intrinsics
    nn = plane.normal
    coarse = nn[0] * (u - intr.cx) / intr.fx + nn[1] * (v - intr.cy) / intr.fy + nn[2]
    k = cv2.resize(coarse.astype(np.float32), (g.cols * cell_px, g.rows * cell_px),
                   interpolation=cv2.INTER_LINEAR)
    z = d * k + np.float32(plane.offset)
    return np.asarray(np.where(d > 0, z, np.nan), np.float32)
