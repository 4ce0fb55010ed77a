"""``vgp export-pddl``: the PDDL problem of a scenario."""

from __future__ import annotations

import argparse
from typing import Any

from vgp.cli.common import EXIT_OK, write


def cmd_export_pddl(args: argparse.Namespace) -> int:
    from vgp.planning import load_scenario

    sc = load_scenario(args.scenario)
    write(sc.problem().to_pddl(), args.output)
    return EXIT_OK




def add_parser(sub: Any) -> None:
    e = sub.add_parser("export-pddl", help="write the PDDL problem of a scenario")
    e.add_argument("scenario")
    e.add_argument("-o", "--output", metavar="FILE")
    e.set_defaults(func=cmd_export_pddl)

