"""The mixed-pieces domain (paper §2): lettered blocks on a grid; same letters interchangeable.

The PDDL encoding names letters, not blocks: ``(on ?l ?c)`` says "a block with letter ?l is in
cell ?c". Blocks with the same letter are then interchangeable by construction, so a goal cell
"any A" is a plain conjunct rather than a disjunction over blocks (which made LM-cut time out).
"""

from __future__ import annotations

import heapq
import math
import random
from collections import Counter
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from vgp.errors import InputError
from vgp.files import MAX_INPUT_BYTES
from vgp.model.problem import FunctionKey, ProblemData, pddl_number
from vgp.model.yamlio import MAX_CELL_SIZE, YamlDoc

BLACK_LETTERS = "AVSKPF"
WHITE_LETTERS = "XYZTUW"
LETTERS = BLACK_LETTERS + WHITE_LETTERS

Cell = tuple[int, int]
Grid = tuple[tuple[str | None, ...], ...]  # [row][col]; None is an empty cell


def cell_name(cell: Cell) -> str:
    return f"c-{cell[0]}-{cell[1]}"


def parse_cell_name(name: str) -> Cell:
    """Inverse of :func:`cell_name`; raises ``ValueError`` on anything else."""
    parts = name.lower().split("-")
    if len(parts) != 3 or parts[0] != "c":
        raise ValueError(f"not a cell name: {name!r}")
    return int(parts[1]), int(parts[2])


def letter_colour(letter: str) -> str:
    return "black" if letter.upper() in BLACK_LETTERS else "white"


def grid_text(grid: Grid) -> str:
    """The scenario's own text form: whitespace-separated tokens, ``.`` for empty."""
    return "\n".join(" ".join(tok or "." for tok in row) for row in grid) + "\n"


def grid_cells(grid: Grid) -> Iterator[tuple[Cell, str]]:
    for r, row in enumerate(grid):
        for c, tok in enumerate(row):
            if tok is not None:
                yield (r, c), tok


@dataclass(frozen=True)
class MixedPiecesScenario:
    rows: int
    cols: int
    cell_size: float  # [m] between cell centres
    arm: Cell
    initial: Grid
    goal: Grid
    path: Path | None = None

    domain = "mixed_pieces"

    def move_cost(self, a: Cell, b: Cell) -> int:
        """Arm travel between two cell centres [mm], rounded as the PDDL's ``dist``."""
        return round(1000 * self.cell_size * math.hypot(a[0] - b[0], a[1] - b[1]))

    def cells(self) -> list[Cell]:
        return [(r, c) for r in range(self.rows) for c in range(self.cols)]

    def problem_pddl(self, name: str = "mixed-pieces-problem") -> str:
        return self.problem(self.initial, self.arm, name).to_pddl()

    def problem(
        self, state: Grid | None = None, arm: Cell | None = None,
        name: str = "mixed-pieces-problem",
    ) -> ProblemData:
        """The problem from ``state`` (default: initial) with the arm at ``arm`` to the goal."""
        state = self.initial if state is None else state
        arm = self.arm if arm is None else arm
        cells = self.cells()
        letters = sorted({t for _, t in grid_cells(self.goal)} | {t for _, t in grid_cells(state)})
        occupied = dict(grid_cells(state))
        init: list[tuple[str, ...]] = [("arm-at", cell_name(arm)), ("hand-empty",)]
        for cell in cells:
            tok = occupied.get(cell)
            init.append(("on", tok.lower(), cell_name(cell)) if tok else ("empty", cell_name(cell)))
        goal: list[tuple[str, ...]] = [
            ("on", tok.lower(), cell_name(cell)) for cell, tok in grid_cells(self.goal)
        ]
        return ProblemData(
            name, "mixed_pieces",
            {"cell": [cell_name(c) for c in cells], "letter": [x.lower() for x in letters]},
            init, goal, CellDistances(self),
        )


class CellDistances(Mapping[FunctionKey, float]):
    """The static ``(dist ?from ?to)`` table, computed on demand: a 200x200 board has 1.6e9."""

    def __init__(self, sc: MixedPiecesScenario) -> None:
        self._sc = sc
        self._offset_list: list[tuple[int, int, float]] | None = None
        # Grounding asks for every cell pair: names parsed once, distances once per offset.
        self._cells: dict[str, Cell | None] = {}
        self._name_grid: list[list[str]] | None = None
        self._abs_table: list[list[float]] | None = None  # by |row offset|, |column offset|

    def _cell(self, name: str) -> Cell | None:
        if name in self._cells:
            return self._cells[name]
        try:
            r, c = parse_cell_name(name)
            cell = (r, c) if 0 <= r < self._sc.rows and 0 <= c < self._sc.cols else None
        except ValueError:
            cell = None
        self._cells[name] = cell
        return cell

    def __getitem__(self, key: FunctionKey) -> float:
        fname, args = key
        if fname != "dist" or len(args) != 2:
            raise KeyError(key)
        a, b = self._cell(args[0]), self._cell(args[1])
        if a is None or b is None or a == b:
            raise KeyError(key)
        return self._by_abs_offset()[abs(a[0] - b[0])][abs(a[1] - b[1])]

    def __iter__(self) -> Iterator[FunctionKey]:
        cells = [cell_name(c) for c in self._sc.cells()]
        return (("dist", (a, b)) for a in cells for b in cells if a != b)

    def __len__(self) -> int:
        n = self._sc.rows * self._sc.cols
        return n * (n - 1)

    def pddl_lines(self) -> Iterator[str]:
        """The table as PDDL ``(= (dist a b) v)`` lines, in :meth:`__iter__`'s order, one
        piece per origin cell: the values formatted once per offset, not once per pair."""
        names, rows, cols = self._names(), self._sc.rows, self._sc.cols
        text = [[pddl_number(v) for v in row] for row in self._by_abs_offset()]
        for r0 in range(rows):
            for c0 in range(cols):
                head = f"    (= (dist {names[r0][c0]} "
                yield "".join(f"{head}{names[r][c]}) {text[abs(r - r0)][abs(c - c0)]})\n"
                              for r in range(rows) for c in range(cols)
                              if r != r0 or c != c0)

    def _geometry(self) -> tuple[int, int, float]:
        return self._sc.rows, self._sc.cols, self._sc.cell_size

    def __eq__(self, other: object) -> bool:
        # The board's geometry is all the values depend on: two tables of one board are equal
        # whatever the blocks, so a replan from another state reuses the grounding's costs.
        if isinstance(other, CellDistances):
            return self._geometry() == other._geometry()
        return super().__eq__(other)

    def __hash__(self) -> int:
        return hash(self._geometry())

    symmetric = frozenset({"dist"})  # f(a, b) == f(b, a): nearest() serves either argument

    def nearest(self, name: str, origin: str) -> Iterator[tuple[str, float]]:
        """``(cell, dist(origin, cell))`` for every other cell, in non-decreasing distance.

        Optional protocol of a function table, used by the lifted engine to find "the closest
        X" by looking outward from ``origin`` and stopping early, instead of scanning every
        cell; an empty iterator for anything but a cell's ``dist``."""
        if name != "dist":
            return iter(())
        try:
            r0, c0 = parse_cell_name(origin)
        except ValueError:
            return iter(())
        rows, cols = self._sc.rows, self._sc.cols
        if not (0 <= r0 < rows and 0 <= c0 < cols):
            return iter(())
        return self._nearest(r0, c0)

    def _nearest(self, r0: int, c0: int) -> Iterator[tuple[str, float]]:
        rows, cols = self._sc.rows, self._sc.cols
        names = self._names()
        for dr, dc, d in self._offsets():
            r, c = r0 + dr, c0 + dc
            if 0 <= r < rows and 0 <= c < cols:
                yield names[r][c], d

    def distances(self, name: str, origin: str, others: Iterable[str]) -> list[float | None]:
        """``dist(origin, o)`` for each of ``others`` (None where undefined: o == origin or
        not a cell). Optional protocol: the lifted engine asks this for the few qualifying
        cells of a nearly finished board, rather than one lookup per cell."""
        a = self._cell(origin) if name == "dist" else None
        if a is None:
            return [None for _ in others]
        table = self._by_abs_offset()
        r0, c0 = a
        cells, cell = self._cells, self._cell
        out: list[float | None] = []
        for o in others:
            b = cells[o] if o in cells else cell(o)
            out.append(None if b is None or b == a else table[abs(b[0] - r0)][abs(b[1] - c0)])
        return out

    def spatial_index(self, name: str) -> CellIndex | None:
        """An empty :class:`CellIndex` for ``dist`` (None for anything else). Optional
        protocol: the lifted engine keeps one per set of cells it asks "the closest of" often
        (the free goal cells of one letter), updated as the set changes."""
        return CellIndex(self) if name == "dist" else None

    def _names(self) -> list[list[str]]:
        got = self._name_grid
        if got is None:
            got = self._name_grid = [[cell_name((r, c)) for c in range(self._sc.cols)]
                                     for r in range(self._sc.rows)]
        return got

    def _by_abs_offset(self) -> list[list[float]]:
        got = self._abs_table
        if got is None:
            sc = self._sc
            got = self._abs_table = [[float(sc.move_cost((0, 0), (dr, dc)))
                                      for dc in range(sc.cols)] for dr in range(sc.rows)]
        return got

    def _offsets(self) -> list[tuple[int, int, float]]:
        # Every offset a board allows, by rounded distance: sorted once (200x200: 160k, 0.2 s).
        got = self._offset_list
        if got is None:
            rows, cols, sc = self._sc.rows, self._sc.cols, self._sc
            got = sorted(
                ((dr, dc, float(sc.move_cost((0, 0), (dr, dc))))
                 for dr in range(-rows + 1, rows) for dc in range(-cols + 1, cols)
                 if dr or dc),
                key=lambda o: (o[2], o[0], o[1]),
            )
            self._offset_list = got
        return got


class CellIndex:
    """A changing set of cells (a multiset: a cell added twice is removed twice), bucketed by
    board region so that its cells are found in increasing distance from any cell without
    looking at the far ones: rings of buckets around the origin are opened only while their
    distance bound is below the next cell's distance."""

    SIDE = 8  # cells per bucket side

    def __init__(self, table: CellDistances) -> None:
        sc = table._sc
        self._table = table
        self._nr, self._nc = -(-sc.rows // self.SIDE), -(-sc.cols // self.SIDE)
        self._buckets: dict[tuple[int, int], dict[str, Cell]] = {}
        self._count: dict[str, int] = {}
        # The least distance of a cell g rows (or columns) away: a bound for a ring.
        self._gap = [float(sc.move_cost((0, 0), (g, 0)))
                     for g in range(max(sc.rows, sc.cols) + 1)]

    def __len__(self) -> int:
        return len(self._count)

    def add(self, name: str) -> None:
        n = self._count.get(name, 0)
        self._count[name] = n + 1
        if n == 0:
            cell = self._table._cell(name)
            if cell is not None:
                key = (cell[0] // self.SIDE, cell[1] // self.SIDE)
                self._buckets.setdefault(key, {})[name] = cell

    def remove(self, name: str) -> None:
        n = self._count.get(name, 0)
        if n > 1:
            self._count[name] = n - 1
            return
        if n == 1:
            del self._count[name]
            cell = self._table._cell(name)
            if cell is not None:
                del self._buckets[(cell[0] // self.SIDE, cell[1] // self.SIDE)][name]

    def nearest(self, origin: str) -> Iterator[tuple[str, float]]:
        """``(cell, dist(origin, cell))`` for the cells held other than ``origin``, in
        non-decreasing distance (equal ones by name within a ring)."""
        a = self._table._cell(origin)
        if a is None:
            return
        table = self._table._by_abs_offset()
        side, buckets, gap = self.SIDE, self._buckets, self._gap
        r0, c0 = a
        br, bc = r0 // side, c0 // side
        last = max(br, bc, self._nr - 1 - br, self._nc - 1 - bc)
        heap: list[tuple[float, str]] = []
        for k in range(last + 1):
            for key in _ring(br, bc, k, self._nr, self._nc):
                for name, (r, c) in buckets.get(key, {}).items():
                    if r != r0 or c != c0:  # the origin itself, however it is spelled
                        heapq.heappush(heap, (table[abs(r - r0)][abs(c - c0)], name))
            bound = gap[min(k * side + 1, len(gap) - 1)] if k < last else math.inf
            while heap and heap[0][0] <= bound:
                d, name = heapq.heappop(heap)
                yield name, d


def _ring(br: int, bc: int, k: int, nr: int, nc: int) -> Iterator[tuple[int, int]]:
    """The buckets at Chebyshev distance ``k`` from ``(br, bc)`` inside an nr x nc grid."""
    if k == 0:
        yield br, bc
        return
    for c in range(max(bc - k, 0), min(bc + k, nc - 1) + 1):
        if br - k >= 0:
            yield br - k, c
        if br + k < nr:
            yield br + k, c
    for r in range(max(br - k + 1, 0), min(br + k - 1, nr - 1) + 1):
        if bc - k >= 0:
            yield r, bc - k
        if bc + k < nc:
            yield r, bc + k


def _parse_grid(doc: YamlDoc, key: str) -> Grid:
    text = doc.require(key)
    if not isinstance(text, str):
        raise doc.error(key, f"'{key}' must be a block of text rows (use '{key}: |')")
    rows: list[tuple[str | None, ...]] = []
    for i, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        row: list[str | None] = []
        for tok in line.split():
            if tok == ".":
                row.append(None)
            elif tok.upper() in LETTERS and len(tok) == 1:
                row.append(tok.upper())
            else:
                raise doc.error(
                    key, f"unknown letter {tok!r} in '{key}' (letters: {' '.join(LETTERS)})", i
                )
        if rows and len(row) != len(rows[0]):
            raise doc.error(
                key, f"ragged '{key}': row {len(rows) + 1} has {len(row)} cells, "
                f"row 1 has {len(rows[0])}", i
            )
        rows.append(tuple(row))
    if not rows:
        raise doc.error(key, f"'{key}' is empty")
    return tuple(rows)


def load_mixed_pieces(doc: YamlDoc) -> MixedPiecesScenario:
    """Build and check a scenario from its YAML document."""
    initial = _parse_grid(doc, "initial")
    goal = _parse_grid(doc, "goal")
    rows, cols = len(initial), len(initial[0])
    if (len(goal), len(goal[0])) != (rows, cols):
        raise doc.error(
            "goal", f"'goal' is {len(goal)}x{len(goal[0])} but 'initial' is {rows}x{cols}"
        )
    cell_size = doc.positive_number("cell_size", MAX_CELL_SIZE, "metres", default=0.05)
    arm = doc.get("arm", [0, 0])
    if (
        not isinstance(arm, list)
        or len(arm) != 2
        or not all(isinstance(v, int) and not isinstance(v, bool) for v in arm)
    ):
        raise doc.error("arm", "'arm' must be [row, col]")
    if not (0 <= arm[0] < rows and 0 <= arm[1] < cols):
        raise doc.error("arm", f"arm cell {arm} is outside the {rows}x{cols} board")
    have = Counter(tok for _, tok in grid_cells(initial))
    want = Counter(tok for _, tok in grid_cells(goal))
    if have != want:
        diffs = ", ".join(
            f"{k}: {have[k]} in initial, {want[k]} in goal"
            for k in sorted(set(have) | set(want))
            if have[k] != want[k]
        )
        raise doc.error("goal", f"letter counts differ ({diffs})")
    return MixedPiecesScenario(
        rows, cols, cell_size, (arm[0], arm[1]), initial, goal, doc.path
    )


def scenario_yaml(sc: MixedPiecesScenario) -> str:
    def block(grid: Grid) -> str:
        return "".join("  " + line + "\n" for line in grid_text(grid).splitlines())

    return (
        "domain: mixed_pieces\n"
        f"cell_size: {sc.cell_size}\n"
        f"arm: [{sc.arm[0]}, {sc.arm[1]}]\n"
        f"initial: |\n{block(sc.initial)}"
        f"goal: |\n{block(sc.goal)}"
    )


def generate(
    rows: int, cols: int, blocks: int, labels: int, seed: int, cell_size: float = 0.05
) -> MixedPiecesScenario:
    """A random scenario (the paper's "random matrices"): ``blocks`` blocks over ``labels``
    letters, placed uniformly in initial and goal; the arm starts in a random cell."""
    if not 1 <= labels <= len(LETTERS):
        raise ValueError(f"labels must be 1..{len(LETTERS)}")
    if not 0 <= blocks <= rows * cols:
        raise ValueError(f"blocks must be 0..{rows * cols}")
    rng = random.Random(seed)
    letters = rng.sample(LETTERS, labels)
    tokens = [letters[i % labels] for i in range(blocks)]
    rng.shuffle(tokens)
    cells = [(r, c) for r in range(rows) for c in range(cols)]

    def place(toks: Sequence[str]) -> Grid:
        chosen = rng.sample(cells, len(toks))
        grid: list[list[str | None]] = [[None] * cols for _ in range(rows)]
        for (r, c), tok in zip(chosen, toks, strict=True):
            grid[r][c] = tok
        return tuple(tuple(row) for row in grid)

    initial = place(tokens)
    goal = place(tokens)
    arm = rng.choice(cells)
    return MixedPiecesScenario(rows, cols, cell_size, arm, initial, goal)


def check_generate_args(rows: int, cols: int, blocks: int, labels: int) -> None:
    if rows < 1 or cols < 1:
        raise InputError("--rows and --cols must be at least 1")
    # two boards, each row indented, each cell a token and a separator: it must read back
    nbytes = 2 * rows * (2 * cols + 2)
    if nbytes > MAX_INPUT_BYTES:
        raise InputError(f"a {rows:,}x{cols:,} board takes at least {nbytes:,} bytes to write, "
                         f"more than the {MAX_INPUT_BYTES:,} a scenario file may have")
    if not 0 <= blocks <= rows * cols:
        raise InputError(f"--blocks must be between 0 and {rows * cols} for a {rows}x{cols} board")
    if not 1 <= labels <= len(LETTERS):
        raise InputError(f"--labels must be between 1 and {len(LETTERS)}")
