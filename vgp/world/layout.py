"""Board geometry in the world, and the top camera's pinhole model; no MuJoCo needed.

The arm's base stands on the table top, the world's z = 0 plane; the board lies in front of it
(+x). Cell (row, col) maps to the world as the top camera sees it: row 0 is the far edge (+x),
column 0 the left edge (+y), so the top image reads like the scenario's text grid. The scene
(:mod:`vgp.exec.scene`) is built from this layout; vision maps cells to pixels with
:func:`board_geometry` and a :mod:`vgp.world.camera` model, or :func:`top_camera_pixel`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from vgp.model.mixed_pieces import Cell
from vgp.world.camera import GridGeometry

TOP_CAMERA_FOVY_DEG = 25.0  # narrow, so the camera sits high and sees the cells nearly square
#: Top image side over board side, at least: an 8x8 board still gets 50 px per cell in a
#: 640 px image.
TOP_CAMERA_MARGIN = 1.5
#: Camera error (shift [m], turn [deg] per axis) the top view's framing leaves room for: the
#: board stays whole in view when the camera is this far off (see ``framing_distance``).
TOP_CAMERA_TOLERANCE = (0.03, 3.0)


@dataclass(frozen=True)
class BoardLayout:
    """Where the board and its cells are in the world, and the sizes of things on it."""

    rows: int
    cols: int
    cell_size_m: float
    centre_x_m: float
    centre_y_m: float
    top_z_m: float  # board surface (the collision plane the blocks rest on)
    block_size_m: float  # cube edge

    @classmethod
    def for_board(cls, rows: int, cols: int, cell_size_m: float) -> BoardLayout:
        """A board in front of the base: near edge at least 0.25 m out, where a tool-down
        UR5e posture is comfortable; blocks fill 80 % of a cell."""
        depth_m = rows * cell_size_m
        centre_x = max(0.45, 0.25 + depth_m / 2)
        return cls(rows, cols, cell_size_m, centre_x, 0.0, 0.001, 0.8 * cell_size_m)

    @property
    def width_m(self) -> float:  # along y (columns)
        return self.cols * self.cell_size_m

    @property
    def depth_m(self) -> float:  # along x (rows)
        return self.rows * self.cell_size_m

    def cell_xy(self, cell: Cell) -> tuple[float, float]:
        """World (x, y) of a cell centre [m]."""
        r, c = cell
        x = self.centre_x_m + ((self.rows - 1) / 2 - r) * self.cell_size_m
        y = self.centre_y_m + ((self.cols - 1) / 2 - c) * self.cell_size_m
        return x, y

    def block_rest_z(self) -> float:
        """Height of a resting block's centre [m]."""
        return self.top_z_m + self.block_size_m / 2

    def nearest_cell(self, x_m: float, y_m: float) -> tuple[Cell | None, float]:
        """The cell whose centre is nearest to (x, y), None when off the board, and the
        distance to that centre [m]."""
        r = round((self.rows - 1) / 2 - (x_m - self.centre_x_m) / self.cell_size_m)
        c = round((self.cols - 1) / 2 - (y_m - self.centre_y_m) / self.cell_size_m)
        if not (0 <= r < self.rows and 0 <= c < self.cols):
            return None, math.inf
        cx, cy = self.cell_xy((r, c))
        return (r, c), math.hypot(x_m - cx, y_m - cy)

    def parking_xy(self, k: int) -> tuple[float, float]:
        """A spot on the table beside the board (the -y side) for removed block ``k``."""
        x = self.centre_x_m + self.depth_m / 2 - (k + 0.5) * 1.5 * self.block_size_m
        y = self.centre_y_m - self.width_m / 2 - 0.08
        return x, y


def board_geometry(layout: BoardLayout) -> GridGeometry:
    """The board's cells as a grid on the board plane (row 0 the far edge, column 0 the left)."""
    return GridGeometry(layout.rows, layout.cols, layout.cell_size_m,
                        (layout.centre_x_m + layout.depth_m / 2,
                         layout.centre_y_m + layout.width_m / 2), layout.top_z_m)


def framing_distance(half_side_m: float, fovy_deg: float, margin: float = TOP_CAMERA_MARGIN,
                     tolerance: tuple[float, float] = TOP_CAMERA_TOLERANCE) -> float:
    """Distance from a square top camera to a plane at which a square of half side
    ``half_side_m`` fills at most ``1 / margin`` of the image and stays in view when the
    camera is shifted by ``tolerance[0]`` metres and turned by ``tolerance[1]`` degrees."""
    t = math.tan(math.radians(fovy_deg) / 2)
    shift_m, turn_deg = tolerance
    by_margin = margin * half_side_m / t
    by_error = (half_side_m + shift_m) / (t - math.tan(math.radians(turn_deg)))
    return max(by_margin, by_error)


def top_camera_height(layout: BoardLayout, margin: float = TOP_CAMERA_MARGIN) -> float:
    """Height of the top camera: the board, and the block tops on it, fill at most
    ``1 / margin`` of the square image and stay in view under ``TOP_CAMERA_TOLERANCE``."""
    top_m = layout.top_z_m + layout.block_size_m
    half = max(layout.depth_m, layout.width_m) / 2
    return top_m + framing_distance(half, TOP_CAMERA_FOVY_DEG, margin)


def top_camera_pixel(
    layout: BoardLayout, point_m: tuple[float, float, float], width: int, height: int
) -> tuple[float, float]:
    """(column, row) in a ``width`` x ``height`` top image of a world point: the pinhole model
    of the top camera (vertical field of view, image up = +x, right = -y), for segmenting."""
    cam_z = top_camera_height(layout)
    focal_px = (height / 2) / math.tan(math.radians(TOP_CAMERA_FOVY_DEG) / 2)
    depth = cam_z - point_m[2]
    u = width / 2 - focal_px * (point_m[1] - layout.centre_y_m) / depth
    v = height / 2 - focal_px * (point_m[0] - layout.centre_x_m) / depth
    return u, v
