"""The lifted engine behind ``vgp solve --strategy lifted``: an :class:`vgp.solve.Outcome`
whose plan was checked by replay on the task (unified-planning's validator takes minutes to
read a 200x200 board: 95 s for 100x100), and the automatic choice of it for large tasks."""

from __future__ import annotations

import math

from vgp.gps.lifted import plan_lifted, possible_operators
from vgp.gps.lifted_search import plan_lifted_anytime
from vgp.gps.task import Task, is_var
from vgp.rules.ast import RuleSet
from vgp.solve import Outcome, Problem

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


def solve_lifted(problem: Problem, rules: RuleSet | None, time_limit: float | None,
                 commit: bool = False, anytime: bool = False,
                 budget: int | None = None, first_within: float | None = None,
                 incumbent: Outcome | None = None) -> Outcome:
    """Plan without grounding; ``valid`` is the replay's verdict (``validated_by`` says so).
    ``anytime``: improve the first plan by branch and bound over the rules' choices until
    the time limit (or ``budget`` expansions), giving up at ``first_within`` seconds
    without a plan; from ``incumbent``'s plan, if given (another search's: only cheaper
    plans are searched for)."""
    if anytime and time_limit is not None:
        res = plan_lifted_anytime(problem.task, rules, time_limit, max_nodes=budget,
                                  first_within=first_within,
                                  incumbent=incumbent.plan if incumbent else None)
    else:
        res = plan_lifted(problem.task, rules, time_limit, commit=commit)
    extra: dict[str, object] = {"strategy": "lifted", "validated_by": "vgp replay",
                                "steps": res.steps, "decisions": res.decisions}
    if res.first_cost is not None:
        extra["first_cost"] = res.first_cost
        extra["search"] = res.search
    if rules is not None:
        extra["rule_firings"] = res.firings
    status = res.status
    return Outcome(status, "gps", res.plan, res.cost, res.valid, res.time_s, res.steps,
                   message=res.message, extra=extra)
