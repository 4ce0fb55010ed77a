"""The MjSpec scene: board, lettered blocks, cameras."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from vgp.exec.scene import PERSPECTIVE_CAMERA, TOP_CAMERA, build_scene, letter_face
from vgp.model.mixed_pieces import Grid
from vgp.world.layout import BoardLayout


def test_blocks_stand_in_their_cells(small_grid: Grid) -> None:
    scene = build_scene(small_grid, 0.05)
    m = scene.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert sorted(b.letter for b in scene.blocks) == ["A", "V", "X"]
    for b in scene.blocks:
        pos = d.xpos[m.body(b.name).id]
        cell, off = scene.layout.nearest_cell(float(pos[0]), float(pos[1]))
        assert cell is not None and small_grid[cell[0]][cell[1]] == b.letter
        assert off < 1e-9
        assert m.equality(b.weld).id >= 0
        assert not d.eq_active[m.equality(b.weld).id]
    assert m.camera(TOP_CAMERA).id >= 0 and m.camera(PERSPECTIVE_CAMERA).id >= 0
    assert m.opt.enableflags & mujoco.mjtEnableBit.mjENBL_SLEEP


def test_layout_geometry() -> None:
    lay = BoardLayout.for_board(4, 5, 0.05)
    # row 0 is the far edge (+x), column 0 the left edge (+y) as seen from the top camera
    assert lay.cell_xy((0, 0))[0] > lay.cell_xy((3, 0))[0]
    assert lay.cell_xy((0, 0))[1] > lay.cell_xy((0, 4))[1]
    for cell in [(0, 0), (2, 3), (3, 4)]:
        x, y = lay.cell_xy(cell)
        assert lay.nearest_cell(x + 0.01, y - 0.01)[0] == cell
    assert lay.nearest_cell(lay.centre_x_m + 1.0, 0.0) == (None, float("inf"))
    assert lay.cell_xy((3, 0))[0] - lay.cell_size_m / 2 >= 0.25  # near edge reachable


@pytest.mark.parametrize(("letter", "bg", "fg"), [("A", 30, 235), ("X", 230, 25)])
def test_letter_faces_follow_the_paper_colours(letter: str, bg: int, fg: int) -> None:
    img = letter_face(letter)
    assert img.shape == (128, 128, 3)
    assert img[0, 0, 0] == bg
    assert (np.abs(img[..., 0].astype(int) - fg) < 10).sum() > 500  # the strokes


def test_scene_has_table_board_and_generated_letter_textures(small_grid: Grid) -> None:
    """Textures are drawn at build time (no image files): one cube texture per letter with
    the letter on the top face, black blocks with white letters and white with black."""
    m = build_scene(small_grid, 0.05).model
    for geom in ("table", "board"):
        assert m.geom(geom).id >= 0
    assert m.geom("board").type == mujoco.mjtGeom.mjGEOM_PLANE
    names = {m.texture(i).name for i in range(m.ntex)}
    assert {"board", "letter_A", "letter_V", "letter_X"} <= names
    for letter, dark in [("A", True), ("V", True), ("X", False)]:
        t = m.texture(f"letter_{letter}")
        assert t.type == mujoco.mjtTexture.mjTEXTURE_CUBE
        w, h = int(t.width[0]), int(t.height[0])
        adr = int(m.tex_adr[t.id])
        faces = m.tex_data[adr : adr + w * h * 3].reshape(6, w, w, 3)
        top, side = faces[4].astype(int), faces[0].astype(int)  # +z face, a side face
        assert (side.mean() < 60) == dark  # block colour
        assert np.array_equal(top, letter_face(letter).astype(int))
        stroke = (np.abs(top - (235 if dark else 25)) < 30).all(axis=2).sum()
        assert stroke > 500  # the letter, in the other colour
    # every block's geom wears its letter's material
    blocks = build_scene(small_grid, 0.05).blocks
    for b in blocks:
        assert m.mat(int(m.geom_matid[m.geom(b.name).id])).name == f"letter_{b.letter}"


def _in_view_under_error(eye: np.ndarray, points: np.ndarray, fovy_deg: float, shift: float,
                         turn_deg: float) -> float:
    """Smallest distance [share of the half image] of ``points`` inside a square top image
    (looking down -z, image up +x) from ``eye`` shifted by +-``shift`` and turned by
    +-``turn_deg`` about every axis, over all sign combinations; negative: out of view."""
    import itertools
    import math

    import cv2

    t = math.tan(math.radians(fovy_deg) / 2)
    worst = math.inf
    # Nominal camera axes in the world: right = -y, up = +x, looking along -z.
    base = np.column_stack([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    for signs in itertools.product((-1, 1), repeat=6):
        s = np.array(signs, float)
        turn, _ = cv2.Rodrigues(np.radians(turn_deg) * s[3:])
        rot = np.asarray(turn) @ base
        rel = (points - (eye + shift * s[:3])) @ rot  # camera coordinates (x right, y up, z back)
        u, v = rel[:, 0] / -rel[:, 2], rel[:, 1] / -rel[:, 2]
        worst = min(worst, float((t - np.maximum(np.abs(u), np.abs(v))).min() / t))
    return worst


@pytest.mark.parametrize(("rows", "cols", "cell"), [(8, 8, 0.05), (4, 4, 0.05), (3, 5, 0.06)])
def test_top_camera_keeps_the_board_in_view_under_camera_error(rows: int, cols: int,
                                                               cell: float) -> None:
    """The framing leaves room for +-2 cm and +-2 deg on every axis at once (the vision
    benchmark's camera error): the board's corners and the block tops on its edge cells stay
    inside the image; the board fills at most 1/1.5 of it."""
    from vgp.world.layout import TOP_CAMERA_FOVY_DEG, TOP_CAMERA_MARGIN, top_camera_height

    lay = BoardLayout.for_board(rows, cols, cell)
    grid: Grid = tuple(tuple("A" for _ in range(cols)) for _ in range(rows))
    m = build_scene(grid, cell, lay).model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    eye = np.array(d.cam_xpos[m.camera(TOP_CAMERA).id])
    assert eye[2] == pytest.approx(top_camera_height(lay))
    x0, x1 = lay.centre_x_m - lay.depth_m / 2, lay.centre_x_m + lay.depth_m / 2
    y0, y1 = lay.centre_y_m - lay.width_m / 2, lay.centre_y_m + lay.width_m / 2
    pts = np.array([[x, y, z] for x in (x0, x1) for y in (y0, y1)
                    for z in (lay.top_z_m, lay.top_z_m + lay.block_size_m)])
    assert _in_view_under_error(eye, pts, TOP_CAMERA_FOVY_DEG, 0.02, 2.0) > 0.05
    nominal = _in_view_under_error(eye, pts[::2], TOP_CAMERA_FOVY_DEG, 0.0, 0.0)
    assert nominal >= 1 - 1 / TOP_CAMERA_MARGIN - 1e-9


def test_block_faces_are_the_recognisers_glyphs() -> None:
    """The rendered top faces are vision's clean glyphs (``vgp.vision.letters.clean_glyph``,
    turned to the top camera), so the letter network sees the glyphs it was trained on."""
    from vgp.vision.letters import clean_glyph
    from vgp.world.glyphs import Colour, shade

    for letter, colour in [("K", Colour.BLACK), ("T", Colour.WHITE)]:
        want = np.rot90(shade(clean_glyph(letter), colour), k=-1)
        assert np.array_equal(letter_face(letter), want)
