"""Disturbances: the world changing behind the plan's back, scheduled or random, for every world.

A :class:`Disturbance` is plain data — a ``kind`` and its fields — due before an executed step
(``at_step`` counts executed steps from 0, across replans). :func:`resolve` turns one into
concrete :class:`Move` s (which block or container from which cell to which) against a state
with a seeded ``random.Random``, so the symbolic world and the simulated one do the same thing
to the same state. Kinds:

- mixed pieces: ``mix: N`` (N blocks on the board land in N cells drawn among theirs and the
  empty ones), ``move: [r, c]`` (that block, to ``to: [r, c]`` or a random empty cell),
  ``swap: [r, c]`` with ``to: [r, c]`` (two blocks change places);
- port: ``misplace: NAME`` (an uncovered container put down elsewhere, at ``to: [bay, tier,
  column]`` or a random valid place; ``misplace: null`` picks the container at random);
- both: ``drift: RATE`` (joint encoder drift, standard deviation [rad/s]: the simulation only;
  the symbolic world notes it and does nothing).

Every kind keeps the goal reachable: blocks and containers stay on the board or in the port,
letter counts are unchanged, nothing is held, nothing floats. A disturbance that cannot happen
in the state it meets (a ``move`` from an empty cell) is skipped with a note.

Scenario files schedule them under a top-level ``events:`` list, e.g.::

    events:
      - {at_step: 3, mix: 4}
      - {at_step: 0, drift: 0.002}

``--events RATE`` adds, before every step and with probability RATE, a random disturbance
drawn from a generator seeded by (seed, step): the same steps get the same draws whatever
the policy did before, which is what makes policies comparable.
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from vgp.errors import InputError, PlanningError
from vgp.model.mixed_pieces import Grid, MixedPiecesScenario, cell_name, grid_cells
from vgp.model.port import Cell as PortCell
from vgp.model.port import PortScenario, PortState
from vgp.model.yamlio import load_yaml
from vgp.replan.world import MixedState, State

MIXED_KINDS = ("mix", "move", "swap")
PORT_KINDS = ("misplace",)
KINDS = (*MIXED_KINDS, *PORT_KINDS, "drift")
# Random kinds and their weights per domain (mix draws 2 to 4 blocks).
_RANDOM_KINDS = {"mixed_pieces": (("move", 0.4), ("swap", 0.3), ("mix", 0.3)),
                 "port": (("misplace", 1.0),)}

CellT = tuple[int, ...]


@dataclass(frozen=True)
class Disturbance:
    """One disturbance due before executed step ``at_step``; fields by ``kind`` (module doc)."""

    at_step: int
    kind: str
    count: int = 0  # mix: how many blocks
    label: str | None = None  # misplace: the container (None: any)
    cell: CellT | None = None  # move, swap: the block's cell
    to: CellT | None = None  # move, misplace: destination; swap: the other block's cell
    rate: float = 0.0  # drift: standard deviation of each joint's drift rate [rad/s]
    origin: str = "scheduled"  # scheduled | random
    where: str = ""  # file:line:col of a scheduled one

    def describe(self) -> str:
        bits = {"mix": f"mix {self.count}", "drift": f"drift {self.rate:g} rad/s",
                "move": f"move {_fmt(self.cell)} to {_fmt(self.to)}",
                "swap": f"swap {_fmt(self.cell)} with {_fmt(self.to)}",
                "misplace": f"misplace {self.label or 'any'} to {_fmt(self.to)}"}
        return f"{self.origin} {bits.get(self.kind, self.kind)} before step {self.at_step}"


def _fmt(cell: CellT | None) -> str:
    return "random" if cell is None else "[" + ", ".join(str(v) for v in cell) + "]"


@dataclass(frozen=True)
class Move:
    """``label`` (a letter or a container) taken from ``src`` and put at ``dst``."""

    label: str
    src: CellT
    dst: CellT


@dataclass(frozen=True)
class Resolved:
    """A disturbance made concrete. ``moves`` happen at once: every block lifted from its
    ``src`` first, then put down at its ``dst``."""

    disturbance: Disturbance
    moves: tuple[Move, ...]
    note: str


class Schedule:
    """The scheduled disturbances of a scenario plus the random ones of ``--events RATE``."""

    def __init__(self, domain: str, scheduled: Sequence[Disturbance] = (), rate: float = 0.0,
                 seed: int = 0) -> None:
        if not 0.0 <= rate <= 1.0:
            raise InputError(f"--events must be a probability in [0, 1], not {rate}")
        self.domain = domain
        self.scheduled = tuple(scheduled)
        self.rate = rate
        self.seed = seed

    def due(self, step: int) -> list[Disturbance]:
        out = [d for d in self.scheduled if d.at_step == step]
        if self.rate > 0:
            rng = random.Random(f"vgp-events:{self.seed}:{step}")
            if rng.random() < self.rate:
                kinds = _RANDOM_KINDS.get(self.domain, ())
                if kinds:
                    kind = rng.choices([k for k, _ in kinds], [w for _, w in kinds])[0]
                    count = rng.randint(2, 4) if kind == "mix" else 0
                    out.append(Disturbance(step, kind, count=count, origin="random"))
        return out

    def rng(self, step: int, index: int) -> random.Random:
        """The generator that resolves the ``index``-th disturbance due at ``step``."""
        return random.Random(f"vgp-resolve:{self.seed}:{step}:{index}")

    @property
    def drift(self) -> float:
        """The largest drift rate scheduled (the simulation starts its drift with it)."""
        return max((d.rate for d in self.scheduled if d.kind == "drift"), default=0.0)


# ---- resolving and applying ------------------------------------------------------------------


def resolve(d: Disturbance, scenario: Any, state: State, rng: random.Random) -> Resolved:
    """The concrete moves of ``d`` in ``state`` (empty, with a note, when it cannot happen)."""
    if d.kind == "drift":
        return Resolved(d, (), f"drift {d.rate:g} rad/s (acts in simulation only)")
    if isinstance(state, MixedState) and isinstance(scenario, MixedPiecesScenario):
        moves, note = _resolve_mixed(d, scenario, state, rng)
    elif isinstance(state, PortState) and isinstance(scenario, PortScenario):
        moves, note = _resolve_port(d, scenario, state, rng)
    else:
        raise PlanningError(f"a {d.kind} disturbance does not apply to this domain")
    return Resolved(d, tuple(moves), note)


def mixed_grid(scenario: MixedPiecesScenario, grid: Grid, count: int, seed: int) -> Grid:
    """``grid`` after a ``mix: count`` disturbance drawn with ``seed`` (benchmarks and tests
    start replans from such boards)."""
    state = MixedState(grid, scenario.arm)
    done = resolve(Disturbance(0, "mix", count=count), scenario, state,
                   random.Random(seed))
    out = apply_moves(state, done.moves)
    assert isinstance(out, MixedState)
    return out.grid


def _resolve_mixed(d: Disturbance, sc: MixedPiecesScenario, s: MixedState, rng: random.Random
                   ) -> tuple[list[Move], str]:
    blocks = sorted(grid_cells(s.grid))
    occupied = {c: t for c, t in blocks}
    empty = [c for c in sc.cells() if c not in occupied]
    if d.kind == "move":
        src = d.cell if d.cell is not None else (rng.choice(blocks)[0] if blocks else None)
        if src is None or (src[0], src[1]) not in occupied:
            return [], f"move skipped: no block in {_fmt(d.cell)}"
        letter = occupied[(src[0], src[1])]
        if d.to is not None:
            if (d.to[0], d.to[1]) in occupied:
                return [], f"move skipped: {_fmt(d.to)} is occupied"
            dst: CellT = d.to
        elif empty:
            dst = rng.choice(empty)
        else:
            return [], "move skipped: no empty cell"
        return [Move(letter, src, dst)], \
            f"{letter} moved from {cell_name(_rc(src))} to {cell_name(_rc(dst))}"
    if d.kind == "swap":
        if d.cell is not None and d.to is not None:
            a, b = _rc(d.cell), _rc(d.to)
            if a not in occupied or b not in occupied:
                return [], "swap skipped: a cell is empty"
        else:
            pairs = [(x, y) for i, (x, tx) in enumerate(blocks) for y, ty in blocks[i + 1:]
                     if tx != ty]
            if not pairs:
                return [], "swap skipped: no two blocks with different letters"
            a, b = rng.choice(pairs)
        la, lb = occupied[a], occupied[b]
        return [Move(la, a, b), Move(lb, b, a)], \
            f"{la} at {cell_name(a)} swapped with {lb} at {cell_name(b)}"
    if d.kind == "mix":
        chosen = rng.sample(blocks, min(d.count, len(blocks)))
        pool = sorted({c for c, _ in chosen} | set(empty))
        dsts = rng.sample(pool, len(chosen))
        moves = [Move(t, c, dst) for (c, t), dst in zip(chosen, dsts, strict=True) if c != dst]
        what = ", ".join(f"{m.label} {cell_name(_rc(m.src))}->{cell_name(_rc(m.dst))}"
                         for m in moves)
        # Every block drawn is named: one that landed where it was stayed put.
        stayed = ", ".join(f"{t} at {cell_name(_rc(c))}" for (c, t), dst in
                           zip(chosen, dsts, strict=True) if c == dst)
        stayed = f"; stayed: {stayed}" if stayed else ""
        return moves, f"{len(chosen)} blocks mixed: {what or 'none moved'}{stayed}"
    raise PlanningError(f"a {d.kind} disturbance does not apply to mixed pieces")


def _rc(cell: CellT) -> tuple[int, int]:
    return cell[0], cell[1]


def misplace_options(sc: PortScenario, s: PortState, name: str) -> list[PortCell]:
    """Every cell where ``name`` may be put down instead of where it is (it must be uncovered:
    lifting a covered one leaves the container above floating, which the check rejects)."""
    positions = s.positions
    src = positions.get(name)
    if src is None:
        return []
    out = []
    for anchor in sc.slots():
        if anchor == src:
            continue
        trial = PortState.make({**positions, name: anchor}, s.ship)
        if next(iter(sc.state_problems(trial)), None) is None:
            out.append(anchor)
    return out


def _resolve_port(d: Disturbance, sc: PortScenario, s: PortState, rng: random.Random
                  ) -> tuple[list[Move], str]:
    if d.kind != "misplace":
        raise PlanningError(f"a {d.kind} disturbance does not apply to the port")
    positions = s.positions
    if d.label is not None:
        if d.label not in positions:
            return [], f"misplace skipped: {d.label} is not in the port"
        names = [d.label]
    else:
        names = [n for n in sorted(positions) if misplace_options(sc, s, n)]
        if not names:
            return [], "misplace skipped: no container can move"
        names = [rng.choice(names)]
    name = names[0]
    options = misplace_options(sc, s, name)
    if d.to is not None:
        dst = PortCell(*d.to)
        if dst not in options:
            why = "it is covered" if not options else f"{_fmt(d.to)} is not a valid place"
            return [], f"misplace {name} skipped: {why}"
    elif options:
        dst = rng.choice(options)
    else:
        return [], f"misplace {name} skipped: it is covered or has nowhere to go"
    src = positions[name]
    return [Move(name, tuple(src), tuple(dst))], \
        f"{name} misplaced from {src.pddl} to {dst.pddl}"


def apply_moves(state: State, moves: Sequence[Move]) -> State:
    """``state`` after ``moves`` (all at once)."""
    if not moves:
        return state
    if isinstance(state, MixedState):
        grid = [list(row) for row in state.grid]
        for m in moves:
            grid[m.src[0]][m.src[1]] = None
        for m in moves:
            grid[m.dst[0]][m.dst[1]] = m.label
        return MixedState(tuple(tuple(r) for r in grid), state.arm, state.held)
    positions = state.positions
    for m in moves:
        positions[m.label] = PortCell(*m.dst)
    return PortState.make(positions, state.ship)


# ---- parsing the scenario's events -----------------------------------------------------------


class _Marks:
    """Positions of the ``events`` items, their keys and their values (1-based line, col)."""

    def __init__(self, root: yaml.Node | None) -> None:
        self.items: list[tuple[int, int]] = []
        self.keys: list[dict[str, tuple[int, int]]] = []  # "key" -> its value, "key:" -> it
        if not isinstance(root, yaml.MappingNode):
            return
        for key, value in root.value:
            if key.value != "events" or not isinstance(value, yaml.SequenceNode):
                continue
            for item in value.value:
                m = item.start_mark
                self.items.append((m.line + 1, m.column + 1))
                keys = {}
                if isinstance(item, yaml.MappingNode):
                    for k, v in item.value:
                        keys[str(k.value)] = (v.start_mark.line + 1, v.start_mark.column + 1)
                        keys[f"{k.value}:"] = (k.start_mark.line + 1, k.start_mark.column + 1)
                self.keys.append(keys)


def load_events(path: str | Path, scenario: Any) -> list[Disturbance]:
    """The ``events:`` of a scenario file (empty when it has none), checked against the
    scenario; bad input is an :class:`InputError` at its file:line:col."""
    doc = load_yaml(path)
    raw = doc.get("events")
    if raw is None:
        return []
    if not isinstance(raw, list):
        raise doc.error("events", "events must be a list of {at_step: N, KIND: ...} items")
    marks = _Marks(doc.node)
    domain = getattr(scenario, "domain", "")
    out = []
    for i, item in enumerate(raw):
        item_pos = marks.items[i] if i < len(marks.items) else doc.position("events")
        key_pos = marks.keys[i] if i < len(marks.keys) else {}

        def error(message: str, key: str | None = None, _ip: tuple[int, int] = item_pos,
                  _kp: dict[str, tuple[int, int]] = key_pos) -> InputError:
            line, col = _kp.get(key, _ip) if key else _ip
            return InputError(message, doc.path, line, col)

        out.append(_parse_event(item, domain, scenario, error, f"{doc.path}:{item_pos[0]}"))
    return out


def _parse_event(item: Any, domain: str, scenario: Any, error: Any, where: str) -> Disturbance:
    if not isinstance(item, dict):
        raise error("an event is a mapping like {at_step: 3, mix: 4}")
    for key in item:
        if key not in (*KINDS, "at_step", "to"):
            raise error(f"unknown event key '{key}' (expected at_step, to and one of "
                        f"{', '.join(KINDS)})", f"{key}:")
    if "at_step" not in item:
        raise error("an event needs 'at_step' (executed steps before it happens, from 0)")
    step = item["at_step"]
    if isinstance(step, bool) or not isinstance(step, int) or step < 0:
        raise error(f"at_step must be a whole number >= 0, not {step!r}", "at_step")
    kinds = [k for k in KINDS if k in item]
    if len(kinds) != 1:
        raise error(f"an event has exactly one kind of {', '.join(KINDS)}, not "
                    f"{len(kinds)}")
    kind = kinds[0]
    allowed = {"mixed_pieces": (*MIXED_KINDS, "drift"), "port": (*PORT_KINDS, "drift")}
    if kind not in allowed.get(domain, KINDS):
        raise error(f"'{kind}' is not a {domain} event (use "
                    f"{', '.join(allowed.get(domain, KINDS))})", kind)
    value = item[kind]
    if "to" in item and kind not in ("move", "swap", "misplace"):
        raise error(f"'to' does not go with '{kind}'", "to")
    if kind == "drift":
        if isinstance(value, bool) or not isinstance(value, int | float) or value < 0:
            raise error(f"drift must be a rate >= 0 [rad/s], not {value!r}", kind)
        return Disturbance(step, kind, rate=float(value), where=where)
    if kind == "mix":
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise error(f"mix must be a number of blocks >= 1, not {value!r}", kind)
        return Disturbance(step, kind, count=value, where=where)
    if kind in ("move", "swap"):
        cell = _cell(value, 2, scenario, error, kind)
        to = _cell(item.get("to"), 2, scenario, error, "to")
        if kind == "swap" and to is None:
            raise error("swap needs 'to': the other block's [row, col]", kind)
        return Disturbance(step, kind, cell=cell, to=to, where=where)
    # misplace
    if value is not None:
        names = [c.name for c in scenario.containers]
        if not isinstance(value, str) or value not in names:
            raise error(f"misplace: unknown container {value!r} (containers: "
                        f"{', '.join(names)})", kind)
    to = _cell(item.get("to"), 3, scenario, error, "to")
    return Disturbance(step, kind, label=value, to=to, where=where)


def _cell(value: Any, n: int, scenario: Any, error: Any, key: str) -> CellT | None:
    if value is None:
        return None
    shape = "[row, col]" if n == 2 else "[bay, tier, column]"
    if not (isinstance(value, list) and len(value) == n
            and all(isinstance(v, int) and not isinstance(v, bool) for v in value)):
        raise error(f"{key}: a cell is {shape}, not {value!r}", key)
    if isinstance(scenario, MixedPiecesScenario):
        r, c = value
        if not (0 <= r < scenario.rows and 0 <= c < scenario.cols):
            raise error(f"{key}: cell {value} is outside the {scenario.rows}x{scenario.cols} "
                        "board", key)
    elif isinstance(scenario, PortScenario):
        b, t, c = value
        if not (1 <= b <= scenario.depth and 1 <= t <= scenario.max_height
                and 1 <= c <= scenario.width):
            raise error(f"{key}: cell {value} is outside the port ({scenario.depth} bays, "
                        f"{scenario.max_height} tiers, {scenario.width} columns)", key)
    return tuple(value)
