"""Blocks found, not cells assumed: poses from a top-face mask, and rendered boards with
turned and off-centre blocks, colour casts and blur read without a confidently wrong cell."""

from __future__ import annotations

import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import cv2
import numpy as np
import pytest

from vgp.exec.camera import Perturbation, capture
from vgp.exec.sim import Simulation
from vgp.model.mixed_pieces import generate
from vgp.vision.blocks import block_coverage, find_blocks, read_blocks
from vgp.vision.cells import LetterRecogniser
from vgp.vision.observe import BOARD_FILL, read_board

S = 50  # px per cell of the rectified board


@pytest.fixture(scope="module")
def rec() -> LetterRecogniser:
    return LetterRecogniser.load()


def _square(mask: np.ndarray, cx: float, cy: float, yaw_deg: float, side: float) -> None:
    """A filled face of ``side`` px centred on (cx, cy), turned counter-clockwise on screen."""
    pts = cv2.boxPoints(((cx, cy), (side, side), -yaw_deg))
    cv2.fillConvexPoly(mask, np.round(pts * 16).astype(np.int32), 1, cv2.LINE_8, 4)


def test_poses_from_a_face_mask() -> None:
    truth = [((1, 1), (0.2, -0.1), 30.0), ((1, 3), (0.0, 0.0), -44.0),
             ((3, 2), (-0.25, 0.25), 5.0)]
    mask = np.zeros((5 * S, 5 * S), np.uint8)
    for (r, c), (dx, dy), yaw in truth:
        _square(mask, (c + 0.5 + dx) * S - 0.5, (r + 0.5 + dy) * S - 0.5, yaw, 0.8 * S)
    poses, unsure = find_blocks(mask > 0, 5, 5)
    assert not unsure.any()
    got = {(p.row, p.col): p for p in poses}
    assert set(got) == {cell for cell, _, _ in truth}
    for cell, (dx, dy), yaw in truth:
        p = got[cell]
        assert abs(p.offset[0] - dx) < 0.03 and abs(p.offset[1] - dy) < 0.03
        assert abs((p.yaw_deg - yaw + 45) % 90 - 45) < 2.5
        assert abs(p.side - 0.8) < 0.05


def test_a_face_cut_by_the_board_edge_is_unsure() -> None:
    mask = np.zeros((2 * S, 2 * S), np.uint8)
    _square(mask, 0.15 * S, 0.5 * S, 0.0, 0.8 * S)
    poses, unsure = find_blocks(mask > 0, 2, 2)
    assert not poses and unsure[0, 0]


def test_touching_faces_are_split() -> None:
    """Two faces side by side with no gap are one mask component: two blocks, not one."""
    mask = np.zeros((2 * S, 3 * S), np.uint8)
    _square(mask, 0.9 * S, 0.5 * S, 0.0, 0.8 * S)
    _square(mask, 1.7 * S, 0.5 * S, 0.0, 0.8 * S)
    poses, _ = find_blocks(mask > 0, 2, 3)
    assert sorted((p.row, p.col) for p in poses) == [(0, 0), (0, 1)]


def _frame_counts(rec: LetterRecogniser, seed: int, yaw: float, offset: float,
                  p: Perturbation) -> tuple[int, int, int]:
    """(right, unknown, confidently wrong) cells of one rendered 8x8 board whose blocks are
    turned up to ``yaw`` and pushed up to ``offset`` cells (poses that would make blocks
    overlap are not used: the block keeps its upright centred place)."""
    rng = np.random.default_rng(seed)
    sc = generate(8, 8, 24, 12, seed)
    sim = Simulation(sc.initial, sc.cell_size, sc.arm)
    lay = sim.layout
    taken: list[np.ndarray] = []
    for b in sim.blocks:
        cell, _ = lay.nearest_cell(*(float(v) for v in sim.block_position(b.name)[:2]))
        assert cell is not None
        cx, cy = lay.cell_xy(cell)
        for _ in range(20):
            d = offset * lay.cell_size_m * rng.uniform(-1, 1, 2)
            a = float(rng.uniform(-yaw, yaw))
            fp = cv2.boxPoints(((1000 * (cx + d[0]), 1000 * (cy + d[1])),
                                (1020 * lay.block_size_m,) * 2, a))
            if all(cv2.intersectConvexConvex(fp, q)[0] <= 0 for q in taken):
                taken.append(fp)
                sim.move_block(b.name, cell, (float(d[0]), float(d[1])), a)
                break
        else:
            taken.append(cv2.boxPoints(((1000 * cx, 1000 * cy), (1020 * lay.block_size_m,) * 2,
                                        0.0)))
    frame = capture(sim, 640, 640, p, rng)
    truth = sim.world_state().grid
    obs = read_board(frame, lay, rec)
    sim.close()
    right = unknown = wrong = 0
    for orow, trow in zip(obs.cells, truth, strict=True):
        for c, t in zip(orow, trow, strict=True):
            if c.token == (t or "."):
                right += 1
            elif c.token == "?":
                unknown += 1
            else:
                wrong += 1
    return right, unknown, wrong


@pytest.mark.parametrize(("name", "yaw", "offset", "p"), [
    ("yaw45+offset0.3", 45.0, 0.3, Perturbation()),
    ("warm cast", 0.0, 0.0, Perturbation(light_tint=(1.28, 1.0, 0.72))),
    ("cool cast", 0.0, 0.0, Perturbation(light_tint=(0.72, 1.0, 1.28))),
    ("dim, cool", 20.0, 0.1, Perturbation(light_gain=0.3, ambient_gain=0.3,
                                          light_tint=(0.75, 1.0, 1.25))),
    ("blur 3 px, noise 20", 10.0, 0.1, Perturbation(blur_sigma_px=3.0, noise_sigma=20.0)),
])
def test_hard_conditions_are_never_confidently_wrong(rec: LetterRecogniser, name: str,
                                                     yaw: float, offset: float,
                                                     p: Perturbation) -> None:
    total = [0, 0, 0]
    for seed in (3, 4):
        for k, v in enumerate(_frame_counts(rec, seed, yaw, offset, p)):
            total[k] += v
    right, unknown, wrong = total
    assert wrong == 0, f"{name}: {wrong} confidently wrong cells"
    # Floors a little under what this code reads (blur turns many letters into "?").
    floor = 0.6 if "blur" in name else 0.95
    assert right >= floor * 128, f"{name}: {right}/128 right, {unknown} unknown"


def test_offset_and_yaw_are_reported(rec: LetterRecogniser) -> None:
    sc = generate(3, 3, 1, 12, 5)
    sim = Simulation(sc.initial, sc.cell_size, sc.arm)
    b = sim.blocks[0]
    sim.move_block(b.name, (1, 1), (0.01, 0.0), 25.0)  # 1 cm along +x: up in the top view
    obs = read_board(capture(sim, 480, 480), sim.layout, rec)
    sim.close()
    c = obs.cells[1][1]
    assert c.letter == b.letter and c.offset_mm is not None and c.yaw_deg is not None
    assert abs(c.offset_mm[0]) < 2.0 and abs(c.offset_mm[1] + 10.0) < 2.0
    assert abs(abs(c.yaw_deg) - 25.0) < 3.0
    assert obs.to_json()["cells"][4]["yaw_deg"] == c.yaw_deg
    assert obs.off_centre(5.0) == ((1, 1),) and obs.off_centre(15.0) == ()
    assert math.isfinite(c.confidence)


def test_empty_needs_depth_and_colour_to_agree(rec: LetterRecogniser) -> None:
    """A face that colour shows but depth does not (a wrongly fitted plane) is unknown,
    never empty."""
    board = np.empty((2 * S, 2 * S, 3), np.uint8)
    board[:] = BOARD_FILL
    board[5:45, 55:95] = 230  # a white face in cell (0, 1)
    top = np.zeros(board.shape[:2], np.bool_)
    th = rec.config.thresholds
    cells, poses = read_blocks(rec, board, top, 2, 2, BOARD_FILL,
                               colour_cover=block_coverage(board, 2, 2, th))
    assert not poses
    assert cells[0][1].occupied and cells[0][1].letter is None
    assert [cells[r][c].occupied for r, c in ((0, 0), (1, 0), (1, 1))] == [False] * 3
    cells, _ = read_blocks(rec, board, top, 2, 2, BOARD_FILL)
    assert not cells[0][1].occupied  # without the colour check depth alone says empty
