"""The lifted engine behind ``vgp solve --strategy lifted``: an :class:`vgp.solve.Outcome`
whose plan was checked by replay on the task (unified-planning's validator takes minutes to
read a 200x200 board: 95 s for 100x100)."""

from __future__ import annotations

from vgp.rules.ast import RuleSet
from vgp.rules.lifted import plan_lifted, plan_lifted_anytime
from vgp.solve import Outcome, Problem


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
