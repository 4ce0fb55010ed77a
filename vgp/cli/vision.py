"""``vgp vision train``: the letter network, trained from a seed on synthetic cells."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from vgp.cli.argtypes import seed
from vgp.cli.progress import add_quiet

# Where the shipped model lives (the same path as vgp.vision.cells.DEFAULT_MODEL, which this
# light module may not import).
SHIPPED_MODEL = Path(__file__).resolve().parent.parent / "data" / "letters_mlp.npz"


def add_train_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``vgp vision train`` (also ``python -m vgp.vision.train``)."""
    parser.add_argument("--seed", type=seed, default=0, help="seed of the synthetic data")
    parser.add_argument("-o", "--out", type=Path, default=None,
                        help="model file to write (default: letters_mlp.npz in the user's data "
                        "directory: $VGP_DATA_DIR, else $XDG_DATA_HOME/vgp, else "
                        "~/.local/share/vgp)")
    parser.add_argument("--force", action="store_true",
                        help=f"allow --out to replace the shipped model ({SHIPPED_MODEL})")
    parser.add_argument("--per-class", type=int, default=1200,
                        help="training cells per letter (default: 1200)")
    parser.add_argument("--test-boards", type=int, default=60,
                        help="held-out 8x8 boards for the report (default: 60)")
    add_quiet(parser)


def run_train(args: argparse.Namespace) -> int:
    """Body of ``vgp vision train``: train from the seed, print the held-out report."""
    from vgp.errors import InputError
    from vgp.replan.planbase import PlanBase
    from vgp.vision.train import train

    out: Path = args.out or PlanBase.default_path().parent / SHIPPED_MODEL.name
    if out.resolve() == SHIPPED_MODEL and not args.force:
        raise InputError("this is the model vgp ships: give --force to replace it", out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(f"cannot create the model's folder: {e.strerror}", out) from None
    from vgp.cli.progress import Bar
    from vgp.vision.mlp import FitConfig

    with Bar(args, FitConfig().epochs, "training epochs") as bar:
        report = train(seed=args.seed, n_per_class=args.per_class, out=out,
                       test_boards=args.test_boards,
                       on_epoch=lambda n, loss: bar.advance(f"epoch {n}, loss {loss:.3f}"))
    print(report.summary())
    print(f"model: {out}")
    return 0


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """``vgp vision train``: the letter network, trained from a seed on synthetic cells."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "vision", help="the letter recogniser: vgp vision train",
        description="Vision model tools.")
    sub = p.add_subparsers(dest="vision_command", required=True, parser_class=type(p))
    t = sub.add_parser("train", help="train the letter network from a seed (no downloads)",
                       description="Generate synthetic lettered cells from --seed, train the "
                       "one-hidden-layer network by backpropagation and write the model.")
    add_train_arguments(t)
    t.set_defaults(func=run_train)
    return p
