"""One call from task to plan: ground, search, improve — within one time budget."""

from __future__ import annotations

import time

from vgp.gps.anytime import improve as anytime_improve
from vgp.gps.ground import GroundTask, ground
from vgp.gps.improve import shortcut
from vgp.gps.policy import Policy
from vgp.gps.search import Limits, SearchResult, Status, dfs, gbfs, plan_of
from vgp.gps.task import Task

STRATEGIES = {"gbfs": gbfs, "dfs": dfs}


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
    try:
        gt = grounded if grounded is not None else ground(task, deadline=deadline)
    except TimeoutError:
        return SearchResult(Status.LIMIT, time_s=time.monotonic() - start)
    remaining = None if deadline is None else max(0.0, deadline - time.monotonic())
    limits = Limits(time_s=remaining, nodes=node_limit)
    if strategy == "dfs":
        res = dfs(gt, policy, limits, use_estimate=getattr(policy, "needs_estimate", True))
    else:
        res = STRATEGIES[strategy](gt, policy, limits)
    if res.status is Status.SOLVED:
        res.first_cost = res.cost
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
