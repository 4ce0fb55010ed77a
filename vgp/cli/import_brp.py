"""``vgp import-brp``: a Caserta block relocation instance as a port scenario."""

from __future__ import annotations

import argparse
from typing import Any

from vgp.cli.argtypes import positive_int
from vgp.cli.common import EXIT_OK, write


def cmd_import_brp(args: argparse.Namespace) -> int:
    from vgp.model.brp import port_scenario_to_yaml, read_caserta

    sc = read_caserta(args.file, max_height=args.max_height)
    write(port_scenario_to_yaml(sc), args.output)
    return EXIT_OK




def add_parser(sub: Any) -> None:
    b = sub.add_parser("import-brp", help="a Caserta block relocation instance as a port scenario")
    b.add_argument("file", metavar="FILE.dat",
                   help="the instance in Caserta's format (stacks, then each stack's blocks)")
    b.add_argument("--max-height", type=positive_int, default=None,
                   help="tiers of the port (default: the instance's tallest stack + 2)")
    b.add_argument("-o", "--output", metavar="OUT.yaml",
                   help="write the scenario to OUT.yaml (default: standard output)")
    b.set_defaults(func=cmd_import_brp)
