"""``vgp generate``: random mixed-pieces boards and ports."""

from __future__ import annotations

import argparse
import inspect
from typing import Any

from vgp.cli.argtypes import cell_size, seed
from vgp.cli.common import EXIT_OK, Parser, write

OUTPUT_HELP = "write the scenario to FILE (default: standard output)"
_PORT_HELP = {
    "depth": "bays",
    "width": "columns",
    "max_height": "tiers",
    "in_port": "containers stacked in the port",
    "on_ship": "containers on the ship, all to insert",
    "large": "how many of them are large",
    "returns": "port containers to return",
    "retrievals": "port containers to retrieve, in a random order",
    "cell_size": "[m] edge of a cell",
    "restricted": "restricted relocations (only above the next retrieval)",
}


def cmd_generate(args: argparse.Namespace) -> int:
    if args.kind in ("mixed_pieces", "mixed-pieces"):
        from vgp.model import mixed_pieces as mp

        mp.check_generate_args(args.rows, args.cols, args.blocks, args.labels)
        sc = mp.generate(args.rows, args.cols, args.blocks, args.labels, args.seed,
                         args.cell_size)
        write(mp.scenario_yaml(sc), args.output)
        return EXIT_OK
    write(_port_yaml(args), args.output)
    return EXIT_OK




def add_parser(sub: Any) -> None:
    g = sub.add_parser("generate", help="write a random scenario (the paper's random matrices)")
    gs = g.add_subparsers(dest="kind", required=True, parser_class=Parser)
    # The YAML's name of the domain; the hyphenated one of earlier versions is accepted.
    gm = gs.add_parser("mixed_pieces", aliases=["mixed-pieces"], help="random mixed-pieces board")
    gm.add_argument("--rows", type=int, default=4, help="board rows")
    gm.add_argument("--cols", type=int, default=4, help="board columns")
    gm.add_argument("--blocks", type=int, default=6, help="blocks on the board")
    gm.add_argument("--labels", type=int, default=3, help="distinct letters")
    gm.add_argument("--cell-size", type=cell_size, default=0.05, help="metres between cells")
    gm.add_argument("--seed", type=seed, default=0, help="seed of the random board")
    gm.add_argument("-o", "--output", metavar="FILE", help=OUTPUT_HELP)
    gp = gs.add_parser("port", help="random port scenario")
    _add_port_arguments(gp)
    for q in (gm, gp):
        q.set_defaults(func=cmd_generate)


def _add_port_arguments(parser: argparse.ArgumentParser) -> None:
    from vgp.model.port import CostModel, generate_port

    """The options of ``vgp generate port``: :func:`generate_port`'s keywords and defaults."""
    parser.add_argument("--seed", type=seed, default=0, help="seed of the random port")
    for name, param in inspect.signature(generate_port).parameters.items():
        flag, default = f"--{name.replace('_', '-')}", param.default
        if name in ("seed", "name"):
            continue
        if isinstance(default, bool):
            parser.add_argument(flag, action="store_true", help=_PORT_HELP[name])
        elif isinstance(default, CostModel):
            parser.add_argument(flag, choices=[m.value for m in CostModel], default=default.value,
                                help="what a plan's cost counts: arm travel [mm] or relocations")
        else:
            kind = cell_size if name == "cell_size" else type(default)
            parser.add_argument(flag, type=kind, default=default, help=_PORT_HELP[name])
    parser.add_argument("-o", "--output", metavar="FILE", help=OUTPUT_HELP)


def _port_yaml(args: argparse.Namespace) -> str:
    """The YAML of the scenario :func:`_add_port_arguments`' options ask for."""
    from vgp.model.port import CostModel, generate_port, port_scenario_to_yaml

    keywords = {
        name: getattr(args, name)
        for name in inspect.signature(generate_port).parameters
        if name not in ("seed", "name")
    }
    keywords["cost"] = CostModel(keywords["cost"])
    scenario = generate_port(args.seed, **keywords)
    # Only scenarios the simulated arm can serve: refused with the places it cannot reach.
    from vgp.exec.reach import check_port_reachable

    check_port_reachable(scenario)
    options = " ".join(f"{k}={v}" for k, v in keywords.items())
    return port_scenario_to_yaml(scenario, f"vgp generate port, seed {args.seed}: {options}")
