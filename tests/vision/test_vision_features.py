"""Frey & Slate attributes, zoning and cell statistics on shapes whose answers are known."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray

from vgp.vision import VisionError
from vgp.vision.cells import board_planes
from vgp.vision.features import (
    FEATURE_COUNT,
    FREY_SLATE_NAMES,
    Thresholds,
    analyse_cells,
    cell_features,
    frey_slate,
    grey_and_chroma,
    split_cells,
    uci_scale,
    zoning,
)
from vgp.vision.letters import Block, render_board
from vgp.world.glyphs import Colour

IDX = {name: i for i, name in enumerate(FREY_SLATE_NAMES)}


def frey_slate_oracle(img: NDArray[np.bool_]) -> list[float]:
    """The paper's definitions, pixel by pixel: the reference for the vectorised version."""
    h, w = img.shape
    on = [(r, c) for r in range(h) for c in range(w) if img[r, c]]
    if not on:
        return [0.0] * 16
    top, bottom = min(r for r, _ in on), max(r for r, _ in on)
    left, right = min(c for _, c in on), max(c for _, c in on)
    width, height = right - left + 1, bottom - top + 1
    cx, cy = (left + right) / 2, (h - 1) - (top + bottom) / 2  # y from the bottom
    dx = [(c - cx) / width for _, c in on]
    dy = [((h - 1 - r) - cy) / height for r, _ in on]
    n = len(on)

    def mean(v: list[float]) -> float:
        return sum(v) / n

    x_edges = x_edge_y = 0.0
    for r in range(top, bottom + 1):  # left-to-right scans
        for c in range(left, right + 1):
            if img[r, c] and (c == 0 or not img[r, c - 1]):
                x_edges += 1
                x_edge_y += ((h - 1 - r) - (h - 1 - bottom)) / height
    y_edges = y_edge_x = 0.0
    for c in range(left, right + 1):  # bottom-to-top scans
        for r in range(bottom, top - 1, -1):
            if img[r, c] and (r == h - 1 or not img[r + 1, c]):
                y_edges += 1
                y_edge_x += (c - left) / width
    return [
        cx / w, cy / h, width / w, height / h, n / (h * w),
        mean(dx), mean(dy), mean([a * a for a in dx]), mean([b * b for b in dy]),
        mean([a * b for a, b in zip(dx, dy, strict=True)]),
        mean([a * a * b for a, b in zip(dx, dy, strict=True)]),
        mean([a * b * b for a, b in zip(dx, dy, strict=True)]),
        x_edges / height, x_edge_y / height, y_edges / width, y_edge_x / width,
    ]


def one(img: NDArray[np.bool_]) -> NDArray[np.float32]:
    return frey_slate(img[None])[0]


def test_filled_rectangle() -> None:
    img = np.zeros((20, 30), bool)
    img[5:15, 4:10] = True  # 10 high, 6 wide
    f = one(img)
    assert f[IDX["x-box"]] == pytest.approx(6.5 / 30)
    assert f[IDX["y-box"]] == pytest.approx((19 - 9.5) / 20)
    assert f[IDX["width"]] == pytest.approx(6 / 30)
    assert f[IDX["high"]] == pytest.approx(10 / 20)
    assert f[IDX["onpix"]] == pytest.approx(60 / 600)
    for name in ("x-bar", "y-bar", "xybar", "x2ybr", "xy2br"):
        assert f[IDX[name]] == pytest.approx(0, abs=1e-6), name
    assert f[IDX["x2bar"]] == pytest.approx((6**2 - 1) / (12 * 6**2))
    assert f[IDX["x-ege"]] == pytest.approx(1)  # one edge per row
    assert f[IDX["y-ege"]] == pytest.approx(1)
    assert f[IDX["xegvy"]] == pytest.approx(np.mean(np.arange(10) / 10))


def test_shapes_have_the_papers_signs() -> None:
    ell = np.zeros((20, 20), bool)
    ell[2:18, 3:6] = True
    ell[15:18, 3:16] = True  # an L: left- and bottom-heavy
    f = one(ell)
    assert f[IDX["x-bar"]] < 0 and f[IDX["y-bar"]] < 0
    rising = np.eye(20, dtype=bool)[::-1]  # bottom-left to top-right
    assert one(rising)[IDX["xybar"]] > 0
    assert one(np.eye(20, dtype=bool))[IDX["xybar"]] < 0
    bars = np.zeros((20, 20), bool)
    bars[2:18, 3:6] = bars[2:18, 10:13] = bars[2:18, 15:18] = True  # like the strokes of W/M
    assert one(bars)[IDX["x-ege"]] == pytest.approx(3)
    assert one(bars)[IDX["y-ege"]] == pytest.approx(9 / 15)  # 9 on columns of 15


def test_matches_the_pixel_by_pixel_oracle() -> None:
    rng = np.random.default_rng(7)
    imgs = rng.random((30, 17, 23)) < rng.uniform(0.05, 0.6, (30, 1, 1))
    imgs[3] = False  # an empty one among them
    imgs[4, :, :] = False
    imgs[4, 16, 0] = True  # a single pixel in the corner
    got = frey_slate(imgs)
    want = np.array([frey_slate_oracle(i) for i in imgs])
    np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-6)


def test_empty_glyph_is_all_zero_and_finite() -> None:
    f = frey_slate(np.zeros((2, 10, 10), bool))
    assert np.all(f == 0)
    z = zoning(np.zeros((2, 10, 10), bool))
    assert np.all(z == 0)


def test_uci_scale_is_integers_0_to_15() -> None:
    rng = np.random.default_rng(1)
    q = uci_scale(frey_slate(rng.random((10, 50, 50)) < 0.2))
    assert q.dtype == np.int64 and q.min() >= 0 and q.max() <= 15


def test_zoning_ignores_position_and_size() -> None:
    small = np.zeros((1, 50, 50), bool)
    small[0, 10:18, 10:14] = True
    small[0, 14:18, 10:18] = True
    moved = np.roll(small, (12, 20), axis=(1, 2))
    big = np.zeros((1, 50, 50), bool)
    big[0, 10:26, 10:18] = True
    big[0, 18:26, 10:26] = True
    z = zoning(small)
    assert z.sum() == pytest.approx(1)
    np.testing.assert_allclose(zoning(moved), z, atol=1e-6)
    np.testing.assert_allclose(zoning(big), z, atol=1e-6)


def cells_of(blocks: list[Block | None]) -> tuple[NDArray[np.uint8], NDArray[np.uint8]]:
    img = render_board([blocks])
    return board_planes(img, 1, len(blocks))


def test_statistics_of_clean_cells() -> None:
    grey, chroma = cells_of([Block("A", Colour.BLACK), None, Block("A", Colour.WHITE)])
    st = analyse_cells(grey, chroma, Thresholds())
    assert st.coverage[0] > 0.95 and st.coverage[1] == 0 and st.coverage[2] > 0.95
    assert list(st.is_black[[0, 2]]) == [True, False]
    assert np.abs(st.centroid[[0, 2]]).max() < 0.02
    # The glyph does not depend on the polarity: same letter, same features.
    assert (st.glyph[0] ^ st.glyph[2]).sum() < 0.1 * st.glyph[0].sum()
    assert not st.glyph[1].any()
    f = cell_features(st)
    assert f.x.shape == (3, FEATURE_COUNT) and np.isfinite(f.x).all()


def test_offset_block_moves_the_centroid() -> None:
    grey, chroma = cells_of([Block("K", Colour.BLACK, dx=0.5), None])
    st = analyse_cells(grey, chroma, Thresholds())
    assert st.centroid[0, 0] > 0.15 and st.centroid[1, 0] < -0.15
    assert 0.2 < st.coverage[0] < 0.8


def test_bad_shapes_are_vision_errors() -> None:
    with pytest.raises(VisionError):
        grey_and_chroma(np.zeros((10, 10), np.uint8))
    with pytest.raises(VisionError):
        split_cells(np.zeros((99, 100), np.uint8), 2, 2)
    with pytest.raises(VisionError):
        analyse_cells(np.zeros((2, 50, 40), np.uint8), np.zeros((2, 50, 40), np.uint8),
                      Thresholds())
