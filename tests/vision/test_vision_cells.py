"""The shipped recogniser on freshly generated synthetic cells and boards."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from vgp.vision import VisionError
from vgp.vision.cells import (
    CellReading,
    LetterRecogniser,
    RecogniserConfig,
    board_planes,
    rectify_board,
)
from vgp.vision.letters import (
    BLACK_LETTERS,
    LETTER_COLOURS,
    LETTERS,
    UNKNOWN_SYMBOLS,
    WHITE_LETTERS,
    Augment,
    Block,
    blocks_from_rows,
    glyph_atlas,
    random_board,
    render_board,
)
from vgp.world.glyphs import GLYPH_ATLAS, GLYPH_PX, Colour, face_texture, glyph_mask

OTHER = {Colour.BLACK: Colour.WHITE, Colour.WHITE: Colour.BLACK}


@pytest.fixture(scope="module")
def rec() -> LetterRecogniser:
    return LetterRecogniser.load()


@pytest.fixture(scope="module")
def port_rec() -> LetterRecogniser:
    return LetterRecogniser.load(config=RecogniserConfig(letter_colours=None))


def centre(rec: LetterRecogniser, block: Block, seed: int | None = None) -> CellReading:
    """Reading of the middle cell of a 3x3 board whose only block is ``block``."""
    grid: list[list[Block | None]] = [[None] * 3 for _ in range(3)]
    grid[1][1] = block
    rng = None if seed is None else np.random.default_rng(seed)
    return rec.read_board(render_board(grid, rng), 3, 3)[1][1]


def jittered(rng: np.random.Generator, symbol: str, colour: Colour) -> Block:
    aug = Augment()
    return Block(symbol, colour, float(rng.uniform(-aug.offset, aug.offset)),
                 float(rng.uniform(-aug.offset, aug.offset)),
                 float(rng.uniform(-aug.angle_deg, aug.angle_deg)))


@pytest.mark.parametrize("letter", LETTERS)
def test_each_clean_letter_is_read(rec: LetterRecogniser, letter: str) -> None:
    r = centre(rec, Block(letter, LETTER_COLOURS[letter]))
    assert r.occupied and r.colour is LETTER_COLOURS[letter]
    assert r.letter == letter and r.confidence > 0.9


def test_letters_under_augmentation(rec: LetterRecogniser) -> None:
    rng = np.random.default_rng(11)
    right = total = 0
    for letter in LETTERS:
        for k in range(8):
            r = centre(rec, jittered(rng, letter, LETTER_COLOURS[letter]), seed=1000 + k)
            right += r.letter == letter
            assert r.letter in (letter, None), f"confident wrong letter {r}"
            total += 1
    assert right / total >= 0.98


@pytest.mark.parametrize("letter", ["A", "K", "X", "W"])
def test_both_colours(rec: LetterRecogniser, port_rec: LetterRecogniser, letter: str) -> None:
    wrong = Block(letter, OTHER[LETTER_COLOURS[letter]])
    r = centre(rec, wrong)  # mixed pieces: this letter never is on that colour
    assert r.occupied and r.colour is wrong.colour
    assert r.letter is None and r.candidate == letter and r.confidence < 0.5
    r = centre(port_rec, wrong)  # port domain: any letter on any block
    assert r.letter == letter and r.confidence > 0.8


def test_empty_cells(rec: LetterRecogniser) -> None:
    for seed in range(3):
        r = centre(rec, Block("A", Colour.BLACK), seed)
        board = rec.read_board(render_board([[None] * 3] * 3, np.random.default_rng(seed)), 3, 3)
        for cell in (c for row in board for c in row):
            assert not cell.occupied and cell.letter is None and cell.colour is None
            assert cell.state_confidence > 0.99
        assert r.occupied


def test_unknown_symbols_are_rejected(rec: LetterRecogniser) -> None:
    rng = np.random.default_rng(5)
    rejected = total = 0
    for sym in UNKNOWN_SYMBOLS:
        for colour in Colour:
            clean = centre(rec, Block(sym, colour))
            assert clean.occupied and clean.letter is None, f"{sym} read as {clean}"
            assert clean.confidence < 0.8
            r = centre(rec, jittered(rng, sym, colour), seed=int(rng.integers(1 << 30)))
            rejected += r.letter is None
            total += 1
    assert rejected / total >= 0.97


@pytest.mark.parametrize("shift", [0.35, 0.5, 0.65])
@pytest.mark.parametrize("letter", ["A", "S", "Y", "W"])
def test_block_half_way_is_not_confident(rec: LetterRecogniser, letter: str,
                                         shift: float) -> None:
    """No letter in either cell; the cell(s) holding most of the block are unsure."""
    colour = LETTER_COLOURS[letter]
    major = [0, 1] if shift == 0.5 else [0] if shift < 0.5 else [1]
    for grid, cells in (([[Block(letter, colour, dx=shift), None]], [(0, 0), (0, 1)]),
                        ([[Block(letter, colour, dy=shift)], [None]], [(0, 0), (1, 0)])):
        rows, cols = len(grid), len(grid[0])
        board = rec.read_board(render_board(grid, np.random.default_rng(3)), rows, cols)
        readings = [board[i][j] for i, j in cells]
        assert all(r.letter is None for r in readings), readings
        assert all(readings[k].confidence < 0.8 for k in major), readings


def test_random_boards_cell_by_cell(rec: LetterRecogniser) -> None:
    state_errors = letter_errors = letters = 0
    for seed in range(3):
        rng = np.random.default_rng([77, seed])
        grid, truth = random_board(rng, 8, 8)
        board = rec.read_board(render_board(grid, rng, cell_px=56), 8, 8)
        for row_t, row_r in zip(truth, board, strict=True):
            for t, r in zip(row_t, row_r, strict=True):
                if t.kind == "ambiguous":
                    assert r.letter is None
                    continue
                state_errors += r.occupied != (t.kind == "block") or (
                    r.occupied and r.colour is not t.colour)
                if t.kind == "block" and LETTER_COLOURS.get(t.symbol or "") is t.colour:
                    letters += 1
                    letter_errors += r.letter != t.symbol
                elif t.kind == "block":  # foreign symbol or wrong colour
                    assert r.letter is None
    assert state_errors == 0
    assert letters > 60 and letter_errors <= 1


def test_paper_board_and_other_resolutions(rec: LetterRecogniser) -> None:
    rows = ["AVSKPF", "XYZTUW", "......", "FPKSVA"]
    want = [[None if ch == "." else ch for ch in row] for row in rows]
    for cell_px in (36, 50, 80):
        board = rec.read_board(render_board(blocks_from_rows(rows), cell_px=cell_px), 4, 6)
        assert [[c.letter for c in row] for row in board] == want
        assert board[1][0].colour is Colour.WHITE and board[0][0].colour is Colour.BLACK


def test_rectify_then_read(rec: LetterRecogniser) -> None:
    top = render_board(blocks_from_rows(["AX.", ".VY"]), cell_px=60)  # 120 x 180
    src = np.array([[0, 0], [180, 0], [180, 120], [0, 120]], np.float32)
    corners = np.array([[40, 30], [260, 50], [250, 200], [30, 180]], np.float32)
    m = cv2.getPerspectiveTransform(src, corners)
    camera = cv2.warpPerspective(top, m, (300, 240), borderValue=(90, 120, 60))
    board = rec.read_board(rectify_board(camera, corners, 2, 3), 2, 3)
    assert [[c.letter for c in row] for row in board] == [["A", "X", None], [None, "V", "Y"]]


# The time per 64-cell frame (issue target: under 15 ms) is measured by
# bench/vision_letters.py ("ms per 64-cell frame"), not here: a test does not time the machine.


def test_glyph_atlas_is_the_clean_glyphs() -> None:
    """The scene paints the faces from the world's glyph atlas: it holds vision's clean
    drawing of the twelve letters, exactly (after a change of the glyphs, rewrite it with
    ``numpy.savez_compressed(GLYPH_ATLAS, **glyph_atlas())``)."""
    with np.load(GLYPH_ATLAS) as z:
        assert sorted(z.files) == sorted(LETTERS)
    for letter, mask in glyph_atlas().items():
        assert np.array_equal(glyph_mask(letter), mask), letter
    for letter in BLACK_LETTERS[:1] + WHITE_LETTERS[:1]:
        tex = face_texture(letter, LETTER_COLOURS[letter])
        assert tex.shape == (GLYPH_PX, GLYPH_PX, 3) and tex.dtype == np.uint8
    black = face_texture("A", Colour.BLACK)
    assert np.median(black) < 60 and black.max() > 200


def test_bad_input_is_a_vision_error(rec: LetterRecogniser) -> None:
    with pytest.raises(VisionError):
        rec.read_board(np.zeros((100, 100), np.uint8), 2, 2)
    with pytest.raises(VisionError):
        board_planes(np.zeros((100, 100, 3), np.uint8), 0, 2)
    with pytest.raises(VisionError):
        render_board([[Block("not-a-symbol", Colour.BLACK)]])
    with pytest.raises(VisionError):
        blocks_from_rows(["A?"])
