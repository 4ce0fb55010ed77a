"""Anytime improvement of a lifted plan: branch and bound over the rules' choices.

The children of a state are the instances the lifted descent reaches from it, in the rules'
order (:meth:`LiftedPlanner.leaves`): the first is the rules' choice, the others depart from
it, the deepest choice point varied first (for block relocation: the other destinations of
the blocker, in min-max order). The search is limited-discrepancy depth-first branch and
bound (Harvey & Ginsberg 1995): taking a state's i-th child costs i discrepancies, and level
d explores every path of at most d discrepancies, d = 1, 2, ... until the time is up. A path
is cut when its cost plus the rule file's ``(:lower-bound E)`` reaches the incumbent's (no
bound: its cost alone), or at a state already reached at no higher cost with no fewer
discrepancies left. Where a level finishes without a child skipped for the discrepancy
limit, the search was exhaustive: no cheaper plan exists among the rules' choices (if the
bound never overestimates).

Deterministic: the order of children and cuts depends only on the state and the incumbent;
the clock only decides where the search stops.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass, field

from vgp.gps.lifted import LiftedPlanner, LiftedResult, OutOfTime, Undo, replay
from vgp.gps.task import Atom, Operator, Task, gc_paused
from vgp.model.plan import Action
from vgp.rules import ast
from vgp.rules.ast import RuleSet
from vgp.rules.evaluate import Env

Step = tuple[Operator, Env]


@dataclass
class SearchStats:
    nodes: int = 0  # states expanded (their children generated)
    levels: int = 0  # discrepancy levels finished
    improved: int = 0  # cheaper plans found
    cut_by_bound: int = 0
    cut_as_seen: int = 0
    exhausted: bool = False  # a level ended with nothing skipped: no cheaper plan remains

    def as_dict(self) -> dict[str, int | bool]:
        return {"nodes": self.nodes, "levels": self.levels, "improved": self.improved,
                "cut-by-bound": self.cut_by_bound, "cut-as-seen": self.cut_as_seen,
                "exhausted": self.exhausted}


@dataclass
class _Frame:
    children: list[tuple[Step, int]]  # (instance, its cost), the rules' order
    more: bool  # there may be children beyond the list
    left: int  # discrepancies left
    g: int  # the cost of the path to this state
    undo: Undo | None = None  # the change that led here (None at the root)
    next: int = 0


@dataclass
class _Children:
    steps: list[tuple[Step, int]] = field(default_factory=list)
    complete: bool = False


class _Stop(Exception):
    pass


def plan_lifted_anytime(task: Task, rules: RuleSet | None, time_limit: float,
                        max_discrepancies: int | None = None,
                        max_nodes: int | None = None) -> LiftedResult:
    """The lifted descent's first plan, then :func:`discrepancy_search` until
    ``time_limit`` (seconds, the first plan's time included) or ``max_nodes`` expansions;
    the plan is replayed."""
    start = time.monotonic()
    deadline = start + time_limit
    with gc_paused():
        lp = LiftedPlanner(task, rules)
        res = lp.solve(time_limit)
        if res.status != "solved" or res.cost is None:
            return res
        res.first_cost = res.cost
        lp.rewind()
        ops = {op.name: op for op in task.operators}
        steps = [(ops[a.name], dict(zip(ops[a.name].variables, a.args, strict=True)))
                 for a in res.plan]
        bound = lp.lower_bound  # the rule file's, specialised to the task
        better, cost, stats = discrepancy_search(lp, steps, res.cost, bound, deadline,
                                                 max_discrepancies, max_nodes)
    res.search = stats.as_dict()
    if cost < res.cost:
        actions = [Action(op.name, tuple(b[v] for v in op.variables)) for op, b in better]
        ok, replayed, why = replay(task, actions)
        if not ok or replayed != cost:
            res.status, res.valid = "error", False
            res.message = f"replay of the improved plan: {why or f'cost {replayed} != {cost}'}"
        else:
            res.plan, res.cost, res.steps = actions, cost, len(actions)
    res.decisions = dict(lp.counts)
    res.firings = dict(lp.firings)
    res.time_s = time.monotonic() - start
    return res


def discrepancy_search(lp: LiftedPlanner, plan: list[Step], cost: int,
                       bound: ast.Expr | None, deadline: float,
                       max_discrepancies: int | None = None, max_nodes: int | None = None
                       ) -> tuple[list[Step], int, SearchStats]:
    """A plan cheaper than ``plan`` (of ``cost``) if the search finds one by ``deadline``
    (or within ``max_nodes`` expansions: then the result does not depend on the clock if
    the deadline is not reached first); the planner must stand at the initial state, and
    is left there."""
    task = lp.task
    statics = task.static_predicates()
    facts: set[Atom] = {a for a in lp.state.atoms if a[0] not in statics}
    stats = SearchStats()
    best_plan, best = list(plan), cost
    known: dict[frozenset[Atom], _Children] = {}
    bounds: dict[frozenset[Atom], float | None] = {}  # the bound per state met, for relevels

    def step_cost(op: Operator, b: Env) -> int:
        return task.action_cost(op, b) if task.has_costs else 1

    def children(key: frozenset[Atom], want: int) -> tuple[list[tuple[Step, int]], bool]:
        got = known.get(key)
        if got is None or (not got.complete and len(got.steps) < want):
            steps = lp.leaves(want)
            got = known[key] = _Children([((op, b), step_cost(op, b)) for op, b in steps],
                                         len(steps) < want)
        return got.steps[:want], not got.complete or len(got.steps) > want

    def change(ch: Iterable[Atom], present: bool) -> None:
        for a in ch:
            if a[0] in statics:
                continue
            if present:
                facts.add(a)
            else:
                facts.discard(a)

    def apply(step: Step) -> Undo:
        removed, added = rec = lp._apply(*step)
        change(removed, False)
        change(added, True)
        return rec

    def undo(rec: Undo) -> None:
        removed, added = rec
        lp.undo(rec)
        change(added, False)
        change(removed, True)

    def level(d: int) -> bool:
        """One discrepancy level; True if a child was skipped for the limit."""
        nonlocal best_plan, best
        skipped = False
        seen: dict[frozenset[Atom], tuple[int, int]] = {}
        frames: list[_Frame] = []
        path: list[Step] = []
        try:
            kids, more = children(frozenset(facts), d + 2)
            frames.append(_Frame(kids, more, d, 0))
            while frames:
                if time.monotonic() > deadline or (
                        max_nodes is not None and stats.nodes >= max_nodes):
                    raise _Stop
                f = frames[-1]
                i = f.next
                if i > f.left or i >= len(f.children):
                    if i > f.left and (i < len(f.children) or f.more):
                        skipped = True
                    frames.pop()
                    if f.undo is not None:
                        undo(f.undo)
                        path.pop()
                    continue
                f.next += 1
                step, c = f.children[i]
                g, left = f.g + c, f.left - i
                if g >= best:
                    stats.cut_by_bound += 1
                    continue
                rec = apply(step)
                path.append(step)
                frames.append(_Frame([], False, left, g, rec))  # popped with its undo
                if lp.goals_hold():
                    best_plan, best = list(path), g
                    stats.improved += 1
                    continue
                key = frozenset(facts)
                prev = seen.get(key)
                if prev is not None and prev[0] <= g and prev[1] >= left:
                    stats.cut_as_seen += 1
                    continue
                seen[key] = (g, left)
                if bound is not None:
                    if key in bounds:
                        lb = bounds[key]
                    else:
                        lb = bounds[key] = lp.estimate(bound)
                    if lb is not None and g + lb >= best:
                        stats.cut_by_bound += 1
                        continue
                stats.nodes += 1
                frames[-1].children, frames[-1].more = children(key, left + 2)
        except (_Stop, OutOfTime):
            for f in reversed(frames):
                if f.undo is not None:
                    undo(f.undo)
            raise _Stop from None
        return skipped

    saved = lp.deadline
    lp.deadline = deadline
    try:
        d = 1
        while max_discrepancies is None or d <= max_discrepancies:
            if not level(d):
                stats.exhausted = True
                stats.levels += 1
                break
            stats.levels += 1
            d += 1
    except _Stop:
        pass
    finally:
        lp.deadline = saved
    return best_plan, best, stats
