"""Port plan steps as container moves: which container a ground port action carries, from
which cell to which (None: the ship), read from the action's arguments (domains/port.pddl).
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from vgp.model.port import Cell, Container, PortScenario, Size

_PORT_CELL_RE = re.compile(r"^b(\d+)t(\d+)c(\d+)$")


@dataclass(frozen=True)
class PortMove:
    """What one port action does physically: carry ``container`` from ``source`` to
    ``destination`` (None: the ship). ``aim-*`` actions move nothing (``moves`` is False)."""

    kind: str  # insert | relocate | return | retrieve | aim
    container: Container
    source: Cell | None
    destination: Cell | None

    @property
    def moves(self) -> bool:
        return self.kind != "aim"


def parse_port_cell(token: str) -> Cell:
    """``b1t2c3`` -> Cell(1, 2, 3); raises ValueError otherwise."""
    m = _PORT_CELL_RE.match(token.lower())
    if not m:
        raise ValueError(f"not a port cell: {token!r} (expected bBAYtTIERcCOLUMN)")
    return Cell(int(m[1]), int(m[2]), int(m[3]))


# Argument positions in domains/port.pddl: (source, destination) cell of each action family.
_ARGS: Mapping[tuple[str, Size], tuple[int | None, int | None]] = {
    ("insert", Size.SMALL): (None, 1),  # ?c ?to ?base
    ("insert", Size.LARGE): (None, 1),  # ?c ?to ?to2 ?base ?base2
    ("relocate", Size.SMALL): (1, 3),  # ?c ?from ?over ?to ?base
    ("relocate", Size.LARGE): (1, 5),  # ?c ?from ?from2 ?over ?over2 ?to ?to2 ?base ?base2
    ("return", Size.SMALL): (1, None),  # ?c ?from ?over
    ("return", Size.LARGE): (1, None),
    ("retrieve", Size.SMALL): (1, None),  # ?c ?from ?over ?s ?r ?r2
    ("retrieve", Size.LARGE): (1, None),
    ("aim", Size.SMALL): (None, None),
    ("aim", Size.LARGE): (None, None),
}
_ARITY = {
    ("insert", Size.SMALL): 3, ("insert", Size.LARGE): 5,
    ("relocate", Size.SMALL): 5, ("relocate", Size.LARGE): 9,
    ("relocate-restricted", Size.SMALL): 7, ("relocate-restricted", Size.LARGE): 12,
    ("return", Size.SMALL): 3, ("return", Size.LARGE): 5,
    ("retrieve", Size.SMALL): 6, ("retrieve", Size.LARGE): 9,
    ("aim", Size.SMALL): 4, ("aim", Size.LARGE): 6,
}  # fmt: skip


def port_move(scenario: PortScenario, name: str, args: Sequence[str]) -> PortMove:
    """The move of the ground action ``(name args...)``; ValueError when it is no port action
    of this scenario (unknown action or container, wrong size, malformed cells)."""
    parts = name.lower().split("-")
    family, size_word = parts[0], parts[1] if len(parts) > 1 else ""
    restricted = parts[2:] == ["restricted"]
    if family not in {"insert", "relocate", "return", "retrieve", "aim"} or size_word not in (
        "small", "large") or (parts[2:] and not (restricted and family == "relocate")):
        raise ValueError(f"unknown port action '{name}'")
    size = Size(size_word)
    arity = _ARITY[(family + ("-restricted" if restricted else ""), size)]
    if len(args) != arity:
        raise ValueError(f"{name} takes {arity} arguments, got {len(args)}")
    by_pddl = {c.pddl: c for c in scenario.containers}
    container = by_pddl.get(args[0].lower())
    if container is None:
        raise ValueError(f"unknown container '{args[0]}'")
    if container.size is not size:
        raise ValueError(f"{name}: container '{container.name}' is {container.size.value}")
    src_i, dst_i = _ARGS[(family, size)]
    src = parse_port_cell(args[src_i]) if src_i is not None else None
    dst = parse_port_cell(args[dst_i]) if dst_i is not None else None
    for cell in (src, dst):
        if cell is not None and not (1 <= cell.bay <= scenario.depth
                                     and 1 <= cell.tier <= scenario.max_height
                                     and 1 <= cell.column <= scenario.width - size.cells + 1):
            raise ValueError(f"{name}: {cell_token(cell)} is outside the port for a "
                             f"{size.value} container")
    return PortMove(family, container, src, dst)


def cell_token(cell: Cell) -> str:
    return f"b{cell.bay}t{cell.tier}c{cell.column}"

