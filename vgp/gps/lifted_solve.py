"""The lifted engine behind ``vgp solve --strategy lifted``: an :class:`vgp.solve.Outcome`
whose plan was checked by replay on the task (unified-planning's validator takes minutes to
read a 200x200 board: 95 s for 100x100), and the automatic choice of it for large tasks."""

from __future__ import annotations

import math

from vgp.gps.lifted import plan_lifted
from vgp.gps.lifted_search import plan_lifted_anytime
from vgp.gps.task import Task
from vgp.rules.ast import RuleSet
from vgp.solve import Outcome, Problem

# Estimated ground actions above which `vgp solve` with rules and no --strategy goes lifted:
# the ground engine takes 5.6 s on a 20x20 board (160,000 arm moves), the lifted one 0.2 s.
LIFTED_ABOVE = 100_000


def ground_size(task: Task) -> int:
    """A lower bound on the grounding's size that is exact where it matters: the actions of
    operators without static preconditions, each the product of its parameters' domain sizes
    (a board's arm moves: every pair of cells). Operators with static preconditions (a port's
    stack geometry) are left out: those prune too much to estimate without grounding."""
    statics = task.static_predicates()
    total = 0
    for op in task.operators:
        if any(p[0] in statics for p in op.pre):
            continue
        total += math.prod(len(task.objects_of(t)) for _, t in op.params)
    return total


def prefer_lifted(task: Task) -> bool:
    return ground_size(task) > LIFTED_ABOVE


def solve_lifted(problem: Problem, rules: RuleSet | None, time_limit: float | None,
                 commit: bool = False, anytime: bool = False,
                 budget: int | None = None) -> Outcome:
    """Plan without grounding; ``valid`` is the replay's verdict (``validated_by`` says so).
    ``anytime``: improve the first plan by branch and bound over the rules' choices until
    the time limit (or ``budget`` expansions)."""
    if anytime and time_limit is not None:
        res = plan_lifted_anytime(problem.task, rules, time_limit, max_nodes=budget)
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
