"""An oracle apart from the planner: replay an IPC plan on a scenario read from its YAML directly.

It imports nothing of vgp: the scenario's rules are written again here from docs/scenarios.md
and the domains' comments (support per cell, the ceiling above the top tier, retrievals in
order, restricted relocations only off the next retrieval's stacks, costs as arm travel in mm
or as relocations), so a planner bug and a model bug are not the same bug twice.
``check(yaml_text, plan)`` returns the plan's cost, or raises :class:`Rejected` with the first
step that breaks a rule.
"""

from __future__ import annotations

import math
import re
from collections import Counter
from collections.abc import Sequence
from typing import Any

import yaml

Step = tuple[str, list[str]]
Cell3 = tuple[int, int, int]  # (bay, tier, column), 1-based; tier 0 is the floor


class Rejected(Exception):
    """The plan breaks a rule of the scenario (or does not reach its goal)."""


def parse_plan(lines: Sequence[str]) -> list[Step]:
    """``["(pick a c-0-0)", ...]`` -> ``[("pick", ["a", "c-0-0"]), ...]`` (lower case)."""
    steps = []
    for line in lines:
        body = line.split(";", 1)[0].strip()
        if not body:
            continue
        if not (body.startswith("(") and body.endswith(")")):
            raise Rejected(f"not a plan step: {line!r}")
        name, *args = body[1:-1].lower().split()
        steps.append((name, args))
    return steps


def check(yaml_text: str, plan: Sequence[str]) -> int:
    doc = yaml.safe_load(yaml_text)
    steps = parse_plan(plan)
    if doc["domain"] == "mixed_pieces":
        return _mixed_pieces(doc, steps)
    if doc["domain"] == "port":
        return _port(doc, steps)
    raise Rejected(f"unknown domain {doc['domain']!r}")


# ---- mixed pieces ------------------------------------------------------------------------


def _board(text: str) -> list[list[str | None]]:
    rows = [line.split() for line in text.splitlines() if line.strip()]
    return [[None if t == "." else t.upper() for t in row] for row in rows]


def _mixed_pieces(doc: dict[str, Any], steps: list[Step]) -> int:
    board = _board(doc["initial"])
    goal = _board(doc["goal"])
    size = float(doc.get("cell_size", 0.05))
    arm = tuple(doc.get("arm", [0, 0]))
    rows, cols = len(board), len(board[0])
    held: str | None = None
    cost = 0

    def cell(name: str) -> tuple[int, int]:
        m = re.fullmatch(r"c-(\d+)-(\d+)", name)
        if not m or not (int(m[1]) < rows and int(m[2]) < cols):
            raise Rejected(f"{name}: not a cell of the {rows}x{cols} board")
        return int(m[1]), int(m[2])

    for i, (name, args) in enumerate(steps, start=1):
        where = f"step {i} ({name} {' '.join(args)})"
        if name == "move-arm" and len(args) == 2:
            a, b = cell(args[0]), cell(args[1])
            if a != arm or a == b:
                raise Rejected(f"{where}: the arm is at {arm}")
            cost += round(1000 * size * math.hypot(a[0] - b[0], a[1] - b[1]))
            arm = b
        elif name in ("pick", "place") and len(args) == 2:
            letter, (r, c) = args[0].upper(), cell(args[1])
            if (r, c) != arm:
                raise Rejected(f"{where}: the arm is at {arm}")
            if name == "pick":
                if held is not None or board[r][c] != letter:
                    raise Rejected(f"{where}: holding {held}, cell holds {board[r][c]}")
                board[r][c], held = None, letter
            else:
                if held != letter or board[r][c] is not None:
                    raise Rejected(f"{where}: holding {held}, cell holds {board[r][c]}")
                board[r][c], held = letter, None
        else:
            raise Rejected(f"{where}: no such action")
    missing = [
        (r, c) for r in range(rows) for c in range(cols)
        if goal[r][c] is not None and board[r][c] != goal[r][c]
    ]
    if missing:
        raise Rejected(f"goal not reached: cells {missing} do not hold their letters")
    return cost


# ---- port --------------------------------------------------------------------------------


class _Port:
    def __init__(self, doc: dict[str, Any]) -> None:
        self.depth, self.width, self.height = doc["depth"], doc["width"], doc["max_height"]
        self.travel = doc["cost"] == "travel"
        self.restricted = doc.get("relocations", "free") == "restricted"
        self.size = float(doc["cell_size"])
        self.ship_at: Cell3 = tuple(doc.get("ship_at", [0, 1, 1]))  # type: ignore[assignment]
        self.large = {str(n).lower(): s == "large" for n, s in doc["containers"].items()}
        self.name = {str(n).lower(): str(n) for n in doc["containers"]}
        if len(self.name) != len(doc["containers"]):
            raise Rejected("container names differ only in case")
        self.at: dict[str, Cell3] = {}  # container -> its (left) cell
        self.filled: dict[Cell3, str] = {}
        self.ship = {str(n).lower() for n in _list(doc.get("ship"))}
        paragraphs: list[list[list[str]]] = [[]]
        for raw in str(doc.get("bays", "")).split("\n"):
            if not raw.strip():
                if paragraphs[-1]:
                    paragraphs.append([])
            elif raw.split("#", 1)[0].strip():
                paragraphs[-1].append(raw.split("#", 1)[0].split())
        for b, rows in enumerate([p for p in paragraphs if p], start=1):
            for t, tokens in zip(range(len(rows), 0, -1), rows, strict=True):
                for w, token in enumerate(tokens, start=1):
                    if token != ".":
                        self.filled[(b, t, w)] = token.lower()
                        self.at.setdefault(token.lower(), (b, t, w))
        self.inserts: list[tuple[str, Cell3 | None]] = []
        for item in _list(doc.get("insert")):
            if isinstance(item, dict):
                at = item.get("at")
                self.inserts.append((str(item["container"]).lower(), tuple(at) if at else None))
            else:
                self.inserts.append((str(item).lower(), None))
        self.returns = [str(n).lower() for n in _list(doc.get("return"))]
        self.order = [str(n).lower() for n in _list(doc.get("retrieve"))]
        self.retrieved = 0
        self.aimed: set[tuple[int, int]] = set()  # stacks (bay, column) of the aimed target

    def cells(self, c: str, anchor: Cell3) -> list[Cell3]:
        b, t, w = anchor
        return [(b, t, w), (b, t, w + 1)] if self.large[c] else [(b, t, w)]

    def full(self, cell: Cell3) -> bool:
        return cell[1] == 0 or cell in self.filled

    def slot(self, cell: Cell3) -> bool:
        b, t, w = cell
        return 1 <= b <= self.depth and 1 <= t <= self.height and 1 <= w <= self.width

    def leg(self, a: Cell3 | None, b: Cell3 | None) -> int:
        if not self.travel:
            return 1 if a is not None and b is not None else 0
        return round(1000 * self.size * math.dist(a or self.ship_at, b or self.ship_at))

    def lift(self, c: str, named: str) -> Cell3:
        """Take ``c`` out of its cells: it must stand at ``named`` (its left cell), uncovered."""
        if c not in self.at:
            raise Rejected(f"{self.name.get(c, c)} is not in the port")
        anchor = self.at[c]
        if _cell3(named) != anchor:
            raise Rejected(f"{self.name[c]} stands at {anchor}, not {named}")
        for b, t, w in self.cells(c, anchor):
            if t < self.height and (b, t + 1, w) in self.filled:
                raise Rejected(f"{self.name[c]} is covered by {self.filled[(b, t + 1, w)]}")
        for cell in self.cells(c, anchor):
            del self.filled[cell]
        del self.at[c]
        return anchor

    def put(self, c: str, anchor: Cell3) -> None:
        """Put ``c`` with its left cell at ``anchor``: free slots on full cells."""
        for cell in self.cells(c, anchor):
            b, t, w = cell
            if not self.slot(cell) or cell in self.filled or not self.full((b, t - 1, w)):
                raise Rejected(f"{self.name[c]} cannot stand at {anchor}")
        for cell in self.cells(c, anchor):
            self.filled[cell] = c
        self.at[c] = anchor

    def stacks(self, c: str, anchor: Cell3) -> set[tuple[int, int]]:
        return {(b, w) for b, _, w in self.cells(c, anchor)}


def _list(value: Any) -> list[Any]:
    if value is None:
        return []
    return [value] if isinstance(value, str) else list(value)


def _cell3(name: str) -> Cell3:
    m = re.fullmatch(r"b(\d+)t(\d+)c(\d+)", name)
    if not m:
        raise Rejected(f"{name}: not a cell")
    return int(m[1]), int(m[2]), int(m[3])


def _port(doc: dict[str, Any], steps: list[Step]) -> int:
    p = _Port(doc)
    inserts = {c for c, _ in p.inserts}
    cost = 0
    for i, (name, args) in enumerate(steps, start=1):
        where = f"step {i} ({name} {' '.join(args)})"
        if not args or args[0] not in p.large:
            raise Rejected(f"{where}: no such container")
        c = args[0]
        restricted_step = name.endswith("-restricted")
        kind, _, size = name.removesuffix("-restricted").rpartition("-")
        if size not in ("small", "large") or (size == "large") != p.large[c]:
            raise Rejected(f"{where}: {p.name[c]} is not {size}")
        try:
            nxt = p.order[p.retrieved] if p.retrieved < len(p.order) else None
            if kind == "insert":
                if c not in p.ship or c not in inserts:
                    raise Rejected(f"{p.name[c]} is not a container to insert from the ship")
                to = _cell3(args[1])
                p.ship.discard(c)
                p.put(c, to)
                cost += p.leg(None, to)
            elif kind == "relocate":
                if restricted_step != p.restricted:
                    raise Rejected("wrong relocation kind for this scenario")
                src = p.at.get(c)
                if p.restricted:
                    # only a container standing over the next retrieval moves, to another stack
                    if nxt is None or c == nxt or nxt not in p.at or src is None:
                        raise Rejected("no next retrieval to uncover")
                    target = p.stacks(nxt, p.at[nxt])
                    if not p.stacks(c, src) & target:
                        raise Rejected(f"{p.name[c]} is not in the next retrieval's stack")
                    if p.aimed != target:
                        raise Rejected("the next retrieval was not aimed at")
                frm = p.lift(c, args[1])
                to = _cell3(args[1 + (2 if p.large[c] else 1) * 2])
                if p.restricted and p.stacks(c, to) & p.stacks(nxt, p.at[nxt]):  # type: ignore[arg-type]
                    raise Rejected("a restricted relocation stays in the target's stack")
                p.put(c, to)
                cost += p.leg(frm, to)
            elif kind in ("return", "retrieve"):
                if kind == "return" and c not in p.returns:
                    raise Rejected(f"{p.name[c]} is not a container to return")
                if kind == "retrieve":
                    if c != nxt:
                        raise Rejected(f"{p.name[c]} is not the next retrieval ({nxt})")
                    p.retrieved += 1
                    p.aimed = set()
                frm = p.lift(c, args[1])
                p.ship.add(c)
                cost += p.leg(frm, None)
            elif kind == "aim":
                if not p.restricted or c != nxt or c not in p.at:
                    raise Rejected(f"{p.name[c]} is not the next retrieval")
                p.aimed = p.stacks(c, p.at[c])
            else:
                raise Rejected("no such action")
        except Rejected as e:
            raise Rejected(f"{where}: {e}") from None
    for c, at in p.inserts:
        if c not in p.at or (at is not None and p.at[c] != at):
            raise Rejected(f"goal not reached: {p.name[c]} is not inserted as asked")
    for c in (*p.returns, *p.order):
        if c not in p.ship:
            raise Rejected(f"goal not reached: {p.name[c]} is not on the ship")
    if p.retrieved != len(p.order):
        raise Rejected("goal not reached: retrievals not all done")
    counts = Counter(p.filled.values())
    if any(n != (2 if p.large[c] else 1) for c, n in counts.items()):
        raise Rejected("a container fills the wrong number of cells")
    return cost
