"""Compare the expected world model with the observed one: the distance ``dm`` and the
differences as predicates to add and delete.

Mixed pieces
------------
Blocks with the same letter are interchangeable, so the expected and the observed boards are
compared by a *minimum-cost matching* between their blocks, letter by letter:

``dm = sum over matched blocks of the distance they moved [cells, Euclidean between cell
centres] + unknown_cost per expected block matched to an occupied cell that cannot be read
(plus its distance) + missing_cost per block that disappeared or appeared``

A block further away than ``2 * missing_cost`` from any unmatched block of its letter counts
as vanished plus appeared, so ``dm`` is bounded by ``missing_cost`` times the number of
blocks. ``dm = 0`` exactly when every cell holds what was expected. Cells that are not in
view take no part (nothing is known of them).

The predicate differences use the mixed-pieces PDDL vocabulary, ``("on", letter, "c-R-C")``
and ``("empty", "c-R-C")``: ``add`` holds what the observation asserts and the expected
state lacks, ``delete`` what the expected state asserts and the observation contradicts. A
cell whose block cannot be read deletes the expected atom of that cell and adds none.

Port
----
The expected 3D port is mapped to the top view (each stack's height and top container) and
compared stack by stack: ``dm = sum |expected height - observed height| + 1 per stack whose top
container is read and is another one (or whose top letter is read and is not the expected
container's, :func:`vgp.world.port_layout.container_labels`) + unknown_cost per stack whose
unread top has the wrong colour or size``. Atoms are the port domain's: ``("free", cell)`` for
the cells whose filling differs, and ``("small-at"/"large-at", container, cell)`` for a top
container read elsewhere than expected.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vgp.model.mixed_pieces import Cell, Grid, cell_name, grid_cells, letter_colour
from vgp.model.port import Cell as PortCell
from vgp.model.port import PortScenario, PortState, Size
from vgp.vision import VisionError
from vgp.vision.observe import UNKNOWN_TOKEN, Observation, PortObservation
from vgp.world.port_layout import container_labels

Atom = tuple[str, ...]
MISSING_COST = 2.0
UNKNOWN_COST = 0.5


@dataclass(frozen=True)
class Difference:
    """One way the observation departs from the expectation.

    ``kind``: ``moved`` (a block found in another cell), ``missing`` (an expected block not
    seen anywhere), ``extra`` (a block that was not expected), ``unreadable`` (an expected
    block matched to an occupied cell that cannot be read). For the port: ``height`` (a
    stack's height differs) and ``top`` (another top container, colour or size).
    """

    kind: str
    label: str | None  # letter or container
    expected: str | None  # cell (PDDL name) or stack "bB cC"
    observed: str | None
    cost: float
    detail: str = ""


@dataclass(frozen=True)
class Comparison:
    dm: float
    add: list[Atom]
    delete: list[Atom]
    differences: list[Difference]

    @property
    def same(self) -> bool:
        return self.dm == 0.0 and not self.add and not self.delete

    def to_json(self) -> dict[str, object]:
        return {
            "dm": round(self.dm, 4),
            "add": [list(a) for a in self.add],
            "delete": [list(a) for a in self.delete],
            "differences": [d.__dict__ for d in self.differences],
        }


def assignment(cost: NDArray[np.float64]) -> NDArray[np.int64]:
    """Minimum-cost perfect matching of a square cost matrix: ``col[row]`` (Hungarian method
    with potentials, O(n^3), the inner loop vectorised)."""
    n = cost.shape[0]
    if cost.shape != (n, n):
        raise VisionError(f"assignment needs a square cost matrix, got {cost.shape}")
    inf = math.inf
    u = np.zeros(n + 1)
    v = np.zeros(n + 1)
    p = np.zeros(n + 1, np.int64)  # p[j]: row matched to column j (1-based, 0 = none)
    way = np.zeros(n + 1, np.int64)
    c = np.zeros((n + 1, n + 1))
    c[1:, 1:] = cost
    for i in range(1, n + 1):
        p[0] = i
        j0 = 0
        minv = np.full(n + 1, inf)
        used = np.zeros(n + 1, bool)
        while True:
            used[j0] = True
            i0 = p[j0]
            cur = c[i0, 1:] - u[i0] - v[1:]
            free = ~used[1:]
            better = free & (cur < minv[1:])
            minv[1:][better] = cur[better]
            way[1:][better] = j0
            cand = np.where(free, minv[1:], inf)
            j1 = int(cand.argmin()) + 1
            delta = cand[j1 - 1]
            u[p[used]] += delta
            v[used] -= delta
            minv[1:][free] -= delta
            j0 = j1
            if p[j0] == 0:
                break
        while True:
            j1 = int(way[j0])
            p[j0] = p[j1]
            j0 = j1
            if j0 == 0:
                break
    col = np.zeros(n, np.int64)
    for j in range(1, n + 1):
        col[p[j] - 1] = j - 1
    return col


def match_with_misses(a: Sequence[Cell], b: Sequence[Cell], miss: float, extra: float = 0.0
                      ) -> tuple[list[tuple[int, int, float]], list[int], list[int]]:
    """Min-cost matching of cells ``a`` to cells ``b`` (cost: distance + ``extra``), where
    leaving an item of either side unmatched costs ``miss``. Returns matched (i, j, distance),
    unmatched of ``a``, unmatched of ``b``."""
    na, nb = len(a), len(b)
    if na == 0 or nb == 0:
        return [], list(range(na)), list(range(nb))
    big = 1e9
    n = na + nb
    cost = np.zeros((n, n))
    pa = np.asarray(a, np.float64)
    pb = np.asarray(b, np.float64)
    d = np.linalg.norm(pa[:, None, :] - pb[None, :, :], axis=2)
    cost[:na, :nb] = d + extra
    cost[:na, nb:] = big
    cost[:na, nb:][np.arange(na), np.arange(na)] = miss
    cost[na:, :nb] = big
    cost[na:, :nb][np.arange(nb), np.arange(nb)] = miss
    col = assignment(cost)
    pairs = [(i, int(col[i]), float(d[i, col[i]])) for i in range(na) if col[i] < nb]
    matched_b = {j for _, j, _ in pairs}
    return pairs, [i for i in range(na) if col[i] >= nb], \
        [j for j in range(nb) if j not in matched_b]


def _grid_of(observed: Observation | Grid) -> tuple[dict[Cell, str], set[Cell], set[Cell]]:
    """Known letters, unreadable occupied cells and unseen cells of an observation."""
    if isinstance(observed, Observation):
        known: dict[Cell, str] = {}
        unknown: set[Cell] = set()
        unseen: set[Cell] = set()
        for row in observed.cells:
            for c in row:
                if not c.seen:
                    unseen.add((c.row, c.col))
                elif c.token == UNKNOWN_TOKEN:
                    unknown.add((c.row, c.col))
                elif c.token != ".":
                    known[(c.row, c.col)] = c.token
        return known, unknown, unseen
    return dict(grid_cells(observed)), set(), set()


def compare(expected: Grid, observed: Observation | Grid, missing_cost: float = MISSING_COST,
            unknown_cost: float = UNKNOWN_COST) -> Comparison:
    """``dm`` and the differences between an expected and an observed mixed-pieces board
    (see the module docstring for the definition)."""
    rows, cols = len(expected), len(expected[0]) if expected else 0
    known, unknown, unseen = _grid_of(observed)
    if isinstance(observed, tuple) and (len(observed), len(observed[0])) != (rows, cols):
        raise VisionError("expected and observed boards differ in size")
    exp = {cell: tok for cell, tok in grid_cells(expected) if cell not in unseen}
    letters = sorted(set(exp.values()) | set(known.values()))
    dm = 0.0
    diffs: list[Difference] = []
    left_exp: list[tuple[Cell, str]] = []
    for letter in letters:
        a = sorted(c for c, t in exp.items() if t == letter)
        b = sorted(c for c, t in known.items() if t == letter)
        pairs, miss_a, miss_b = match_with_misses(a, b, missing_cost)
        for i, j, dist in pairs:
            dm += dist
            if dist > 0:
                diffs.append(Difference("moved", letter, cell_name(a[i]), cell_name(b[j]),
                                        dist))
        left_exp += [(a[i], letter) for i in miss_a]
        for j in miss_b:
            dm += missing_cost
            diffs.append(Difference("extra", letter, None, cell_name(b[j]), missing_cost))
    unk = sorted(unknown)
    pairs, miss_a, miss_b = match_with_misses([c for c, _ in left_exp], unk, missing_cost,
                                              unknown_cost)
    for i, j, dist in pairs:
        cell, letter = left_exp[i]
        dm += dist + unknown_cost
        diffs.append(Difference("unreadable", letter, cell_name(cell), cell_name(unk[j]),
                                dist + unknown_cost))
    for i in miss_a:
        cell, letter = left_exp[i]
        dm += missing_cost
        diffs.append(Difference("missing", letter, cell_name(cell), None, missing_cost))
    for j in miss_b:
        dm += missing_cost
        diffs.append(Difference("extra", None, None, cell_name(unk[j]), missing_cost,
                                "an unreadable block"))
    add: list[Atom] = []
    delete: list[Atom] = []
    for r in range(rows):
        for c in range(cols):
            cell = (r, c)
            if cell in unseen:
                continue
            name = cell_name(cell)
            want = ("on", exp[cell].lower(), name) if cell in exp else ("empty", name)
            if cell in unknown:
                delete.append(want)
                continue
            have = ("on", known[cell].lower(), name) if cell in known else ("empty", name)
            if have != want:
                add.append(have)
                delete.append(want)
    return Comparison(round(dm, 9), add, delete, diffs)


# --------------------------------------------------------------------------------------- port


@dataclass(frozen=True)
class _Top:
    height: int
    name: str | None
    size: Size | None


def port_top_view(scenario: PortScenario, state: PortState) -> dict[tuple[int, int], _Top]:
    """The expected 3D port mapped to 2D: each stack's height and top container."""
    tops = {(b, w): _Top(0, None, None) for b in range(1, scenario.depth + 1)
            for w in range(1, scenario.width + 1)}
    for name, anchor in state.placed:
        c = scenario.container(name)
        for cell in c.cells(anchor):
            key = (cell.bay, cell.column)
            if cell.tier > tops[key].height:
                tops[key] = _Top(cell.tier, name, c.size)
    return tops


def compare_port(scenario: PortScenario, expected: PortState, observed: PortObservation,
                 unknown_cost: float = UNKNOWN_COST) -> Comparison:
    """``dm`` and differences between an expected port state and the observed stacks."""
    tops = port_top_view(scenario, expected)
    labels = container_labels(c.name for c in scenario.containers)
    dm = 0.0
    diffs: list[Difference] = []
    add: list[Atom] = []
    delete: list[Atom] = []
    for key, st in sorted(observed.stacks.items()):
        if not st.seen:
            continue
        e = tops[key]
        where = f"b{key[0]}c{key[1]}"
        if e.height != st.height:
            dh = abs(e.height - st.height)
            dm += dh
            diffs.append(Difference("height", e.name, f"{where} height {e.height}",
                                    f"{where} height {st.height}", float(dh)))
            lo, hi = sorted((e.height, st.height))
            for t in range(lo + 1, hi + 1):
                cell = PortCell(key[0], t, key[1]).pddl
                (add if st.height < t else delete).append(("free", cell))
        if st.height == 0 or e.height == 0:
            continue
        if st.top is not None:
            if st.top != e.name:
                dm += 1.0
                diffs.append(Difference("top", st.top, f"{where} top {e.name}",
                                        f"{where} top {st.top}", 1.0))
                if st.partner is None or st.partner > key[1]:
                    size = scenario.container(st.top).size
                    at = PortCell(key[0], st.height, key[1]).pddl
                    add.append((f"{size.value}-at", st.top.lower(), at))
            continue
        want = labels.get(e.name) if e.name else None
        if st.letter is not None and want is not None:
            # A letter worn by more than one container: the reading names none of them.
            if st.letter != want:
                dm += 1.0
                diffs.append(Difference("top", None, f"{where} top {e.name}",
                                        f"{where} top letter {st.letter}", 1.0,
                                        f"the top wears {st.letter}, {e.name} wears {want}"))
            continue
        want_colour = letter_colour(want) if want else None
        bad = (st.colour is not None and want_colour is not None and st.colour != want_colour
               ) or (st.size is not None and e.size is not None and st.size is not e.size)
        if bad:
            dm += unknown_cost
            diffs.append(Difference("top", None, f"{where} top {e.name}",
                                    f"{where} top unread {st.colour} {st.size}",
                                    unknown_cost, "colour or size of the top differs"))
    # The expected position of a top container seen elsewhere is no longer true.
    seen_tops = {st.top for st in observed.stacks.values() if st.top}
    for name in sorted(seen_tops):
        anchor = expected.positions.get(name)
        obs_at = [(k, s) for k, s in observed.stacks.items() if s.top == name]
        if anchor is None:
            continue
        if all((anchor.bay, anchor.column) != k or anchor.tier != s.height for k, s in obs_at):
            size = scenario.container(name).size
            delete.append((f"{size.value}-at", name.lower(), anchor.pddl))
    return Comparison(round(dm, 9), _unique(add), _unique(delete), diffs)


def _unique(atoms: list[Atom]) -> list[Atom]:
    return list(dict.fromkeys(atoms))


def expected_heights(scenario: PortScenario, state: PortState) -> Mapping[tuple[int, int], int]:
    return {k: t.height for k, t in port_top_view(scenario, state).items()}
