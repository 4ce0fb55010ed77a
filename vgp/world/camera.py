"""The pinhole camera model and the image a camera gives: intrinsics, pose, a grid on a plane.

Pixel coordinates are OpenCV's: pixel ``i`` is centred on ``i``, x right, y down. The camera
frame is OpenCV's too (x right, y down, z forward along the optical axis). World points are
metres in the world frame of :mod:`vgp.world.layout` (z up, the table top at z = 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
UInt8Array = NDArray[np.uint8]


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics [px] of a ``width`` x ``height`` image."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    @classmethod
    def from_fovy(cls, fovy_deg: float, width: int, height: int) -> Intrinsics:
        """A camera given by its vertical field of view (MuJoCo's): square pixels, principal
        point at the image centre."""
        f = (height / 2) / math.tan(math.radians(fovy_deg) / 2)
        return cls(f, f, width / 2 - 0.5, height / 2 - 0.5, width, height)

    def matrix(self) -> FloatArray:
        """The 3 x 3 camera matrix K: camera frame to homogeneous pixels."""
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1]], np.float64)


@dataclass(frozen=True)
class CameraPose:
    """The world-to-camera transform: ``p_camera = rotation @ p_world + translation`` [m]."""

    rotation: FloatArray  # (3, 3)
    translation: FloatArray  # (3,) [m]

    @property
    def centre(self) -> FloatArray:
        """Camera centre in the world [m]."""
        return np.asarray(-self.rotation.T @ self.translation, np.float64)

    def project(self, points_m: NDArray[np.floating], intr: Intrinsics) -> FloatArray:
        """Pixels (N, 2) of world points (N, 3)."""
        pc = np.asarray(points_m, np.float64) @ self.rotation.T + self.translation
        return np.stack([intr.fx * pc[:, 0] / pc[:, 2] + intr.cx,
                         intr.fy * pc[:, 1] / pc[:, 2] + intr.cy], axis=1)

    def angle_to(self, other: CameraPose) -> float:
        """Rotation between two poses [deg]."""
        c = (np.trace(self.rotation @ other.rotation.T) - 1) / 2
        return math.degrees(math.acos(float(np.clip(c, -1, 1))))


@dataclass(frozen=True)
class GridGeometry:
    """A board of ``rows x cols`` square cells lying flat in the world.

    ``corner_m`` is the world (x, y) of the outer corner of cell (0, 0); rows run along
    ``row_dir`` and columns along ``col_dir`` (unit world xy vectors). For both vgp scenes
    row 0 is the far edge (+x) and column 0 the left one (+y) as the top camera sees them:
    ``row_dir = (-1, 0)``, ``col_dir = (0, -1)``. Grid coordinates are (col, row) [cells from
    the outer corner]: cell (r, c) covers ``[c, c + 1) x [r, r + 1)``.
    """

    rows: int
    cols: int
    cell_m: float
    corner_m: tuple[float, float]
    plane_z_m: float
    row_dir: tuple[float, float] = (-1.0, 0.0)
    col_dir: tuple[float, float] = (0.0, -1.0)

    def world(self, col_cells: NDArray[np.floating], row_cells: NDArray[np.floating],
              height_m: float = 0.0) -> FloatArray:
        """World points (N, 3) at grid coordinates [cells from the outer corner], ``height_m``
        above the board."""
        u = np.asarray(col_cells, np.float64).ravel() * self.cell_m
        v = np.asarray(row_cells, np.float64).ravel() * self.cell_m
        x = self.corner_m[0] + u * self.col_dir[0] + v * self.row_dir[0]
        y = self.corner_m[1] + u * self.col_dir[1] + v * self.row_dir[1]
        return np.stack([x, y, np.full_like(x, self.plane_z_m + height_m)], axis=1)

    def cell_of(self, x_m: NDArray[np.floating], y_m: NDArray[np.floating]
                ) -> tuple[FloatArray, FloatArray]:
        """Grid coordinates (col, row) [cells from the outer corner] of world points."""
        dx = np.asarray(x_m, np.float64) - self.corner_m[0]
        dy = np.asarray(y_m, np.float64) - self.corner_m[1]
        u = (dx * self.col_dir[0] + dy * self.col_dir[1]) / self.cell_m
        v = (dx * self.row_dir[0] + dy * self.row_dir[1]) / self.cell_m
        return u, v

    def corners(self, height_m: float = 0.0) -> FloatArray:
        """World outer corners (4, 3): top-left, top-right, bottom-right, bottom-left."""
        return self.world(np.array([0, self.cols, self.cols, 0]),
                          np.array([0, 0, self.rows, self.rows]), height_m)

    def transform_board_to_world(self) -> tuple[FloatArray, FloatArray]:
        """The board frame in the world: its origin [m] and rotation, ``p_world = origin +
        rotation @ p_board``. The board frame has its origin at the (0, 0) corner, x along
        the columns, y along the rows (z then points down into the board for vgp's grids)."""
        ex = np.array([self.col_dir[0], self.col_dir[1], 0.0])
        ey = np.array([self.row_dir[0], self.row_dir[1], 0.0])
        a = np.column_stack([ex, ey, np.cross(ex, ey)])
        return np.array([self.corner_m[0], self.corner_m[1], self.plane_z_m]), a


@dataclass(frozen=True)
class Frame:
    """One camera image and the camera model it was taken with: what vision reads.

    ``nominal_pose`` is the pose the cell's calibration gives (it may be off by a few degrees
    and centimetres: vision finds the true one from the image). ``true_pose`` is the pose the
    image was really taken from when that is known (a simulated camera), for checking what
    vision finds; vision never reads it.
    """

    rgb: UInt8Array  # (H, W, 3)
    depth: NDArray[np.float32] | None  # (H, W) [m] along the camera axis
    intrinsics: Intrinsics
    nominal_pose: CameraPose | None
    true_pose: CameraPose | None = None
