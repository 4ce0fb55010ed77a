"""The port (container positioning) domain: scenarios, their YAML form and PDDL problems.

The port is the paper's 3D grid (Sec. 3, Fig. 1): ``depth`` bays, each a side view of
``max_height`` tiers by ``width`` columns. A small container fills one cell, a large one two
neighbouring cells of one tier; every filled cell needs the cell below it filled (or the floor).
The planning model is ``domains/port.pddl``; this module holds the scenario, checks it, writes
its PDDL problem and replays plans on it as an independent oracle of the domain's rules.

Cells are 1-based ``(bay, tier, column)``, the paper's ``port[i][j][k]`` order; tier 1 stands
on the floor. A large container is placed by its left cell.
"""

from __future__ import annotations

import math
import random
import re
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import InitVar, dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any, ClassVar, NamedTuple

import yaml

from vgp.errors import InputError, PlanningError
from vgp.files import MAX_INPUT_BYTES
from vgp.model.problem import Atom, FunctionKey, ProblemData
from vgp.model.yamlio import MAX_CELL_SIZE, YamlDoc

__all__ = [
    "PORT_KEYS",
    "Cell",
    "Container",
    "CostModel",
    "Insert",
    "PortScenario",
    "PortState",
    "Size",
    "generate_port",
    "load_port",
    "port_scenario_to_yaml",
]


class Size(StrEnum):
    SMALL = "small"
    LARGE = "large"

    @property
    def cells(self) -> int:
        return 2 if self is Size.LARGE else 1


class CostModel(StrEnum):
    """What a plan's cost counts: arm travel [mm], or relocations (insertions, removals free)."""

    TRAVEL = "travel"
    RELOCATIONS = "relocations"


class Cell(NamedTuple):
    """A grid cell, 1-based; tier 0 is the floor and tier ``max_height + 1`` the ceiling."""

    bay: int
    tier: int
    column: int

    @property
    def pddl(self) -> str:
        return f"b{self.bay}t{self.tier}c{self.column}"

    def right(self) -> Cell:
        return Cell(self.bay, self.tier, self.column + 1)

    def under(self) -> Cell:
        return Cell(self.bay, self.tier - 1, self.column)

    def over(self) -> Cell:
        return Cell(self.bay, self.tier + 1, self.column)


_CELL_RE = re.compile(r"^b(\d+)t(\d+)c(\d+)$")
_NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_-]*$")
# Object names the problem generates itself, and PDDL words an object must not be called.
_RESERVED_RE = re.compile(r"^(b\d+t\d+c\d+|b\d+c\d+|r\d+)$")
_PDDL_WORDS = frozenset({"and", "or", "not", "either", "object", "number", "forall", "exists"})

_SHIP_AT = Cell(0, 1, 1)  # default: before bay 1, by column 1, at ground level


@dataclass(frozen=True)
class Container:
    name: str
    size: Size

    @property
    def pddl(self) -> str:
        return self.name.lower()

    def cells(self, anchor: Cell) -> tuple[Cell, ...]:
        """The cells the container fills when its left cell is ``anchor``."""
        return (anchor, anchor.right()) if self.size is Size.LARGE else (anchor,)


@dataclass(frozen=True)
class Insert:
    """Bring ``container`` from the ship to ``at`` (its left cell), or anywhere valid if None."""

    container: str
    at: Cell | None = None


@dataclass(frozen=True)
class PortState:
    """Where every container is: its (left) cell in the port, or the ship. Canonical: sorted."""

    placed: tuple[tuple[str, Cell], ...]
    ship: tuple[str, ...]

    @staticmethod
    def make(positions: Mapping[str, Cell], ship: Iterable[str]) -> PortState:
        return PortState(tuple(sorted(positions.items())), tuple(sorted(ship)))

    @property
    def positions(self) -> dict[str, Cell]:
        return dict(self.placed)


@dataclass(frozen=True)
class PortScenario:
    """A port, what stands in it and on the ship, and the tasks; checked on construction."""

    domain: ClassVar[str] = "port"  # its PDDL domain: domains/port.pddl

    name: str
    depth: int
    width: int
    max_height: int
    cell_size: float  # [m] edge of a cell; a large container is two cells wide
    cost: CostModel
    containers: tuple[Container, ...]
    initial: PortState
    inserts: tuple[Insert, ...] = ()
    returns: tuple[str, ...] = ()
    retrievals: tuple[str, ...] = ()  # in this order
    restricted: bool = False  # restricted BRP: relocate only above the next retrieval
    ship_at: Cell = _SHIP_AT  # the ship's hatch, in cell units (outside the grid)
    path: Path | None = field(default=None, compare=False)  # the file it was read from
    check: InitVar[bool] = True  # False: the caller reports problems() itself (load_port)
    _by_name: dict[str, Container] = field(init=False, repr=False, compare=False)

    def __post_init__(self, check: bool) -> None:
        object.__setattr__(self, "_by_name", {c.name: c for c in self.containers})
        for _, _, message in self.problems() if check else ():
            raise InputError(message)

    # ---- checks ----------------------------------------------------------------------------

    def problems(self) -> Iterator[tuple[str | None, str | None, str]]:
        """Every rule the scenario breaks, as (YAML key, container, message)."""
        for key, value in (("depth", self.depth), ("width", self.width)):
            if value < 1:
                yield key, None, f"{key} must be at least 1, not {value}"
        if self.max_height < 1:
            yield "max_height", None, f"max_height must be at least 1, not {self.max_height}"
        if not self.cell_size > 0:
            yield "cell_size", None, f"cell_size must be positive, not {self.cell_size}"
        seen: set[str] = set()
        for c in self.containers:
            if not _NAME_RE.match(c.name):
                yield "containers", c.name, f"name '{c.name}': a letter, then letters, digits, _, -"
            elif _RESERVED_RE.match(c.pddl) or c.pddl in _PDDL_WORDS:
                yield "containers", c.name, f"name '{c.name}' is reserved for the PDDL problem"
            if c.pddl in seen:
                yield "containers", c.name, f"container '{c.name}' is declared twice (any case)"
            seen.add(c.pddl)
        positions = self.initial.positions
        for key, names in (("bays", list(positions)), ("ship", list(self.initial.ship))):
            for name in names:
                if name not in self._by_name:
                    yield key, name, f"unknown container '{name}' (declare it under containers)"
        for name in sorted(set(positions) & set(self.initial.ship)):
            yield "ship", name, f"container '{name}' is both in the port and on the ship"
        for c in self.containers:
            if c.name not in positions and c.name not in self.initial.ship:
                yield "containers", c.name, f"container '{c.name}' is neither in port nor on ship"
        for name, message in self.state_problems(self.initial):
            yield "bays", name, message
        yield from self._task_problems()

    def state_problems(self, state: PortState) -> Iterator[tuple[str, str]]:
        """Out of the grid, too high, overlapping or floating containers in ``state``."""
        filled: dict[Cell, str] = {}
        for name, anchor in state.placed:
            c = self._by_name.get(name)
            if c is None:
                continue
            for cell in c.cells(anchor):
                if cell.tier > self.max_height:
                    limit = self.max_height
                    yield (
                        name,
                        f"container '{name}' at tier {cell.tier} is above max_height {limit}",
                    )
                elif not self._in_grid(cell):
                    yield name, f"container '{name}' at {_where(cell)} is outside the port"
                elif cell in filled:
                    yield name, f"container '{name}' overlaps '{filled[cell]}' at {_where(cell)}"
                else:
                    filled[cell] = name
        for cell, name in filled.items():
            if cell.tier > 1 and cell.under() not in filled:
                yield name, f"container '{name}' floats: nothing under it at {_where(cell)}"

    def _task_problems(self) -> Iterator[tuple[str | None, str | None, str]]:
        positions = self.initial.positions
        tasked: set[str] = set()
        tasks = [("insert", i.container) for i in self.inserts]
        tasks += [("return", n) for n in self.returns] + [("retrieve", n) for n in self.retrievals]
        for key, name in tasks:
            if name not in self._by_name:
                yield key, name, f"{key}: unknown container '{name}'"
            elif name in tasked:
                yield key, name, f"{key}: container '{name}' has a task already"
            elif key == "insert" and name not in self.initial.ship:
                yield key, name, f"insert: container '{name}' is not on the ship"
            elif key != "insert" and name not in positions:
                yield key, name, f"{key}: container '{name}' is not in the port"
            tasked.add(name)
        targets: dict[Cell, str] = {}
        for ins in self.inserts:
            if ins.at is None or ins.container not in self._by_name:
                continue
            for cell in self._by_name[ins.container].cells(ins.at):
                if not self._in_grid(cell):
                    yield "insert", ins.container, f"insert: {_where(cell)} is outside the port"
                elif cell in targets:
                    message = f"'{ins.container}' at {_where(cell)} overlaps '{targets[cell]}'"
                    yield "insert", ins.container, f"insert: {message}"
                targets[cell] = ins.container
        if not tasks:
            yield None, None, "nothing to do: give an insert, return or retrieve task"
        if self.restricted and not self.retrievals:
            yield "relocations", None, "restricted relocations need a retrieve task to uncover"

    def _in_grid(self, cell: Cell) -> bool:
        return (
            1 <= cell.bay <= self.depth
            and 1 <= cell.tier <= self.max_height
            and 1 <= cell.column <= self.width
        )

    # ---- geometry and costs ----------------------------------------------------------------

    def container(self, name: str) -> Container:
        return self._by_name[name]

    def slots(self) -> Iterator[Cell]:
        """The cells a container may fill (tiers 1..max_height), bay by bay, bottom tier first."""
        for b in range(1, self.depth + 1):
            for t in range(1, self.max_height + 1):
                for w in range(1, self.width + 1):
                    yield Cell(b, t, w)

    def move_cost(self, src: Cell | None, dst: Cell | None) -> int:
        """Cost of carrying a container from ``src`` to ``dst`` (None: the ship).

        Travel is the straight line between cell centres in mm (a large container by its left
        cell, so ship legs of large containers are off by up to half a cell). Relocations:
        1 for a port-to-port move, 0 for insertions and removals. The problem's
        ``(move-cost from to)`` and ``(ship-cost slot)``.
        """
        if self.cost is CostModel.RELOCATIONS:
            return 1 if src is not None and dst is not None else 0
        a = self.ship_at if src is None else src
        b = self.ship_at if dst is None else dst
        return round(1000 * self.cell_size * math.dist(a, b))

    # ---- PDDL --------------------------------------------------------------------------------

    def problem(self, state: PortState | None = None) -> ProblemData:
        """The planning problem for ``domains/port.pddl`` from ``state`` (default: initial).

        Replanning starts from an observed state: the retrievals it has on the ship must be
        the first ones of the order, and the turn is the next one's.
        """
        state = self.initial if state is None else state
        self._check_start(state)
        H, filled = self.max_height, self._filled(state.positions)
        slots = list(self.slots())
        edges = [
            Cell(b, t, w)
            for b in range(1, self.depth + 1)
            for t in (0, H + 1)
            for w in range(1, self.width + 1)
        ]  # the floor and the ceiling
        pddl = {c.name: c.pddl for c in self.containers}
        done = sum(n in state.ship for n in self.retrievals)
        ranks = [f"r{k}" for k in range(1, len(self.retrievals) + 2)] if self.retrievals else []

        init: list[Atom] = []
        for c in [*slots, *edges]:
            if c.tier <= H:
                init.append(("below", c.pddl, c.over().pddl))
            if c.tier == H + 1 or (c.tier >= 1 and c not in filled):
                init.append(("free", c.pddl))
        for c in slots:
            init.append(("stack-of", c.pddl, f"b{c.bay}c{c.column}"))
            if c.column < self.width:
                init.append(("right-of", c.pddl, c.right().pddl))
                init += [("covers", c.pddl, f"b{c.bay}c{w}") for w in (c.column, c.column + 1)]
        for name, at in state.placed:
            init.append((f"{self._by_name[name].size.value}-at", pddl[name], at.pddl))
            init.append(("in-port", pddl[name]))
        init += [("on-ship", pddl[n]) for n in state.ship]
        init += [("to-insert", pddl[i.container]) for i in self.inserts]
        init += [("to-return", pddl[n]) for n in self.returns]
        for k, name in enumerate(self.retrievals):
            init.append(("ranked", pddl[name], ranks[k]))
            init.append(("next-rank", ranks[k], ranks[k + 1]))
        if ranks:
            init.append(("turn", ranks[done]))
        if self.restricted:
            init.append(("restricted",))
        functions: dict[FunctionKey, float] = {}
        least: float | None = None
        for src in slots:  # every value defined, the unused diagonal too
            functions[("ship-cost", (src.pddl,))] = self.move_cost(src, None)
            functions[("tier", (src.pddl,))] = src.tier
            for dst in slots:
                cost = functions[("move-cost", (src.pddl, dst.pddl))] = self.move_cost(src, dst)
                if dst != src and (least is None or cost < least):
                    least = cost
        functions[("least-move-cost", ())] = least if least is not None else 0
        for k, rank in enumerate(ranks, start=1):  # the retrieval order, for control rules
            functions[("rank-value", (rank,))] = k

        goal: list[Atom] = []
        for ins in self.inserts:
            name = ins.container
            if ins.at is None:
                goal.append(("in-port", pddl[name]))
            else:
                goal.append((f"{self._by_name[name].size.value}-at", pddl[name], ins.at.pddl))
        goal += [("on-ship", pddl[n]) for n in (*self.returns, *self.retrievals)]

        objects = {
            "small": [c.pddl for c in self.containers if c.size is Size.SMALL],
            "large": [c.pddl for c in self.containers if c.size is Size.LARGE],
            "slot": [c.pddl for c in slots],
            "cell": [c.pddl for c in edges],
            "stack": [
                f"b{b}c{w}" for b in range(1, self.depth + 1) for w in range(1, self.width + 1)
            ],
            "rank": ranks,
        }
        return ProblemData(_pddl_ident(self.name), "port", objects, init, goal, functions)

    def problem_pddl(self, state: PortState | None = None) -> str:
        """The PDDL problem text for ``domains/port.pddl`` (see :meth:`problem`)."""
        return self.problem(state).to_pddl()

    def _check_start(self, state: PortState) -> None:
        where = set(state.positions) | set(state.ship)
        if where != set(self._by_name) or len(where) != len(state.placed) + len(state.ship):
            raise PlanningError("cannot plan from a state that does not hold every container once")
        for _, message in self.state_problems(state):
            raise PlanningError(f"cannot plan from this state: {message}")
        gone = [n in state.ship for n in self.retrievals]
        if gone != sorted(gone, reverse=True):
            raise PlanningError("cannot plan from this state: retrievals left out of order")

    # ---- states as text ------------------------------------------------------------------

    def state_text(self, state: PortState | None = None) -> str:
        """The stacks as side views, bay by bay, top tier first; the ship last.

        The text is valid input for the scenario's ``bays:`` key (``#`` lines are comments).
        """
        state = state or self.initial
        ship = ", ".join(state.ship) if state.ship else "(empty)"
        return f"{self._bays_text(state)}\n# ship: {ship}\n"

    def _bays_text(self, state: PortState) -> str:
        grid = self._filled(state.positions)
        pad = max([1, *(len(n) for n in grid.values())])
        blocks = []
        for b in range(1, self.depth + 1):
            rows = [f"# bay {b}"]
            for t in range(self.max_height, 0, -1):
                tokens = [grid.get(Cell(b, t, w), ".").ljust(pad) for w in range(1, self.width + 1)]
                rows.append(" ".join(tokens).rstrip())
            blocks.append("\n".join(rows) + "\n")
        return "\n".join(blocks)

    # ---- plans: the oracle -------------------------------------------------------------------

    def replay(self, plan: Iterable[tuple[str, Sequence[str]]]) -> tuple[list[PortState], int]:
        """Play a plan of ``(action, args)`` PDDL steps by this module's own rules.

        Returns the states (initial first) and the plan's cost; raises :class:`PlanningError`
        naming the first step that breaks a rule. An oracle for ``domains/port.pddl`` that
        shares no code with it, and the expected world model a monitor compares with.
        """
        by_pddl = {c.pddl: c for c in self.containers}
        states, cost, done = [self.initial], 0, 0  # done: retrievals so far
        positions, ship = dict(self.initial.positions), set(self.initial.ship)
        for i, (action, args) in enumerate(plan, start=1):
            step = f"step {i} ({action} {' '.join(args)})"
            kind = action.split("-")[0]
            c = by_pddl.get(args[0]) if args else None
            if kind not in _KINDS or c is None or c.size.value not in action.split("-"):
                raise PlanningError(f"{step}: not a port action for this container")
            target = self.retrievals[done] if done < len(self.retrievals) else None
            if kind == "aim":
                if not self.restricted or c.name != target:
                    raise PlanningError(f"{step}: '{c.name}' is not the retrieval target")
                states.append(states[-1])
                continue
            src = positions.get(c.name)
            if kind == "insert":
                if c.name not in ship or all(t.container != c.name for t in self.inserts):
                    raise PlanningError(f"{step}: '{c.name}' may not come from the ship")
            elif src is None:
                raise PlanningError(f"{step}: '{c.name}' is not in the port")
            elif any(x.over() in self._filled(positions) for x in c.cells(src)):
                raise PlanningError(f"{step}: '{c.name}' is covered")
            dst: Cell | None = None
            if kind in ("insert", "relocate"):
                index = 1 if kind == "insert" else 2 * c.size.cells + 1  # see domains/port.pddl
                dst = _parse_cell(args[index]) if len(args) > index else None
                if dst is None:
                    raise PlanningError(f"{step}: no destination cell")
            if kind == "return" and c.name not in self.returns:
                raise PlanningError(f"{step}: '{c.name}' may not go to the ship")
            if kind == "retrieve" and c.name != target:
                raise PlanningError(
                    f"{step}: '{c.name}' is retrieved out of order (next: {target})"
                )
            if kind == "relocate" and self.restricted:
                self._check_restricted(step, c, src, dst, positions, target)
            positions.pop(c.name, None)
            ship.discard(c.name)
            if dst is None:
                ship.add(c.name)
                done += 1 if kind == "retrieve" else 0
            else:
                positions[c.name] = dst
            state = PortState.make(positions, ship)
            for _, message in self.state_problems(state):
                raise PlanningError(f"{step}: {message}")
            cost += self.move_cost(src, dst)
            states.append(state)
        return states, cost

    def _filled(self, positions: Mapping[str, Cell]) -> dict[Cell, str]:
        return {x: n for n, a in positions.items() for x in self._by_name[n].cells(a)}

    def _check_restricted(
        self,
        step: str,
        c: Container,
        src: Cell | None,
        dst: Cell | None,
        positions: Mapping[str, Cell],
        target: str | None,
    ) -> None:
        if target is None or src is None or dst is None or c.name == target:
            raise PlanningError(f"{step}: restricted: only containers above the target move")
        t_anchor = positions[target]
        t_stacks = {(x.bay, x.column) for x in self._by_name[target].cells(t_anchor)}
        if not t_stacks & {(x.bay, x.column) for x in c.cells(src)}:
            raise PlanningError(f"{step}: restricted: '{c.name}' is not above target '{target}'")
        if t_stacks & {(x.bay, x.column) for x in c.cells(dst)}:
            raise PlanningError(f"{step}: restricted: '{c.name}' must go to another stack")

    def goal_reached(self, state: PortState) -> bool:
        positions, ship = state.positions, set(state.ship)
        for ins in self.inserts:
            at = positions.get(ins.container)
            if at is None or (ins.at is not None and at != ins.at):
                return False
        return all(n in ship for n in (*self.returns, *self.retrievals))


_KINDS = ("insert", "relocate", "return", "retrieve", "aim")  # the actions of domains/port.pddl


def _parse_cell(token: str) -> Cell | None:
    m = _CELL_RE.match(token)
    return Cell(int(m[1]), int(m[2]), int(m[3])) if m else None


def _where(cell: Cell) -> str:
    return f"bay {cell.bay} tier {cell.tier} column {cell.column}"


def _pddl_ident(name: str) -> str:
    ident = re.sub(r"[^a-z0-9_-]+", "-", name.lower()).strip("-")
    return ident if ident[:1].isalpha() else f"port-{ident}"


# ---- YAML ------------------------------------------------------------------------------------

PORT_KEYS = frozenset(
    {
        "domain", "name", "cost", "cell_size", "depth", "width", "max_height", "relocations",
        "ship_at", "containers", "ship", "bays", "insert", "return", "retrieve",
        "events",  # disturbances for vgp run, read by vgp.replan.disturb
    }
)  # fmt: skip


class _Locator:
    """Positions of nested YAML items, which :class:`YamlDoc` keeps only for top-level keys."""

    def __init__(self, doc: YamlDoc) -> None:
        self.doc = doc
        self.items: dict[str, list[tuple[int, int]]] = {}
        root = doc.node
        if not isinstance(root, yaml.MappingNode):
            return
        for key, value in root.value:
            if isinstance(value, yaml.SequenceNode):
                marks = [n.start_mark for n in value.value]
            elif isinstance(value, yaml.MappingNode):
                marks = [k.start_mark for k, _ in value.value]
            else:
                continue
            self.items[str(key.value)] = [(m.line + 1, m.column + 1) for m in marks]

    def error(self, key: str | None, index: int | None, message: str) -> InputError:
        items = self.items.get(key or "", [])
        if index is not None and 0 <= index < len(items):
            return InputError(message, self.doc.path, *items[index])
        return self.doc.error(key, message)


def load_port(doc: YamlDoc) -> PortScenario:
    """Read a port scenario; every bad input is an :class:`InputError` at its file:line.

    Keys (``problems/port/small.yaml`` shows them all): ``cost`` (travel | relocations),
    ``cell_size`` [m], ``depth``/``width``/``max_height`` (bays, columns, tiers),
    ``relocations`` (free | restricted, default free), ``ship_at`` ([bay, tier, column],
    default [0, 1, 1]), ``containers`` (name: small | large), ``ship`` (names on the ship),
    ``bays`` (a text block: one side view per bay, top tier first, bays parted by a blank line,
    ``.`` an empty cell, a large container written in both its cells, ``#`` comments),
    ``insert`` (names, or ``{container: NAME, at: [bay, tier, column]}``), ``return``
    (names) and ``retrieve`` (names, in order); ``domain: port`` and ``name`` optional.
    """
    where = _Locator(doc)
    for top in doc.data:
        if top not in PORT_KEYS:
            raise doc.error(str(top), f"unknown key '{top}' (expected one of {sorted(PORT_KEYS)})")
    if doc.get("domain", "port") != "port":
        raise doc.error("domain", f"not a port scenario: domain is '{doc.get('domain')}'")
    cost = _choice(doc, "cost", [m.value for m in CostModel], None)
    relocations = _choice(doc, "relocations", ["free", "restricted"], "free")
    dims = {k: _positive_int(doc, k) for k in ("depth", "width", "max_height")}
    cell_size = doc.positive_number("cell_size", MAX_CELL_SIZE, "metres")

    declared = doc.require("containers")
    if not isinstance(declared, dict) or not declared:
        raise doc.error("containers", "containers must map each name to small or large")
    containers = []
    for i, (name, size) in enumerate(declared.items()):
        if not isinstance(name, str):
            raise where.error("containers", i, f"container name {name!r} must be text: quote it")
        if size not in (Size.SMALL.value, Size.LARGE.value):
            raise where.error("containers", i, f"container '{name}': size must be small or large")
        containers.append(Container(name, Size(size)))
    sizes = {c.name: c.size for c in containers}

    ship = _names(doc, where, "ship")
    positions, lines = _parse_bays(doc, sizes, dims["depth"], dims["width"], dims["max_height"])
    inserts = []
    for i, item in enumerate(_as_list(doc, "insert")):
        if isinstance(item, dict):
            unknown = sorted(map(str, set(item) - {"container", "at"}))
            if unknown or "container" not in item:
                problem = f"unknown key '{unknown[0]}'" if unknown else "no 'container'"
                raise where.error("insert", i, f"insert: {problem} in "
                                  "{container: NAME, at: [bay, tier, column]}")
            name, at = item["container"], _cell(where, "insert", i, item.get("at"))
        else:
            name, at = item, None
        if not isinstance(name, str):
            raise where.error(
                "insert", i, "insert: expected a name or {container: NAME, at: [bay, tier, column]}"
            )
        inserts.append(Insert(name, at))
    ship_at = _cell(where, "ship_at", None, doc.get("ship_at"))
    scn = PortScenario(
        name=str(doc.get("name", doc.path.stem)),
        cost=CostModel(cost),
        cell_size=cell_size,
        containers=tuple(containers),
        initial=PortState.make(positions, ship),
        inserts=tuple(inserts),
        returns=tuple(_names(doc, where, "return")),
        retrievals=tuple(_names(doc, where, "retrieve")),
        restricted=relocations == "restricted",
        ship_at=_SHIP_AT if ship_at is None else ship_at,
        path=doc.path,
        check=False,
        **dims,
    )
    for key, subject, message in scn.problems():
        if key == "bays" and subject in lines:
            raise doc.error("bays", message, lines[subject])
        listed: Sequence[str] = {
            "containers": [c.name for c in containers],
            "ship": ship,
            "insert": [t.container for t in inserts],
            "return": scn.returns,
            "retrieve": scn.retrievals,
        }.get(key or "", [])
        index = listed.index(subject) if subject in listed else None
        raise where.error(key, index, message)
    return scn


def _choice(doc: YamlDoc, key: str, allowed: list[str], default: str | None) -> str:
    value = doc.require(key) if default is None else doc.get(key, default)
    if value not in allowed:
        raise doc.error(key, f"{key} must be one of {', '.join(allowed)}, not {value!r}")
    return str(value)


def _positive_int(doc: YamlDoc, key: str) -> int:
    value = doc.require(key)
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise doc.error(key, f"{key} must be a positive whole number, not {value!r}")
    return value


def _as_list(doc: YamlDoc, key: str) -> list[Any]:
    value = doc.get(key, [])
    if isinstance(value, str):
        return [value]
    if not isinstance(value, list):
        raise doc.error(key, f"{key} must be a list of container names")
    return value


def _names(doc: YamlDoc, where: _Locator, key: str) -> list[str]:
    names = _as_list(doc, key)
    for i, name in enumerate(names):
        if not isinstance(name, str):
            raise where.error(key, i, f"{key}: expected a container name, not {name!r} (quote it)")
    return names


def _cell(where: _Locator, key: str, index: int | None, value: Any) -> Cell | None:
    if value is None:
        return None
    if not (
        isinstance(value, list)
        and len(value) == 3
        and all(isinstance(v, int) and not isinstance(v, bool) for v in value)
    ):
        raise where.error(key, index, f"{key}: a cell is [bay, tier, column], not {value!r}")
    return Cell(*value)


def _parse_bays(
    doc: YamlDoc, sizes: Mapping[str, Size], depth: int, width: int, max_height: int
) -> tuple[dict[str, Cell], dict[str, int]]:
    """Side views, one paragraph per bay, top tier first; ``.`` is an empty cell.

    Returns each container's (left) cell and the line offset of its first cell in ``bays``.
    """
    text = doc.get("bays", "")
    if not isinstance(text, str):
        raise doc.error("bays", "bays must be a block of text: 'bays: |' then one row per tier")
    first = 1 if "\n" in text else 0  # a block scalar's text starts on the line after '|'
    bays: list[list[tuple[int, list[str]]]] = [[]]
    for offset, raw in enumerate(text.split("\n"), start=first):
        if not raw.strip():
            if bays[-1]:
                bays.append([])
        elif raw.split("#", 1)[0].strip():
            bays[-1].append((offset, raw.split("#", 1)[0].split()))
    bays = [b for b in bays if b]
    if bays and len(bays) != depth:
        raise doc.error("bays", f"{len(bays)} bays drawn, depth is {depth} (blank lines part bays)")
    cells: dict[str, list[Cell]] = {}
    lines: dict[str, int] = {}
    for b, rows in enumerate(bays, start=1):
        if len(rows) > max_height:
            raise doc.error(
                "bays", f"bay {b} has {len(rows)} tiers, max_height is {max_height}", rows[0][0]
            )
        for t, (offset, tokens) in zip(range(len(rows), 0, -1), rows, strict=True):
            if len(tokens) != width:
                raise doc.error(
                    "bays",
                    f"ragged bay {b}: {len(tokens)} cells in a row, width is {width}",
                    offset,
                )
            for w, token in enumerate(tokens, start=1):
                if token == ".":
                    continue
                if token not in sizes:
                    raise doc.error(
                        "bays", f"unknown container '{token}' (declare it under containers)", offset
                    )
                cells.setdefault(token, []).append(Cell(b, t, w))
                lines.setdefault(token, offset)
    positions = {}
    for name, filled in cells.items():
        size, anchor = sizes[name], filled[0]
        if filled != list(Container(name, size).cells(anchor)):
            shape = "two neighbouring cells of one tier" if size is Size.LARGE else "one cell"
            drawn = f"not {len(filled)}" if len(filled) != size.cells else "not these"
            message = f"{size.value} container '{name}' must fill {shape}, {drawn}"
            raise doc.error("bays", message, lines[name])
        positions[name] = anchor
    return positions, lines


def _yaml_str(text: str) -> str:
    """``text`` as a YAML scalar, quoted when YAML would read it as something else."""
    return text if yaml.safe_load(text) == text else f'"{text}"'


def _check_writable(depth: int, width: int, max_height: int, path: Path | None = None) -> None:
    """Refuse a port whose scenario file would be larger than vgp reads back."""
    # the side views hold a row per tier and bay, at least a character and a space per cell
    nbytes = depth * max_height * (2 * width + 3)
    if nbytes > MAX_INPUT_BYTES:
        raise InputError(f"a port of {depth:,} bays x {max_height:,} tiers x {width:,} "
                         f"columns takes at least {nbytes:,} bytes to write, more than the "
                         f"{MAX_INPUT_BYTES:,} a scenario file may have", path)


def port_scenario_to_yaml(scenario: PortScenario, comment: str = "") -> str:
    """The scenario in the format :func:`load_port` reads (a round trip gives it back); an
    :class:`InputError` where that text would be larger than vgp reads back."""
    s = scenario
    _check_writable(s.depth, s.width, s.max_height, s.path)

    def names(items: Iterable[str]) -> str:
        return f"[{', '.join(_yaml_str(n) for n in items)}]"

    def line(text: str, note: str) -> str:
        return f"{text:<23} # {note}"

    at = s.ship_at
    out = [f"# {text}".rstrip() for text in comment.splitlines()]
    out += [
        "domain: port",
        f"name: {_yaml_str(s.name)}",
        line(f"cost: {s.cost.value}", "travel (arm travel, mm) | relocations"),
        line(f"cell_size: {s.cell_size}", "[m] edge of a cell"),
        line(f"depth: {s.depth}", "bays"),
        line(f"width: {s.width}", "columns"),
        line(f"max_height: {s.max_height}", "tiers"),
        line(f"relocations: {'restricted' if s.restricted else 'free'}", "free | restricted"),
        line(f"ship_at: [{at.bay}, {at.tier}, {at.column}]", "[bay, tier, column]"),
        line("containers:", "name: small | large"),
        *(f"  {_yaml_str(c.name)}: {c.size.value}" for c in s.containers),
        f"ship: {names(s.initial.ship)}",
        line("bays: |", "side views, top tier first; . is an empty cell"),
        *(f"  {text}".rstrip() for text in s._bays_text(s.initial).splitlines()),
    ]
    if s.inserts:
        out.append("insert:")
        for ins in s.inserts:
            if ins.at is None:
                out.append(f"  - {_yaml_str(ins.container)}")
            else:
                cell = f"[{ins.at.bay}, {ins.at.tier}, {ins.at.column}]"
                out.append(f"  - {{container: {_yaml_str(ins.container)}, at: {cell}}}")
    if s.returns:
        out.append(f"return: {names(s.returns)}")
    if s.retrievals:
        out.append(line(f"retrieve: {names(s.retrievals)}", "in this order"))
    return "\n".join(out) + "\n"


# ---- random scenarios ------------------------------------------------------------------------


def generate_port(
    seed: int,
    *,
    depth: int = 2,
    width: int = 4,
    max_height: int = 3,
    in_port: int = 6,
    on_ship: int = 2,
    large: int = 1,
    returns: int = 1,
    retrievals: int = 2,
    cost: CostModel = CostModel.TRAVEL,
    cell_size: float = 0.1,
    restricted: bool = False,
    name: str | None = None,
) -> PortScenario:
    """A random scenario, the same for the same arguments.

    Containers are stacked on random valid tops, ``large`` of them (chosen at random) large;
    every ship container is to be inserted, ``returns`` and then ``retrievals`` port
    containers, picked at random, go back (retrievals in a random order).
    """
    rng = random.Random(seed)
    n = in_port + on_ship
    if min(in_port, on_ship, large, returns, retrievals) < 0:
        raise InputError("generate_port: counts must not be negative")
    if min(depth, width, max_height) < 1:
        raise InputError("generate_port: depth, width and max_height must be at least 1")
    # checked before anything is built, so that absurd sizes cost nothing
    _check_writable(depth, width, max_height)
    if n > depth * width * max_height:
        raise InputError(f"generate_port: {n:,} containers do not fit a port of {depth} bays x "
                         f"{max_height:,} tiers x {width} columns")
    if large > n or returns + retrievals > in_port:
        raise InputError(
            f"generate_port: {large} large of {n} containers, {returns} returns and "
            f"{retrievals} retrievals of {in_port} in the port do not add up"
        )
    size = f"a port of {depth} bays x {max_height} tiers x {width} columns"
    labels = [_label(i) for i in range(n)]
    big = set(rng.sample(labels, large))
    containers = tuple(Container(x, Size.LARGE if x in big else Size.SMALL) for x in labels)
    heights = {(b, w): 0 for b in range(1, depth + 1) for w in range(1, width + 1)}
    positions: dict[str, Cell] = {}
    for c in containers[:in_port]:
        tops = [
            Cell(b, h + 1, w)
            for (b, w), h in heights.items()
            if h < max_height and (c.size is Size.SMALL or heights.get((b, w + 1)) == h)
        ]
        if not tops:
            raise InputError(f"generate_port: {in_port} containers do not fit {size}")
        anchor = rng.choice(tops)
        positions[c.name] = anchor
        for cell in c.cells(anchor):
            heights[(cell.bay, cell.column)] += 1
    free = depth * width * max_height - sum(heights.values())
    if sum(c.size.cells for c in containers[in_port:]) > free:
        raise InputError(f"generate_port: the ship's containers do not fit {size} too")
    leaving = rng.sample(labels[:in_port], returns + retrievals)
    return PortScenario(
        name=name or f"port-{seed}",
        depth=depth,
        width=width,
        max_height=max_height,
        cell_size=cell_size,
        cost=cost,
        containers=containers,
        initial=PortState.make(positions, labels[in_port:]),
        inserts=tuple(Insert(x) for x in labels[in_port:]),
        returns=tuple(leaving[:returns]),
        retrievals=tuple(leaving[returns:]),
        restricted=restricted,
    )


def _label(i: int) -> str:
    """A, B, ..., Z, A1, B1, ...: the paper labels its containers with letters."""
    letter = chr(ord("A") + i % 26)
    return letter if i < 26 else f"{letter}{i // 26}"
