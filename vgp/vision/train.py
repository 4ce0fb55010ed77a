"""``vgp vision train``: fit the letter network on synthetic boards drawn from a seed.

Training cells come from whole rendered boards (``letters.random_board`` → ``render_board``
→ the same cutting and features as at run time), so neighbours, grid lines, shadows and
rectification error are in the data. The held-out report uses boards from an independent
stream of the same seed and goes through the full decision (occupancy, colour check,
geometry, rejection), not only the network.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from vgp.vision import VisionError
from vgp.vision._blas import single_thread_blas
from vgp.vision.cells import DEFAULT_MODEL, UNKNOWN, BatchReading, LetterRecogniser, board_planes
from vgp.vision.features import (
    FEATURE_VERSION,
    CellFeatures,
    Thresholds,
    analyse_cells,
    cell_features,
)
from vgp.vision.letters import (
    LETTER_COLOURS,
    LETTERS,
    UNKNOWN_SYMBOLS,
    Augment,
    BoardMix,
    CellTruth,
    random_board,
    render_board,
)
from vgp.vision.mlp import FitConfig, fit, init_mlp, save_mlp

CLASSES: tuple[str, ...] = (*LETTERS, UNKNOWN)
#: Cells a board holds for training: mostly letters, so few boards give many letters.
TRAIN_MIX = BoardMix(letter=0.72, unknown=0.08, halfway=0.08)
_STREAM_TRAIN, _STREAM_TEST, _STREAM_FIT = 1, 2, 3


@dataclass(frozen=True)
class SyntheticCells:
    """Analysed cells of synthetic boards with what each really holds."""

    cells: CellFeatures
    truth: list[CellTruth]

    def labels(self) -> NDArray[np.int64]:
        """Network class per cell: its letter, or ``UNKNOWN`` (foreign symbol, half-way)."""
        return np.array([
            CLASSES.index(t.symbol) if t.kind == "block" and t.symbol in LETTERS
            else CLASSES.index(UNKNOWN) for t in self.truth])


def synthetic_cells(seed: int, stream: int, n_boards: int, mix: BoardMix | None = None,
                    augment: Augment | None = None,
                    symbols: Sequence[str] = UNKNOWN_SYMBOLS,
                    thresholds: Thresholds | None = None) -> SyntheticCells:
    """Cells of ``n_boards`` random 8x8 boards; board ``i`` depends only on (seed, stream, i)."""
    th = thresholds or Thresholds()
    parts: list[CellFeatures] = []
    truth: list[CellTruth] = []
    for i in range(n_boards):
        rng = np.random.default_rng([seed, stream, i])
        rows = cols = 8
        grid, cell_truth = random_board(rng, rows, cols, mix, augment, symbols)
        img = render_board(grid, rng, cell_px=int(rng.integers(40, 65)), augment=augment)
        parts.append(cell_features(analyse_cells(*board_planes(img, rows, cols), th)))
        truth.extend(t for row in cell_truth for t in row)
    return SyntheticCells(CellFeatures.concat(parts), truth)


def _balanced(data: SyntheticCells, n_per_class: int, rng: np.random.Generator
              ) -> tuple[CellFeatures, NDArray[np.int64]]:
    """At most ``n_per_class`` cells per letter, twice that of unknowns; no empty cells."""
    y = data.labels()
    keep = np.array([t.kind != "empty" for t in data.truth])
    idx: list[NDArray[np.int64]] = []
    for k, name in enumerate(CLASSES):
        cand = np.flatnonzero(keep & (y == k))
        cap = 2 * n_per_class if name == UNKNOWN else n_per_class
        idx.append(rng.permutation(cand)[:cap])
    sel = np.sort(np.concatenate(idx))
    return data.cells.take(sel), y[sel]


@dataclass(frozen=True)
class Evaluation:
    """Full-pipeline scores on held-out synthetic cells (fractions 0..1)."""

    n_cells: int
    state_accuracy: float  # empty / black / white right, cells not half-way
    letter_accuracy: float  # accepted and right, letters on their paper colour
    wrong_letter_rate: float  # accepted but wrong, same cells
    per_letter: dict[str, float]
    unknown_rejection: float  # foreign symbols not accepted as a letter
    halfway_rejection: float  # cells of half-way blocks not accepted as a letter
    halfway_flagged: float  # cells holding most of a half-way block read with low confidence
    wrong_colour_rejection: float  # letters on the other colour not accepted
    network_accuracy: float  # raw argmax of the network on non-empty cells
    #: [truth, read] over letters on their paper colour, foreign symbols and half-way cells;
    #: read is the accepted letter or UNKNOWN (rejected)
    confusion: NDArray[np.int64] = field(repr=False, compare=False)


def evaluate(rec: LetterRecogniser, data: SyntheticCells) -> Evaluation:
    """Score the recogniser's decisions against the truth of synthetic cells."""
    r: BatchReading = rec.decide(data.cells)
    truth = data.truth
    kinds = np.array([t.kind for t in truth])
    block = kinds == "block"
    halfway = kinds == "ambiguous"
    black_true = np.array([t.colour is not None and t.colour.value == "black" for t in truth])
    state_ok = np.where(block, r.occupied & (r.black == black_true), ~r.occupied)
    letters = np.array([t.symbol if t.symbol is not None else "" for t in truth])
    is_letter = block & np.isin(letters, LETTERS)
    proper = is_letter & np.array([
        t.symbol in LETTER_COLOURS and LETTER_COLOURS[t.symbol] == t.colour for t in truth])
    read = np.array([rec.letters[k] for k in r.candidate])
    right = r.accepted & (read == letters)
    major = halfway & (np.array([t.offset for t in truth]) <= 0.5)
    per_letter = {ch: _frac(right[proper & (letters == ch)]) for ch in LETTERS}
    y = data.labels()
    net_ok = np.array([rec.net.classes[k] for k in r.proba.argmax(axis=1)]) == \
        np.array([CLASSES[k] for k in y])
    conf = np.zeros((len(CLASSES), len(CLASSES)), np.int64)
    counted = proper | (block & ~np.isin(letters, LETTERS)) | halfway
    for ti, ri, acc, keep in zip(y, read, r.accepted, counted, strict=True):
        if keep:
            conf[ti, CLASSES.index(str(ri)) if acc else CLASSES.index(UNKNOWN)] += 1
    return Evaluation(
        n_cells=len(truth),
        state_accuracy=_frac(state_ok[~halfway]),
        letter_accuracy=_frac(right[proper]),
        wrong_letter_rate=_frac((r.accepted & (read != letters))[proper]),
        per_letter=per_letter,
        unknown_rejection=_frac(~r.accepted[block & ~np.isin(letters, LETTERS)]),
        halfway_rejection=_frac(~r.accepted[halfway]),
        halfway_flagged=_frac(r.confidence[major] < rec.config.accept),
        wrong_colour_rejection=_frac(~r.accepted[is_letter & ~proper]),
        network_accuracy=_frac(net_ok[block | halfway]),
        confusion=conf,
    )


def _frac(mask: NDArray[np.bool_]) -> float:
    return float(mask.mean()) if mask.size else float("nan")


@dataclass(frozen=True)
class TrainReport:
    """What ``train`` did and how well the result reads held-out synthetic boards."""

    seed: int
    n_per_class: int
    n_train: int
    hidden: int
    epochs: int
    final_loss: float
    train_accuracy: float  # network argmax on the training cells
    test: Evaluation
    seconds: float
    out: Path
    model_bytes: int

    def summary(self) -> str:
        t = self.test
        lines = [
            f"trained on {self.n_train} cells (seed {self.seed}, {self.n_per_class} per letter, "
            f"{self.hidden} hidden, {self.epochs} epochs) in {self.seconds:.1f} s; "
            f"loss {self.final_loss:.4f}, train accuracy {self.train_accuracy:.4f}",
            f"held-out {t.n_cells} cells: state {t.state_accuracy:.4f}, letters "
            f"{t.letter_accuracy:.4f} (wrong {t.wrong_letter_rate:.4f}), network "
            f"{t.network_accuracy:.4f}",
            f"  rejected: unknown symbols {t.unknown_rejection:.4f}, half-way blocks "
            f"{t.halfway_rejection:.4f} (flagged {t.halfway_flagged:.4f}), wrong colour "
            f"{t.wrong_colour_rejection:.4f}",
            "  per letter: " + " ".join(f"{k}={v:.3f}" for k, v in t.per_letter.items()),
            f"model {self.out} ({self.model_bytes} bytes)",
        ]
        return "\n".join(lines)


def _boards_for(n_per_class: int, mix: BoardMix) -> int:
    """8x8 boards needed for ``n_per_class`` cells of each letter, with 10 % to spare."""
    per_letter = 64 * mix.letter / len(LETTERS)
    return int(np.ceil(1.1 * n_per_class / per_letter))


def train(seed: int = 0, n_per_class: int = 1200, out: Path = DEFAULT_MODEL, hidden: int = 64,
          fit_config: FitConfig | None = None, test_boards: int = 60,
          symbols: Sequence[str] = UNKNOWN_SYMBOLS,
          on_epoch: Callable[[int, float], None] | None = None) -> TrainReport:
    """Generate, train, save to ``out`` and evaluate on boards from an independent stream
    (``on_epoch``: progress, see :func:`vgp.vision.mlp.fit`)."""
    if n_per_class < 1:
        raise VisionError(f"n_per_class must be positive, got {n_per_class}")
    t0 = time.perf_counter()
    cfg = fit_config or FitConfig()
    data = synthetic_cells(seed, _STREAM_TRAIN, _boards_for(n_per_class, TRAIN_MIX), TRAIN_MIX,
                           symbols=symbols)
    rng = np.random.default_rng([seed, _STREAM_FIT])
    x, y = _balanced(data, n_per_class, rng)
    net = init_mlp(x.x, CLASSES, hidden, rng)
    with single_thread_blas():
        losses = fit(net, x.x, y, rng, cfg, on_epoch)
    net.meta.update({"feature_version": FEATURE_VERSION, "seed": seed,
                     "n_per_class": n_per_class, "hidden": hidden, "epochs": cfg.epochs})
    train_acc = float((net.predict(x.x)[0] == y).mean())
    save_mlp(net, out)
    rec = LetterRecogniser(net)
    test = evaluate(rec, synthetic_cells(seed, _STREAM_TEST, test_boards, symbols=symbols))
    return TrainReport(
        seed=seed, n_per_class=n_per_class, n_train=len(y), hidden=hidden, epochs=cfg.epochs,
        final_loss=losses[-1], train_accuracy=train_acc, test=test,
        seconds=time.perf_counter() - t0, out=out, model_bytes=out.stat().st_size,
    )
