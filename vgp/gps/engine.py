"""One call from task to plan: ground, search, improve — within one time budget."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Protocol, runtime_checkable

from vgp.gps.anytime import improve as anytime_improve
from vgp.gps.ground import GroundTask, ground
from vgp.gps.improve import shortcut
from vgp.gps.policy import Policy
from vgp.gps.search import Limits, SearchResult, dfs, gbfs, plan_of
from vgp.gps.status import Status
from vgp.gps.task import Task

STRATEGIES = {"gbfs": gbfs, "dfs": dfs}


def plan(
    task: Task, strategy: str = "gbfs", time_limit: float | None = None,
    policy: Policy | None = None, node_limit: int | None = None, improve: bool = True,
    anytime: bool = False, grounded: GroundTask | None = None,
    anytime_budget: int | None = None, seed: int = 0,
) -> SearchResult:
    """Plan for ``task``; ``time_s`` of the result covers grounding, search and improvement.

    The first plan is shortcut (``improve``); ``anytime`` then keeps improving it until
    ``time_limit`` (:func:`improve_plan`), so an anytime result is never above the plain one.
    ``grounded``: ``task`` already grounded (a replanner's cached grounding), not grounded again.
    """
    start = time.monotonic()
    deadline = start + time_limit if time_limit is not None else None
    try:
        gt = grounded if grounded is not None else ground(task, deadline=deadline)
    except TimeoutError:
        return SearchResult(Status.TIMEOUT, time_s=time.monotonic() - start)
    remaining = None if deadline is None else max(0.0, deadline - time.monotonic())
    limits = Limits(time_s=remaining, nodes=node_limit)
    if strategy == "dfs":
        needs_estimate = policy.needs_estimate if isinstance(policy, EstimateUser) else True
        res = dfs(gt, policy, limits, use_estimate=needs_estimate)
    else:
        res = STRATEGIES[strategy](gt, policy, limits)
    if res.status is Status.SOLVED:
        res.first_cost = res.cost
        res.first_time_s = time.monotonic() - start
        if improve:
            res.steps = shortcut(gt, res.steps, deadline)
        res.plan, res.cost = plan_of(gt, res.steps)
        if anytime and deadline is not None:
            improve_plan(gt, res, deadline, anytime_budget, seed, policy)
    res.time_s = time.monotonic() - start
    return res


def improve_plan(gt: GroundTask, res: SearchResult, deadline: float, budget: int | None = None,
                 seed: int = 0, policy: Policy | None = None,
                 on_better: Callable[[float], None] | None = None) -> SearchResult:
    """``res``'s plan improved in place until ``deadline`` or ``budget`` rewrites
    (:mod:`vgp.gps.anytime`: descents departing from the policy's 2nd/3rd goal, operator or
    bindings choice, iterated local search on the plan, goal probes, then restarting weighted
    A*); ``seed`` seeds its perturbations. Never above the plan it starts from."""
    better = anytime_improve(gt, res.steps, deadline, budget=budget, seed=seed, policy=policy,
                             on_better=on_better)
    if better.steps != res.steps:
        # A fresh plan can have detours of its own; shortcutting it is cheap.
        steps = shortcut(gt, better.steps, deadline)
        new_plan, new_cost = plan_of(gt, steps)
        if res.cost is None or new_cost <= res.cost:
            res.steps, res.plan, res.cost = steps, new_plan, new_cost
    res.decisions["anytime-rounds"] = better.rounds
    res.decisions["anytime-nodes"] = better.nodes
    res.decisions["anytime-rewrites"] = better.local.evaluations
    res.decisions["anytime-improvements"] = better.local.improvements
    res.decisions["anytime-kicks"] = better.local.kicks
    res.decisions["anytime-probes"] = better.probes
    return res


@runtime_checkable
class EstimateUser(Protocol):
    """A policy that says whether the search's ordering estimate serves it."""

    needs_estimate: bool
