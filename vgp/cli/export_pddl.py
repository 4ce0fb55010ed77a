"""``vgp export-pddl``: the PDDL problem of a scenario."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import IO, Any

from vgp.cli.argtypes import positive_float, positive_int
from vgp.cli.common import EXIT_NO_PLAN as EXIT_NO_OUTPUT
from vgp.cli.common import EXIT_OK
from vgp.errors import InputError

EXPORT_CAP_BYTES = 10**9  # = vgp.planning.budget.EXPORT_CAP_BYTES, not imported: kept light


def cmd_export_pddl(args: argparse.Namespace) -> int:
    from vgp.planning import budget, load_scenario

    started = budget.start_clock()
    budget.check_file(args.scenario, args.time_limit)
    sc = load_scenario(args.scenario)
    budget.check_scenario(sc, args.time_limit)
    data = sc.problem()
    left = None if args.time_limit is None else args.time_limit - (time.monotonic() - started)
    budget.check_export(sc, data.pddl_bytes(), len(data.functions), left, args.max_bytes)
    deadline = None if args.time_limit is None else started + args.time_limit
    if args.output is None or args.output == "-":
        return _stream(data.pddl_lines(), sys.stdout, deadline, args.scenario)
    out = Path(args.output)
    try:
        with out.open("w", encoding="utf-8") as f:
            code = _stream(data.pddl_lines(), f, deadline, args.scenario)
    except OSError as e:
        raise InputError(f"cannot write: {e.strerror}", args.output) from None
    if code != EXIT_OK:
        out.unlink(missing_ok=True)  # no half a problem left behind
    return code


def _stream(pieces: Any, f: IO[str], deadline: float | None, path: str) -> int:
    """Write ``pieces``; exit 1 with one line on stderr where the deadline passes first."""
    written = 0
    for piece in pieces:
        if deadline is not None and time.monotonic() > deadline:
            sys.stderr.write(f"{path}: stopped at the time limit after {written:,} bytes of "
                             "PDDL (its estimate was too low for this machine)\n")
            return EXIT_NO_OUTPUT
        f.write(piece)
        written += len(piece)
    return EXIT_OK


def add_parser(sub: Any) -> None:
    e = sub.add_parser("export-pddl", help="write the PDDL problem of a scenario",
                       description="Write the PDDL problem of SCENARIO for its domain in "
                       "domains/. A board's problem holds its distance table, one value per "
                       "pair of cells (a 100x100 board: 1e8 values, 3.8 GB): a problem "
                       "above --max-bytes, or that cannot be written within --time-limit, "
                       "is refused up front (exit 2) with its size.")
    e.add_argument("scenario", metavar="SCENARIO.yaml", help="a mixed_pieces or port scenario")
    e.add_argument("-o", "--output", metavar="FILE",
                   help="write the problem to FILE (default: standard output)")
    e.add_argument("--time-limit", type=positive_float, default=None, metavar="S",
                   help="seconds for the whole command (default: none)")
    e.add_argument("--max-bytes", type=positive_int, default=EXPORT_CAP_BYTES,
                   metavar="N", help="the largest problem to write, in bytes (default 1e9)")
    e.set_defaults(func=cmd_export_pddl)
