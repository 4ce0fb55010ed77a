"""Block relocation problem (BRP) instances of Caserta, Schwarze & Voss as port scenarios.

A Caserta file (``benchmarks/caserta/README.md``) has a first line ``S N`` (stacks,
containers), then one line per stack, ``k c1 .. ck``: its height and its containers' retrieval
priorities from bottom to top. The standard reading, kept here: one bay of S columns, small
containers only, retrieval in priority order 1..N, restricted relocations, cost = number of
relocations, maximum height T + 2 for T tiers.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

from vgp.errors import InputError
from vgp.files import read_text
from vgp.model.port import (
    Cell,
    Container,
    CostModel,
    PortScenario,
    PortState,
    Size,
    port_scenario_to_yaml,
)

__all__ = ["brp_scenario", "parse_caserta", "port_scenario_to_yaml", "read_caserta"]

_DIGITS = re.compile(r"[0-9]+")
BRP_CELL_SIZE = 0.05  # [m] a cell when a BRP instance is played by the arm


def parse_caserta(text: str, path: str | Path = "<text>") -> list[list[int]]:
    """The stacks of a Caserta instance, bottom to top, as priorities; checked as it is read."""
    rows: list[tuple[int, list[tuple[int, int]]]] = []  # (line, [(value, column)])
    for number, raw in enumerate(text.splitlines(), start=1):
        tokens: list[tuple[int, int]] = []
        for m in re.finditer(r"\S+", raw):
            if not _DIGITS.fullmatch(m[0]):  # str.isdigit takes '²', which int() refuses
                raise InputError(
                    f"expected a whole number, not '{m[0]}'", path, number, m.start() + 1
                )
            tokens.append((int(m[0]), m.start() + 1))
        if tokens:
            rows.append((number, tokens))
    if not rows:
        raise InputError("empty file: expected 'S N' (stacks, containers)", path, 1, 1)
    line, head = rows[0]
    if len(head) != 2:
        raise InputError("the first line must be 'S N' (stacks, containers)", path, line, 1)
    (n_stacks, _), (n_containers, n_col) = head
    if len(rows) - 1 != n_stacks:
        at = rows[n_stacks + 1] if len(rows) - 1 > n_stacks else rows[-1]
        raise InputError(
            f"{n_stacks} stacks announced, {len(rows) - 1} stack lines found", path, at[0], 1
        )
    stacks: list[list[int]] = []
    seen: dict[int, int] = {}
    for line, tokens in rows[1:]:
        (height, h_col), *cells = tokens
        if len(cells) != height:
            raise InputError(
                f"stack height {height}, but {len(cells)} containers follow", path, line, h_col
            )
        for value, col in cells:
            if not 1 <= value <= n_containers:
                raise InputError(f"priority {value} outside 1..{n_containers}", path, line, col)
            if value in seen:
                raise InputError(
                    f"priority {value} appears twice (first on line {seen[value]})", path, line, col
                )
            seen[value] = line
        stacks.append([value for value, _ in cells])
    if len(seen) != n_containers:
        raise InputError(
            f"{n_containers} containers announced, {len(seen)} found", path, rows[0][0], n_col
        )
    return stacks


def brp_scenario(
    stacks: Sequence[Sequence[int]], name: str, max_height: int | None = None
) -> PortScenario:
    """The restricted BRP of ``stacks`` (priorities, bottom to top) as a one-bay port.

    Container of priority k is named ``c<k>``; ``max_height`` defaults to T + 2, T being the
    tallest initial stack (the class's tier count in the CVS set).
    """
    tiers = max((len(s) for s in stacks), default=0)
    height = tiers + 2 if max_height is None else max_height
    if height < tiers:
        raise InputError(f"max_height {height} is below the tallest stack ({tiers} tiers)")
    positions = {
        f"c{p}": Cell(1, t, w)
        for w, stack in enumerate(stacks, start=1)
        for t, p in enumerate(stack, start=1)
    }
    order = sorted(positions, key=lambda n: int(n[1:]))
    return PortScenario(
        name=name,
        depth=1,
        width=len(stacks),
        max_height=height,
        cell_size=BRP_CELL_SIZE,
        cost=CostModel.RELOCATIONS,
        containers=tuple(Container(n, Size.SMALL) for n in order),
        initial=PortState.make(positions, ()),
        retrievals=tuple(order),
        restricted=True,
    )


def read_caserta(path: str | Path, max_height: int | None = None) -> PortScenario:
    """Read a Caserta instance file as a restricted-BRP port scenario (see the module doc)."""
    p = Path(path)
    text = read_text(p)
    stacks = parse_caserta(text, p)
    try:
        return brp_scenario(stacks, p.stem, max_height)
    except InputError as e:
        raise InputError(e.message, p) from None


NEVER = 10**6  # an empty stack's earliest retrieval


def min_max_order(piles: Sequence[Sequence[int]], s: int, max_height: int) -> list[int]:
    """The stacks that can take the top of stack ``s``, best first by min-max (Caserta, Voss
    & Sniedovich 2011): first the stacks whose earliest retrieval comes after the container's
    own, the earliest such first; then the others, the latest earliest retrieval first; ties
    by height, then position."""
    b = piles[s][-1]

    def key(j: int) -> tuple[int, int, int]:
        e = min(piles[j], default=NEVER)
        return (0, e, len(piles[j])) if e > b else (1, -e, len(piles[j]))

    return sorted((j for j in range(len(piles)) if j != s and len(piles[j]) < max_height),
                  key=key)


def min_max_relocations(stacks: Sequence[Sequence[int]], max_height: int) -> int:
    """Relocations of the min-max heuristic on the restricted BRP: the topmost blocker of the
    next container goes to the first stack of :func:`min_max_order`. A baseline for benchmarks
    and tests (the planner's own choices come from domains/port.rules)."""
    piles = [list(s) for s in stacks]
    moves = 0
    for k in range(1, sum(len(s) for s in piles) + 1):
        s = next(i for i, p in enumerate(piles) if k in p)
        while piles[s][-1] != k:
            piles[min_max_order(piles, s, max_height)[0]].append(piles[s].pop())
            moves += 1
        piles[s].pop()
    return moves
