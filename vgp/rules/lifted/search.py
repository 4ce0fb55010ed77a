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

Deterministic: the same task, rules and budget give the same search; the clock only decides
where it stops. A state's children are generated once and cached; where the rules leave a
tie, their order follows the order of the state's indexes, which undo changes (it re-adds
facts at the end), so a state reached by another path could have ordered its children
otherwise: "exhausted" speaks of the tree that was searched.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable
from dataclasses import dataclass, field

from vgp.gps.replay import replay
from vgp.gps.task import Atom, Operator, Task, gc_paused
from vgp.model.plan import Action
from vgp.rules import ast
from vgp.rules.ast import RuleSet
from vgp.rules.evaluate import Env
from vgp.rules.lifted.descent import LiftedPlanner, LiftedResult, Undo
from vgp.rules.lifted.state import OutOfTime

Step = tuple[Operator, Env]


@dataclass
class SearchStats:
    nodes: int = 0  # states expanded (their children generated)
    levels: int = 0  # discrepancy levels finished
    improved: int = 0  # cheaper plans found
    cut_by_bound: int = 0
    cut_as_seen: int = 0
    exhausted: bool = False  # a level ended with nothing skipped: no cheaper plan remains
    first_cost: int | None = None  # of the first plan the search found (level 0: the rules')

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
                        max_nodes: int | None = None,
                        first_within: float | None = None,
                        incumbent: list[Action] | None = None) -> LiftedResult:
    """:func:`discrepancy_search` from the rules' first plan (level 0: the lifted descent's
    choices) until ``time_limit`` seconds or ``max_nodes`` expansions; the plan is
    replayed. The first plan is the search's first dive, so its states' alternatives are
    generated once. ``first_within``: give up at that many seconds if there is no plan
    yet (a caller with another planner to turn to). ``incumbent``: a plan found otherwise
    (another engine's): only cheaper ones are searched for, and it is the result if none is
    found."""
    start = time.monotonic()
    known = None
    if incumbent is not None:
        ok, known, _ = replay(task, incumbent)
        if not ok:
            incumbent = known = None
    with gc_paused():
        try:
            lp = LiftedPlanner(task, rules, start + time_limit)
        except OutOfTime:  # the set-up took the time: the incumbent stands, if any
            if incumbent is not None:
                return LiftedResult("solved", incumbent, known, time.monotonic() - start,
                                    len(incumbent), valid=True, first_cost=known)
            return LiftedResult("timeout", [], None, time.monotonic() - start,
                                message="gave up at the time limit (while setting up)")
        try:
            steps, cost, stats = discrepancy_search(
                lp, None, known, lp.lower_bound, start + time_limit, max_discrepancies,
                max_nodes, None if first_within is None else start + first_within)
        finally:
            lp.close()
    res = LiftedResult("timeout", [], None, 0.0, decisions=dict(lp.counts),
                       firings=dict(lp.firings), first_cost=stats.first_cost,
                       search=stats.as_dict())
    if cost is None:
        res.message = ("no plan among the rules' choices" if stats.exhausted
                       else "no plan within the limit")
        res.status = "gave-up" if stats.exhausted else "timeout"
    else:
        actions = [Action(op.name, tuple(b[v] for v in op.variables)) for op, b in steps]
        if not steps and incumbent is not None and cost == known:  # nothing cheaper
            actions = incumbent
        ok, replayed, why = replay(task, actions)
        res.plan, res.cost, res.steps, res.valid = actions, cost, len(actions), ok
        res.status = "solved"
        if not ok or replayed != cost:
            res.status, res.valid = "error", False
            res.message = f"replay: {why or f'cost {replayed} != {cost}'}"
    res.time_s = time.monotonic() - start
    return res


def discrepancy_search(lp: LiftedPlanner, plan: list[Step] | None, cost: int | None,
                       bound: ast.Expr | None, deadline: float,
                       max_discrepancies: int | None = None, max_nodes: int | None = None,
                       first_deadline: float | None = None
                       ) -> tuple[list[Step], int | None, SearchStats]:
    """A plan cheaper than ``plan`` (of ``cost``) if the search finds one by ``deadline``
    (or within ``max_nodes`` expansions: then the result does not depend on the clock if
    the deadline is not reached first); without a plan, level 0 (the rules' own choices)
    finds the first (by ``first_deadline``, if given), a cheaper one than ``cost`` if that
    is given (then the result's plan is empty where none is cheaper). The planner must
    stand at the initial state, and is left there."""
    task = lp.task
    statics = task.static_predicates()
    facts: set[Atom] = {a for a in lp.state.atoms if a[0] not in statics}
    stats = SearchStats(first_cost=cost)
    best_plan = list(plan or [])
    best: float = cost if cost is not None else math.inf
    # as the lifted descent's step limit: a path this long is given up
    max_depth = 50 * (len(task.goal) + len(task.goal_neg) + 10)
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
        removed, added = rec = lp.apply(*step)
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
            kids, more = children(frozenset(facts), max(d + 2, 3))
            frames.append(_Frame(kids, more, d, 0))
            while frames:
                now = time.monotonic()
                if now > deadline or (max_nodes is not None and stats.nodes >= max_nodes) or (
                        first_deadline is not None and best == math.inf
                        and now > first_deadline):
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
                    if stats.first_cost is None:
                        stats.first_cost = g
                        lp.deadline = deadline  # no longer the first plan's
                    else:
                        stats.improved += 1
                    best_plan, best = list(path), g
                    continue
                if len(path) >= max_depth:
                    skipped = True  # not exhaustive
                    continue
                key = frozenset(facts)
                prev = seen.get(key)
                if prev is not None and prev[0] <= g and prev[1] >= left:
                    stats.cut_as_seen += 1
                    continue
                seen[key] = (g, left)
                if bound is not None and best < math.inf:
                    if key in bounds:
                        lb = bounds[key]
                    else:
                        lb = bounds[key] = lp.estimate(bound)
                    if lb is not None and g + lb >= best:
                        stats.cut_by_bound += 1
                        continue
                stats.nodes += 1
                # a level asks for one more child than it may take, to know if it skipped
                # any; at least three, so that levels 0 and 1 generate a state's once
                frames[-1].children, frames[-1].more = children(key, max(left + 2, 3))
        except (_Stop, OutOfTime):
            for f in reversed(frames):
                if f.undo is not None:
                    undo(f.undo)
            raise _Stop from None
        return skipped

    saved = lp.deadline
    # the planner checks its deadline inside an expansion: the first plan's, until found
    lp.deadline = deadline if first_deadline is None or best < math.inf else min(
        deadline, first_deadline)
    try:
        if lp.goals_hold():  # nothing to do: the empty plan
            best_plan, best, stats.exhausted = [], 0, True
            if stats.first_cost is None:
                stats.first_cost = 0
        d = 0 if plan is None else 1
        while not stats.exhausted and (max_discrepancies is None or d <= max_discrepancies):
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
    return best_plan, (None if best == math.inf else int(best)), stats
