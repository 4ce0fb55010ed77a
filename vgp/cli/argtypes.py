"""Argument types of the command line: bad values end in argparse's one-line error (exit 2)."""

from __future__ import annotations

import argparse
import math


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"a finite number, not {text!r}")
    return value


def positive_float(text: str) -> float:
    value = _number(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive, not {text}")
    return value


def cell_size(text: str) -> float:
    """A scenario's cell edge [m]: what its loader accepts, so a generated file reads back."""
    from vgp.model.yamlio import MAX_CELL_SIZE

    value = positive_float(text)
    if value > MAX_CELL_SIZE:
        raise argparse.ArgumentTypeError(f"at most {MAX_CELL_SIZE:g} m, not {text}")
    return value


def non_negative_float(text: str) -> float:
    value = _number(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"at least 0, not {text}")
    return value


def probability(text: str) -> float:
    value = _number(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"a probability per step in [0, 1], not {value}")
    return value


def positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"a whole number >= 1, not {text!r}")
    return n


def seed(text: str) -> int:
    """A random seed: a whole number >= 0 (numpy's generators refuse negative ones)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a whole number, not {text!r}") from None
    if n < 0:
        raise argparse.ArgumentTypeError(f"a whole number >= 0, not {text}")
    return n


def add_time_limits(p: argparse.ArgumentParser, plan_default: float, plan_help: str) -> None:
    """``--time-limit`` for the whole command and ``--plan-time-limit`` per planner call, of
    the commands that plan and then act (run, experiment, execute)."""
    p.add_argument("--time-limit", type=positive_float, default=None, metavar="S",
                   help="seconds for the whole command, loading included, after start-up: "
                   "at the limit it stops, reports what it did and exits 1 (default: none)")
    p.add_argument("--plan-time-limit", type=positive_float, default=plan_default,
                   metavar="S", help=f"{plan_help} (default {plan_default:g})")
