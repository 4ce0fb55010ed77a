"""Delete-relaxation estimates: h_add costs with best supporters, and the FF relaxed plan.

Action costs are counted "plus one" (as LAMA does) so that free actions still cost effort.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass
from typing import TYPE_CHECKING

from vgp.gps.ground import GroundTask

if TYPE_CHECKING:  # numpy loads on first use: `vgp --help` and `import vgp` stay light
    import numpy as np
    from numpy.typing import NDArray

INF = float("inf")


@dataclass
class Relaxed:
    """h_add cost of every fact from one state, and the action that reached it cheapest."""

    cost: dict[int, float]
    supporter: dict[int, int]

    def of(self, facts: frozenset[int] | set[int]) -> float:
        get = self.cost.get
        total = 0.0
        for f in facts:
            total += get(f, INF)
        return total


def h_add(
    gt: GroundTask, state: frozenset[int], unit: bool = False, until_goal: bool = False
) -> Relaxed:
    """h_add from ``state``; ``unit`` counts every action as 1 (plan length, not cost).

    ``until_goal`` stops once every goal fact is settled: costs above the goals' are then
    left out (infinite), which the relaxed plan never needs.
    """
    by_pre, adds, weights, pre_count = _tables(gt, unit)
    nfacts = len(gt.facts)
    best = [INF] * nfacts
    support = [-1] * nfacts
    for f in state:
        best[f] = 0.0
    remaining = list(pre_count)
    open_goals = gt.goal - state
    goals_left = len(open_goals) if until_goal else -1
    acc = [0.0] * len(adds)
    heap: list[tuple[float, int]] = [(0.0, f) for f in state]
    heapq.heapify(heap)
    done = bytearray(nfacts)
    push, pop = heapq.heappush, heapq.heappop
    for i in gt.no_pre:
        c = weights[i]
        for q in adds[i]:
            if c < best[q]:
                best[q] = c
                support[q] = i
                push(heap, (c, q))
    while heap:
        c, f = pop(heap)
        if done[f]:
            continue
        done[f] = 1
        if goals_left > 0 and f in open_goals:
            goals_left -= 1
            if goals_left == 0:
                break
        for i in by_pre[f]:
            a = acc[i] = acc[i] + c
            r = remaining[i] = remaining[i] - 1
            if r == 0:
                ci = a + weights[i]
                for q in adds[i]:
                    if ci < best[q]:
                        best[q] = ci
                        support[q] = i
                        push(heap, (ci, q))
    cost = {f: c for f, c in enumerate(best) if c != INF}
    supporter = {f: i for f, i in enumerate(support) if i >= 0}
    return Relaxed(cost, supporter)


def h_add_costs(gt: GroundTask, state: frozenset[int]) -> Relaxed:
    """The h_add costs of :func:`h_add` (action costs) by vectorised fixpoint iteration, with
    no supporters: for policies that only compare costs (several times faster on boards with
    thousands of actions). The h_add equations have one solution and the sums are of
    integers, so the costs are exactly those of :func:`h_add`."""
    import numpy as np

    pre_fact, pre_act, add_act, starts, add_facts, w = _arrays(gt)
    c = np.full(len(gt.facts), np.inf)
    c[list(state)] = 0.0
    for _ in range(len(gt.facts) + 1):
        a = np.bincount(pre_act, weights=c[pre_fact], minlength=len(w)) + w
        reached = np.minimum.reduceat(a[add_act], starts) if len(starts) else a[:0]
        new = c.copy()
        new[add_facts] = np.minimum(c[add_facts], reached)
        if np.array_equal(new, c):
            break
        c = new
    finite = np.flatnonzero(np.isfinite(c))
    return Relaxed(dict(zip(finite.tolist(), c[finite].tolist(), strict=True)), {})


def _arrays(gt: GroundTask) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64],
                                     NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
    import numpy as np

    cached = gt.cache.get("arrays")
    if cached is None:
        pre_fact: list[int] = []
        pre_act: list[int] = []
        pairs: list[tuple[int, int]] = []
        for i, act in enumerate(gt.actions):
            pre_fact.extend(act.pre)
            pre_act.extend([i] * len(act.pre))
            pairs.extend((f, i) for f in act.add)
        pairs.sort()
        facts = [f for f, _ in pairs]
        starts = [k for k in range(len(facts)) if k == 0 or facts[k] != facts[k - 1]]
        cached = gt.cache["arrays"] = (
            np.array(pre_fact, dtype=np.int64), np.array(pre_act, dtype=np.int64),
            np.array([i for _, i in pairs], dtype=np.int64), np.array(starts, dtype=np.int64),
            np.array([facts[k] for k in starts], dtype=np.int64),
            np.array([float(a.cost + 1) for a in gt.actions]),
        )
    return cached


def _tables(
    gt: GroundTask, unit: bool
) -> tuple[list[tuple[int, ...]], list[tuple[int, ...]], list[float], list[int]]:
    """Per-task arrays for h_add (actions by precondition, add lists, weights), built once:
    list indexing instead of dict look-ups in the inner loop."""
    key = "unit" if unit else "cost"
    cached = gt.cache.get(key)
    if cached is None:
        by_pre: list[tuple[int, ...]] = [()] * len(gt.facts)
        for f, acts in gt.by_pre.items():
            by_pre[f] = tuple(acts)
        adds = [tuple(a.add) for a in gt.actions]
        weights = [1.0 if unit else float(a.cost + 1) for a in gt.actions]
        cached = gt.cache[key] = (by_pre, adds, weights, list(gt.pre_count))
    return cached


def relaxed_plan(gt: GroundTask, state: frozenset[int], rx: Relaxed) -> list[int] | None:
    """The FF relaxed plan by best supporters; ``None`` when a goal is unreachable."""
    if rx.of(gt.goal) == INF:
        return None
    plan: list[int] = []
    chosen: set[int] = set()
    stack = [g for g in gt.goal if g not in state]
    seen: set[int] = set(stack)
    while stack:
        f = stack.pop()
        i = rx.supporter[f]
        if i in chosen:
            continue
        chosen.add(i)
        plan.append(i)
        for p in gt.actions[i].pre:
            if p not in state and p not in seen:
                seen.add(p)
                stack.append(p)
    return plan


def h_ff(gt: GroundTask, state: frozenset[int], rx: Relaxed, unit: bool = False) -> float:
    plan = relaxed_plan(gt, state, rx)
    if plan is None:
        return INF
    return float(len(plan)) if unit else float(sum(gt.actions[i].cost + 1 for i in plan))
