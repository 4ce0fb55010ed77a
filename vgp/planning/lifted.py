"""The rules' lifted engine as an :class:`Outcome`: the means-ends descent without grounding,
and the branch and bound over the rules' choices. Its plans are checked by the task-level
replay (unified-planning's validator takes minutes to read a 200x200 board: 95 s for
100x100)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from vgp.model.plan import Action
from vgp.planning.inputs import Problem
from vgp.planning.outcome import Outcome, Status
from vgp.rules.ast import RuleSet

if TYPE_CHECKING:  # the lifted engine loads when used: a ground solve's start-up skips it
    from vgp.rules.lifted import LiftedResult


def descend(problem: Problem, rules: RuleSet | None, time_limit: float | None) -> Outcome:
    """The lifted descent's plan: the rules' first choices, no search."""
    from vgp.rules.lifted import plan_lifted

    return _outcome(plan_lifted(problem.task, rules, time_limit), rules)


def branch_and_bound(problem: Problem, rules: RuleSet | None, time_limit: float,
                     budget: int | None, incumbent: list[Action] | None,
                     on_better: Callable[[float], None] | None = None) -> Outcome:
    """Cheaper plans than ``incumbent`` (if given) by branch and bound over the rules'
    choices, cut by the rule file's lower bound, until ``time_limit`` or ``budget``
    expansions; ``incumbent`` itself where none is found."""
    from vgp.rules.lifted import plan_lifted_anytime

    res = plan_lifted_anytime(problem.task, rules, time_limit, max_nodes=budget,
                              incumbent=incumbent, on_better=on_better)
    return _outcome(res, rules)


def wide(problem: Problem, rules: RuleSet | None, strategy: str, width: int,
         time_limit: float | None, budget: int | None, anytime: bool) -> Outcome:
    """The rule-guided pilot (``rollout``, k = ``width``) or ``beam`` (W = ``width``) over the
    lifted descent's choices; ``anytime``: widened until the limit or ``budget`` expansions."""
    from vgp.rules.lifted.rollout import plan_lifted_wide

    res = plan_lifted_wide(problem.task, rules, strategy, width, time_limit, budget, anytime)
    out = _outcome(res, rules, strategy)
    out.extra["search"] = res.search
    if res.start_bound is not None and out.solved:
        out.extra["lower_bound"] = res.start_bound
    return out


def start_bound(problem: Problem, rules: RuleSet, deadline: float | None = None
                ) -> float | None:
    """The rule file's ``(:lower-bound E)`` on the start state (None: none declared, or the
    planner's set-up would pass ``deadline``)."""
    from vgp.rules.lifted import LiftedPlanner
    from vgp.rules.lifted.state import OutOfTime

    if rules.lower_bound is None:
        return None
    try:
        lp = LiftedPlanner(problem.task, rules, deadline)
    except OutOfTime:
        return None
    try:
        assert lp.lower_bound is not None
        return lp.estimate(lp.lower_bound)
    finally:
        lp.close()


def _outcome(res: LiftedResult, rules: RuleSet | None, strategy: str = "lifted") -> Outcome:
    extra: dict[str, Any] = {"strategy": strategy, "validated_by": "vgp replay",
                             "steps": res.steps, "decisions": res.decisions}
    if res.first_cost is not None:
        extra["first_cost"] = res.first_cost
        extra["search"] = res.search
    if rules is not None:
        extra["rule_firings"] = res.firings
    return Outcome(Status(res.status), "gps", res.plan, res.cost, res.valid, res.time_s,
                   res.steps, message=res.message, extra=extra)
