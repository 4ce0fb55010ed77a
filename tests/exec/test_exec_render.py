"""Headless rendering of the top and perspective views."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from vgp.exec.scene import PERSPECTIVE_CAMERA, TOP_CAMERA
from vgp.exec.sim import Simulation
from vgp.model.mixed_pieces import Grid
from vgp.world.layout import top_camera_pixel


@pytest.fixture(scope="module")
def sim(small_grid: Grid) -> Iterator[Simulation]:
    s = Simulation(small_grid, 0.05, (0, 0))
    yield s
    s.close()


def _cell_patch(sim: Simulation, img: np.ndarray, cell: tuple[int, int]) -> np.ndarray:
    """Pixels near the top-left corner of a block's top face (clear of the letter)."""
    x, y = sim.layout.cell_xy(cell)
    inset = 0.3 * sim.layout.block_size_m
    top = sim.layout.top_z_m + sim.layout.block_size_m
    u, v = top_camera_pixel(sim.layout, (x + inset, y + inset, top), img.shape[1], img.shape[0])
    r = 2
    return img[round(v) - r : round(v) + r, round(u) - r : round(u) + r]


def test_top_view_of_a_3x3_board_renders(sim: Simulation) -> None:
    img = sim.render(TOP_CAMERA, 160, 120, show_arm=False)
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    assert img.std() > 10  # board, lines and blocks, not a blank frame


def test_cells_land_where_the_camera_model_says(sim: Simulation) -> None:
    img = sim.render(TOP_CAMERA, 240, 240, show_arm=False).astype(float)
    # small grid: A (black) at c-0-0, X (white) at c-0-2, V (black) at c-1-1, c-2-2 empty board
    assert _cell_patch(sim, img, (0, 0)).mean() < 60
    assert _cell_patch(sim, img, (1, 1)).mean() < 60
    assert _cell_patch(sim, img, (0, 2)).mean() > 200
    board = _cell_patch(sim, img, (2, 2)).mean(axis=(0, 1))
    assert board[0] > board[2] + 30  # the board is tan, not grey or white


def test_depth_and_perspective(sim: Simulation) -> None:
    depth = sim.render_depth(TOP_CAMERA, 160, 120, show_arm=False)
    assert depth.shape == (120, 160)
    assert np.isfinite(depth).all()
    assert depth.max() - depth.min() > 0.03  # block tops stand 4 cm above the board
    persp = sim.render(PERSPECTIVE_CAMERA, 160, 120)
    assert persp.std() > 10
