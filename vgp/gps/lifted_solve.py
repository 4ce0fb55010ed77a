"""The grounding-size estimate behind the automatic choice of the lifted engine for large
tasks."""

from __future__ import annotations

import math

from vgp.gps.lifted import possible_operators
from vgp.gps.task import Task, is_var

# Estimated ground actions above which `vgp solve` with rules and no --strategy goes lifted
# (grounding costs about 35 us an action, boards and bays alike):
# the ground engine takes 5.6 s on a 20x20 board (160,000 arm moves), the lifted one 0.2 s.
LIFTED_ABOVE = 100_000
GROUND_S_PER_ACTION = 35e-6  # the estimate's upper end (general ports: about 10 us)


def ground_size(task: Task) -> int:
    """An estimate of the grounding's size: per operator, the product of its parameters'
    domain sizes, where a parameter that a static precondition fixes given another one
    counts once (``(below ?from ?over)``: one cell over each cell; ``(stack-of ?p ?s)``: one
    stack per slot), and none for an operator a static precondition rules out. Exact for a
    board's arm moves (every pair of cells); on a 10x10 bay it counts the 1.4 million
    relocations (container, from, to) that grounding builds."""
    statics = task.static_predicates()
    static_facts = frozenset(a for a in task.init if a[0] in statics)
    facts: dict[str, set[tuple[str, ...]]] = {}
    for a in static_facts:
        facts.setdefault(a[0], set()).add(a[1:])
    functional: dict[tuple[str, int, int], bool] = {}

    def fixes(pred: str, i: int, j: int) -> bool:  # each value at i has one value at j
        key = (pred, i, j)
        if key not in functional:
            seen: dict[str, str] = {}
            functional[key] = all(seen.setdefault(args[i], args[j]) == args[j]
                                  for args in facts.get(pred, ()))
        return functional[key]

    total = 0
    for op in possible_operators(task):
        by: dict[str, str] = {}  # parameter -> the one that fixes it
        size = {v: len(task.objects_of(t)) for v, t in op.params}
        edges = [(x, y) for p in op.pre if p[0] in statics
                 for i, x in enumerate(p[1:]) for j, y in enumerate(p[1:])
                 if i != j and is_var(x) and is_var(y) and fixes(p[0], i, j)]
        # fix the larger domains first: (below ?base ?to) leaves the slot free, not the cell
        for x, y in sorted(edges, key=lambda e: -size.get(e[1], 0)):
            if y not in by and _root(by, x) != y:
                by[y] = x
        total += math.prod(n for v, n in size.items() if v not in by)
    return total


def _root(by: dict[str, str], v: str) -> str:
    while v in by:
        v = by[v]
    return v


def prefer_lifted(task: Task) -> bool:
    return ground_size(task) > LIFTED_ABOVE


def grounding_s(task: Task) -> float:
    """About how long grounding ``task`` would take, from :func:`ground_size`."""
    return ground_size(task) * GROUND_S_PER_ACTION
