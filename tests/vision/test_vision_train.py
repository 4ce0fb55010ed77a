"""Training from a seed: deterministic, reported, and the shipped model fits the code."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vgp.cli import main
from vgp.vision import VisionError
from vgp.vision.cells import DEFAULT_MODEL, LetterRecogniser
from vgp.vision.features import FEATURE_COUNT, FEATURE_VERSION
from vgp.vision.letters import Block, Colour, random_board, render_board
from vgp.vision.mlp import FitConfig, load_mlp
from vgp.vision.train import CLASSES, synthetic_cells, train

QUICK = FitConfig(epochs=8)


def test_same_seed_same_model(tmp_path: Path) -> None:
    a = train(seed=3, n_per_class=25, out=tmp_path / "a.npz", fit_config=QUICK, test_boards=2)
    b = train(seed=3, n_per_class=25, out=tmp_path / "b.npz", fit_config=QUICK, test_boards=2)
    c = train(seed=4, n_per_class=25, out=tmp_path / "c.npz", fit_config=QUICK, test_boards=2)
    na, nb, nc = (load_mlp(r.out) for r in (a, b, c))
    np.testing.assert_array_equal(na.w1, nb.w1)
    np.testing.assert_array_equal(na.w2, nb.w2)
    assert not np.array_equal(na.w1, nc.w1)
    assert a.test == b.test and np.array_equal(a.test.confusion, b.test.confusion)
    assert a.n_train == 12 * 25 + 2 * 25 and na.classes == CLASSES
    assert "held-out" in a.summary()


def test_synthetic_boards_depend_only_on_seed() -> None:
    one = synthetic_cells(5, 1, 2)
    two = synthetic_cells(5, 1, 2)
    np.testing.assert_array_equal(one.cells.x, two.cells.x)
    assert one.truth == two.truth
    rng_a, rng_b = np.random.default_rng(8), np.random.default_rng(8)
    grid, _ = random_board(rng_a, 4, 4)
    again, _ = random_board(rng_b, 4, 4)
    assert grid == again
    np.testing.assert_array_equal(render_board(grid, rng_a), render_board(again, rng_b))


def test_cli_entry_point(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "m.npz"
    assert main(["vision", "train", "--seed", "1", "-o", str(out), "--per-class", "15",
                 "--test-boards", "1"]) == 0
    assert out.is_file() and "trained on" in capsys.readouterr().out
    rec = LetterRecogniser.load(out)  # loads and reads, however badly so little data reads
    rec.read_board(render_board([[Block("A", Colour.BLACK)]]), 1, 1)
    with pytest.raises(VisionError):
        train(n_per_class=0, out=tmp_path / "x.npz")


def test_shipped_model_is_small_and_current() -> None:
    assert DEFAULT_MODEL.is_file(), "run `vgp vision train` to create the shipped model"
    assert DEFAULT_MODEL.stat().st_size < 1_000_000
    net = load_mlp(DEFAULT_MODEL)
    assert net.meta["feature_version"] == FEATURE_VERSION and net.n_inputs == FEATURE_COUNT
    assert net.classes == CLASSES
