"""One call from task to plan: ground, search, improve — within one time budget."""

from __future__ import annotations

import time

from vgp.errors import PlanningError
from vgp.gps.anytime import improve as anytime_improve
from vgp.gps.ground import GroundTask, ground
from vgp.gps.improve import shortcut
from vgp.gps.policy import Policy
from vgp.gps.search import Limits, SearchResult, Status, dfs, gbfs, plan_of
from vgp.gps.task import Task

STRATEGIES = {"gbfs": gbfs, "dfs": dfs}
LIFTED_FIRST_S = 0.25  # the most an anytime run gives the lifted descent for a first plan


def plan(
    task: Task, strategy: str = "gbfs", time_limit: float | None = None,
    policy: Policy | None = None, node_limit: int | None = None, improve: bool = True,
    anytime: bool = False, grounded: GroundTask | None = None,
    anytime_budget: int | None = None, seed: int = 0,
) -> SearchResult:
    """Plan for ``task``; ``time_s`` of the result covers grounding, search and improvement.

    ``anytime`` keeps improving the first plan until ``time_limit`` (:mod:`vgp.gps.anytime`:
    descents departing from the policy's 2nd/3rd goal, operator or bindings choice, iterated
    local search on the plan, goal probes, then restarting weighted A*); ``anytime_budget``
    caps its rewrite evaluations so that the plan does not depend on the load, ``seed``
    seeds its perturbations.
    ``grounded``: ``task`` already grounded (a replanner's cached grounding), not grounded again.
    """
    start = time.monotonic()
    deadline = start + time_limit if time_limit is not None else None
    # Anytime against the clock: a plan as early as possible, the ground search after it
    # (with a rewrite budget the plan must not depend on the load: no clock-bounded step).
    early = None
    if (anytime and anytime_budget is None and grounded is None and strategy == "dfs"
            and time_limit is not None):
        early = _lifted_first(task, policy, start, time_limit)
    try:
        gt = grounded if grounded is not None else ground(task, deadline=deadline)
    except (TimeoutError, PlanningError) as e:  # out of time, or too large to ground
        if early is not None:
            early.time_s = time.monotonic() - start
            return early
        if isinstance(e, PlanningError):
            raise
        return SearchResult(Status.LIMIT, time_s=time.monotonic() - start)
    remaining = None if deadline is None else max(0.0, deadline - time.monotonic())
    limits = Limits(time_s=remaining, nodes=node_limit)
    if strategy == "dfs":
        res = dfs(gt, policy, limits, use_estimate=getattr(policy, "needs_estimate", True))
    else:
        res = STRATEGIES[strategy](gt, policy, limits)
    if early is not None:  # the better of the two first plans is improved
        ids = {(a.name, a.args): i for i, a in enumerate(gt.actions)}
        found = [ids.get((a.name, a.args)) for a in early.plan]
        early_steps = [i for i in found if i is not None]
        # (every action of a valid plan is reachable, so grounded; checked all the same)
        if len(early_steps) == len(found):
            early_cost = plan_of(gt, early_steps)[1]
            if res.status is not Status.SOLVED or early_cost < (res.cost or 0):
                res.status, res.steps, res.cost = Status.SOLVED, early_steps, early_cost
    if res.status is Status.SOLVED:
        res.first_cost = early.cost if early is not None else res.cost
        res.first_time_s = early.first_time_s if early is not None else (
            time.monotonic() - start)
        if improve:
            res.steps = shortcut(gt, res.steps, deadline)
        if anytime and deadline is not None:
            better = anytime_improve(gt, res.steps, deadline, budget=anytime_budget, seed=seed,
                                     policy=policy)
            if better.steps != res.steps:
                # A fresh plan can have detours of its own; shortcutting it is cheap.
                res.steps = shortcut(gt, better.steps, deadline)
            res.decisions["anytime-rounds"] = better.rounds
            res.decisions["anytime-nodes"] = better.nodes
            res.decisions["anytime-rewrites"] = better.local.evaluations
            res.decisions["anytime-improvements"] = better.local.improvements
            res.decisions["anytime-kicks"] = better.local.kicks
            res.decisions["anytime-probes"] = better.probes
        res.plan, res.cost = plan_of(gt, res.steps)
    res.time_s = time.monotonic() - start
    return res


def _lifted_first(task: Task, policy: Policy | None, start: float, time_limit: float
                  ) -> SearchResult | None:
    """A first plan before grounding, by the lifted descent under the policy's rules (no
    grounding: on 8x8 boards about twice as fast), given a tenth of the time limit and at
    most a quarter second; None where the rules or the descent do not give one (the port's
    rules need the search: there it gives up within milliseconds, or at that bound)."""
    rules = getattr(policy, "rules", None)
    if rules is None:
        return None
    from vgp.rules.lifted import plan_lifted  # the engine's fast path only: loaded on use

    got = plan_lifted(task, rules, time_limit=min(time_limit / 10, LIFTED_FIRST_S))
    if got.status != "solved" or not got.valid:
        return None
    res = SearchResult(Status.SOLVED, plan=got.plan, cost=got.cost, nodes=got.steps,
                       generated=got.steps, first_cost=got.cost)
    res.first_time_s = time.monotonic() - start
    return res
