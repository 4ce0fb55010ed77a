"""Anytime improvement after the first plan, within the time limit.

Four phases, all domain-independent, all bounded by the incumbent:

0. Descent over one-choice departures (:mod:`vgp.gps.lds`, within ``descent_share`` of the
   time, or under a ``budget`` until it ends): plans that take the policy's 2nd or 3rd goal,
   operator or bindings at one state of the incumbent and its first choices after it, cut
   as soon as they cost as much as the incumbent; the first cheaper one becomes the
   incumbent and the probes start again from it, until none is cheaper. Cheap where the
   rules finish plans fast; it is what improves block relocation, whose only alternatives
   are the relocations' destinations.
1. Iterated local search over the plan (:mod:`vgp.gps.improve`): units of the plan are
   deleted, moved, and have objects swapped or renamed, each rewrite repaired and replayed
   on the engine's own states; local optima are left by seeded random rewrites. It stops
   after ``patience`` kicks in a row that found nothing cheaper, at the evaluation budget or
   at the deadline; then again with stopovers added (a carry split in two through an
   intermediate object), a wider and costlier neighbourhood.
2. Limited-discrepancy probes (:mod:`vgp.gps.lds`): plans that follow the policy's 2nd or
   3rd goal choice at one state of the incumbent (its costliest steps first) and the
   policy's first choices after it, each polished by a short local search; a cheaper one
   becomes the incumbent and the probes start again from it.
3. With time left, restarting weighted A* with falling weights (LAMA's schedule): each round
   prunes every node whose g reaches the incumbent's cost, so it finds a strictly cheaper plan
   or proves there is none under that bound; the w = 1 round proves the incumbent optimal when
   the estimate is admissible.

Deterministic: phases 0-2 depend only on the plan, the policy, ``seed`` and ``budget``
(rewrite evaluations); the clock only decides where they are cut, so under a tight time
limit the plan can depend on the load. Stable results: give a ``budget`` the time limit
does not reach — the run then ends at the budget, the same plan whatever the load, and the
clock-bounded phase 3 is skipped (on small tasks phases 0-2 may end first; a phase-3 round
then either finishes, with the same result under any load, or is cut and changes nothing).
"""

from __future__ import annotations

import heapq
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from vgp.gps.ground import GroundTask
from vgp.gps.heuristics import INF, h_add, h_ff
from vgp.gps.improve import (
    Neighbourhood,
    Repairer,
    SearchStats,
    iterated_local_search,
    plan_cost,
    shortcut,
)
from vgp.gps.lds import Cache, probes
from vgp.gps.policy import Policy
from vgp.gps.search import applicable

WEIGHTS = (5.0, 3.0, 2.0, 1.5, 1.0)
STOPOVERS = 6  # units a stopover's other half may move (phases 1b and 2)


@dataclass
class Improvement:
    steps: list[int]
    cost: int
    rounds: int  # weighted A* rounds that finished (a cheaper plan, or none under the bound)
    nodes: int  # weighted A* expansions
    optimal_under_h: bool = False  # the w = 1 round finished: optimal if h never overestimates
    local: SearchStats = field(default_factory=SearchStats)
    probes: int = 0  # plans departing from the incumbent at one of the policy's choices
    probes_kept: int = 0  # ... that became the incumbent


def _cost(gt: GroundTask, i: int) -> int:
    return gt.actions[i].cost if gt.task.has_costs else 1


def weighted_astar(
    gt: GroundTask, weight: float, bound: int, deadline: float
) -> tuple[list[int] | None, int, bool]:
    """A plan cheaper than ``bound``, the nodes expanded, and whether the round finished."""
    g_of: dict[frozenset[int], int] = {gt.init: 0}
    parent: dict[frozenset[int], tuple[frozenset[int], int] | None] = {gt.init: None}
    h0 = h_ff(gt, gt.init, h_add(gt, gt.init))
    heap: list[tuple[float, int, int, frozenset[int]]] = [(weight * h0, 0, 0, gt.init)]
    tie = 1
    nodes = 0
    closed: set[frozenset[int]] = set()
    while heap:
        if time.monotonic() > deadline:
            return None, nodes, False
        _, _, g, s = heapq.heappop(heap)
        if g > g_of.get(s, INF) or s in closed:
            continue
        closed.add(s)
        if gt.is_goal(s):
            steps: list[int] = []
            cur = s
            while (link := parent[cur]) is not None:
                cur, a = link
                steps.append(a)
            steps.reverse()
            return steps, nodes, True
        nodes += 1
        for a in applicable(gt, s):
            if time.monotonic() > deadline:  # one expansion can take long on big tasks
                return None, nodes, False
            g2 = g + _cost(gt, a)
            if g2 >= bound:
                continue
            t = gt.apply(s, a)
            if g2 >= g_of.get(t, INF):
                continue
            h = h_ff(gt, t, h_add(gt, t))
            if h == INF:
                continue
            g_of[t] = g2
            parent[t] = (s, a)
            closed.discard(t)
            heapq.heappush(heap, (g2 + weight * h, tie, g2, t))
            tie += 1
    return None, nodes, True


def descend_probes(
    gt: GroundTask, steps: list[int], policy: Policy | None, deadline: float,
    cache: Cache | None = None,
) -> tuple[list[int], int, int]:
    """Iterated probes without polishing: the first cheaper probe (shortcut) becomes the
    incumbent and the probes start again from it, until none is cheaper. Returns the plan,
    the probes tried and those kept. Cheap where the rules finish plans fast, and it leaves
    the local search a better start (a local optimum of one-choice departures)."""
    cache = cache or Cache()
    best, cost = steps, plan_cost(gt, steps)
    tried = kept = 0
    improved = True
    while improved and time.monotonic() < deadline:
        improved = False
        for probe in probes(gt, best, policy, deadline, cache=cache, bound=cost):
            tried += 1
            probe = shortcut(gt, probe, deadline)
            c = plan_cost(gt, probe)
            if c < cost:
                best, cost = probe, c
                kept += 1
                improved = True
                break
    return best, tried, kept


def improve(
    gt: GroundTask, steps: list[int], deadline: float, weights: tuple[float, ...] = WEIGHTS,
    budget: int | None = None, seed: int = 0, patience: int = 300,
    policy: Policy | None = None, probe_patience: int = 30, descent_share: float = 0.8,
    on_better: Callable[[float], None] | None = None,
) -> Improvement:
    """A plan no costlier than ``steps``, found by the deadline (see the module docstring);
    ``on_better`` is told each cheaper cost found between phases (progress, nothing else)."""
    told: list[float] = [plan_cost(gt, steps)]

    def tell(cost: float) -> None:
        if on_better is not None and cost < told[-1]:
            told.append(cost)
            on_better(cost)

    stats = SearchStats()
    rp = Repairer(gt)
    # Phase 0: unpolished probes, within ``descent_share`` of the time left; under a budget
    # until they find nothing cheaper (the clock must not decide where a budgeted run stops).
    cache = Cache()
    share = deadline if budget is not None else (
        time.monotonic() + descent_share * max(0.0, deadline - time.monotonic()))
    found, n_probes, n_kept = descend_probes(gt, steps, policy, share, cache)
    found = iterated_local_search(gt, found, deadline, budget, seed=seed, patience=patience,
                                  repairer=rp, stats=stats)
    # Once the plain rewrites are exhausted, stopovers too (a costlier neighbourhood: every
    # object of a type is a candidate stopover, so it waits until the cheap moves stall).
    wide = Neighbourhood(stopovers=STOPOVERS)
    if not (budget is not None and stats.evaluations >= budget) and time.monotonic() < deadline:
        found = iterated_local_search(gt, found, deadline, budget, seed=seed, patience=patience,
                                      nb=wide, repairer=rp, stats=stats)
    best = Improvement(found, plan_cost(gt, found), 0, 0, local=stats, probes=n_probes,
                       probes_kept=n_kept)
    tell(best.cost)

    def spent() -> bool:
        return (budget is not None and stats.evaluations >= budget) or (
            time.monotonic() > deadline)

    # Phase 2: probes departing from the incumbent at the policy's 2nd/3rd goal choices
    # (polishing is dear: the few goal departures only, phase 0 tried the others unpolished),
    # each polished by a short local search; a cheaper one becomes the incumbent.
    # Completions and probe plans already seen: after an improvement the probes start again
    # from the new incumbent, whose prefix before the change yields the same probes again.
    tried: set[tuple[int, ...]] = set()
    improved = True
    while improved and not spent():
        improved = False
        for probe in probes(gt, best.steps, policy, deadline, choices=False, cache=cache):
            key = tuple(probe)
            if key in tried:
                continue
            tried.add(key)
            best.probes += 1
            polished = iterated_local_search(
                gt, shortcut(gt, probe, deadline), deadline, budget, seed=seed + best.probes,
                patience=probe_patience, nb=wide, repairer=rp, stats=stats)
            cost = plan_cost(gt, polished)
            if cost < best.cost:
                best.steps, best.cost = polished, cost
                tell(cost)
                best.probes_kept += 1
                improved = True
                break
            if spent():
                break
    if budget is not None and stats.evaluations >= budget:
        return best  # a budgeted run stays load-independent: no clock-bounded phase after it
    for w in weights:
        got, nodes, finished = weighted_astar(gt, w, best.cost, deadline)
        best.nodes += nodes
        if not finished:
            break
        best.rounds += 1
        if got is not None:
            best.steps = got
            best.cost = plan_cost(gt, got)
            tell(best.cost)
        if w == 1.0:
            best.optimal_under_h = True
    return best
