"""The means-ends engine: GPS-style goal/operator/binding choices inside a state-space search.

At each state the engine runs a means-ends descent (``means_ends``): take a pending goal, an
operator and bindings that achieve it; an instance whose preconditions hold is a candidate to
apply, otherwise its missing preconditions become subgoals (goal loops cut). The applicable
instances found this way are the state's preferred successors, in the policy's order.

Two strategies search over those successors:
- ``gbfs``: lazy greedy best-first on the FF estimate (unit costs: plan length guides the
  search, action costs order the choices) with a preferred-successor queue (the default
  without control rules);
- ``dfs``: depth-first with backtracking in the policy's order, the classic PRODIGY regime that
  control rules steer (the first plan is the rules' greedy plan).
Both remember visited states, fall back to every applicable action after the preferred ones
(so an exhausted space proves there is no plan), and stop at a node or time limit.
"""

from __future__ import annotations

import heapq
import itertools
import time
from collections.abc import Iterator
from dataclasses import dataclass, field

from vgp.gps.ground import GroundTask
from vgp.gps.heuristics import INF, Relaxed, h_add, h_add_costs, relaxed_plan
from vgp.gps.policy import Context, EstimatePolicy, Goal, Policy, goal_fact
from vgp.gps.status import Status
from vgp.gps.task import gc_paused
from vgp.model.plan import Action


@dataclass
class SearchResult:
    status: Status
    plan: list[Action] = field(default_factory=list)
    steps: list[int] = field(default_factory=list)  # ground action ids of ``plan``
    cost: int | None = None
    nodes: int = 0  # states expanded
    generated: int = 0
    time_s: float = 0.0
    decisions: dict[str, int] = field(default_factory=dict)
    first_cost: int | None = None  # cost of the first plan, before improvement
    first_time_s: float | None = None  # when the first plan was there (from the call's start)


@dataclass(frozen=True)
class Limits:
    time_s: float | None = None
    nodes: int | None = None

    def deadline(self, start: float) -> float:
        return start + self.time_s if self.time_s is not None else INF


def means_ends(ctx: Context, policy: Policy) -> list[int]:
    """Applicable actions reachable by means-ends descent from the unsatisfied goals, in order.

    Per goal, the policy's first instance is taken, as GPS does: applied when its preconditions
    hold, else its missing preconditions become subgoals. An instance that needs a goal already
    on the stack is a goal loop and the next one is taken instead. The other instances are
    the search's alternatives (backtracking), not the descent's, so the candidates stay few
    and focused.
    """
    gt, state = ctx.gt, ctx.state
    actions = gt.actions
    leaves: list[int] = []
    deferred: list[int] = []
    seen_leaf: set[int] = set()
    visited: set[Goal] = set()
    counts = ctx.counts

    grouped: dict[Goal, dict[str, list[int]]] = gt.cache.setdefault("achievers-by-op", {})

    def achieve(goal: Goal, stack: tuple[Goal, ...]) -> None:
        by_op = grouped.get(goal)
        if by_op is None:  # the goal's achievers by operator: static, grouped once per task
            f, positive = goal_fact(goal)
            by_op = grouped[goal] = {}
            for i in gt.achievers.get(f, []) if positive else gt.deleters.get(f, []):
                by_op.setdefault(actions[i].name, []).append(i)
        if not by_op:
            return
        ctx.stack = stack
        ordered: list[int] = []
        for op in policy.operators(ctx, goal, list(by_op)):
            counts["operator"] = counts.get("operator", 0) + 1
            ordered.extend(policy.bindings(ctx, goal, op, list(by_op[op])))
        counts["bindings"] = counts.get("bindings", 0) + len(ordered)
        for i in ordered:  # the policy's first choice that is not a goal loop
            a = actions[i]
            if a.pre <= state and not (a.neg & state):
                if i not in seen_leaf:
                    seen_leaf.add(i)
                    ctx.goal = goal
                    (leaves if policy.apply_first(ctx, i) else deferred).append(i)
                return
            missing: list[Goal] = [p for p in a.pre if p not in state]
            missing += [-(n + 1) for n in a.neg if n in state]
            if goal in missing or any(m in stack for m in missing):
                counts["goal-loop"] = counts.get("goal-loop", 0) + 1
                continue
            ctx.stack = (*stack, goal)
            for sub in policy.goals(ctx, missing):
                counts["goal"] = counts.get("goal", 0) + 1
                if sub in visited:  # already expanded in this descent
                    continue
                visited.add(sub)
                achieve(sub, (*stack, goal))  # noqa: F821 - emptied only after the descent
            ctx.stack = stack
            return

    pending: list[Goal] = [g for g in gt.goal if g not in state]
    pending += [-(n + 1) for n in gt.goal_neg if n in state]
    ctx.stack = ()
    for g in policy.goals(ctx, pending):
        counts["goal"] = counts.get("goal", 0) + 1
        if g not in visited:
            visited.add(g)
            achieve(g, ())
    # ``achieve`` refers to itself through its closure: a reference cycle that would keep
    # this descent's lists for the cyclic collector. Emptying the cell frees them now.
    del achieve
    return leaves + deferred


def applicable(gt: GroundTask, state: frozenset[int]) -> Iterator[int]:
    """The actions applicable in ``state``: those without preconditions, then the others in
    the order of their first precondition in ``state``'s iteration (and of the action in that
    fact's ``by_pre`` list) — the order callers' tie-breaks depend on."""
    actions = gt.actions
    for i in gt.no_pre:
        if not (actions[i].neg & state):
            yield i
    trigger, pos = _triggers(gt)
    found: list[int] = []
    for f in state:
        for i in trigger[f]:
            a = actions[i]
            if a.pre <= state and not (a.neg & state):
                found.append(i)
    if len(found) > 1:
        rank = {f: k for k, f in enumerate(state)}
        found.sort(key=lambda i: min((rank[p], pos[(p, i)]) for p in actions[i].pre))
    yield from found


def _triggers(gt: GroundTask) -> tuple[list[tuple[int, ...]], dict[tuple[int, int], int]]:
    """Each action listed under one precondition only, the one needed by the fewest actions:
    a state's applicable actions are then found by testing few candidates (8x8 boards: about
    a fifth), not every action sharing a fact with the state. Also each action's position in
    each of its preconditions' ``by_pre`` lists, to restore the order."""
    cached = gt.cache.get("triggers")
    if cached is None:
        trigger: list[list[int]] = [[] for _ in gt.facts]
        pos: dict[tuple[int, int], int] = {}
        for f, acts in gt.by_pre.items():
            for k, i in enumerate(acts):
                pos[(f, i)] = k
        for i, a in enumerate(gt.actions):
            if a.pre:
                t = min(a.pre, key=lambda f: (len(gt.by_pre[f]), f))
                trigger[t].append(i)
        cached = gt.cache["triggers"] = ([tuple(t) for t in trigger], pos)
    return cached


def plan_of(gt: GroundTask, steps: list[int]) -> tuple[list[Action], int]:
    """The plan's actions and cost (action costs, or its length when the task has none)."""
    acts = [Action(gt.actions[i].name, gt.actions[i].args) for i in steps]
    cost = sum(gt.actions[i].cost for i in steps) if gt.task.has_costs else len(steps)
    return acts, cost


def _extract(
    gt: GroundTask, parents: dict[frozenset[int], tuple[frozenset[int], int] | None],
    goal_state: frozenset[int],
) -> list[int]:
    steps: list[int] = []
    s = goal_state
    while True:
        link = parents[s]
        if link is None:
            break
        s, i = link
        steps.append(i)
    steps.reverse()
    return steps


def gbfs(gt: GroundTask, policy: Policy | None = None, limits: Limits = Limits()) -> SearchResult:
    """Lazy greedy best-first search on h_FF, preferred successors from the means-ends descent."""
    with gc_paused():
        return _gbfs(gt, policy, limits)


def _gbfs(gt: GroundTask, policy: Policy | None, limits: Limits) -> SearchResult:
    policy = policy or EstimatePolicy()
    start_t = time.monotonic()
    deadline = limits.deadline(start_t)
    counts: dict[str, int] = {}
    parents: dict[frozenset[int], tuple[frozenset[int], int] | None] = {}
    # Entries: (key, tie, parent state or None, action or -1); the key is the parent's h.
    open_pref: list[tuple[float, int, frozenset[int] | None, int]] = [(0.0, 0, None, -1)]
    open_all: list[tuple[float, int, frozenset[int] | None, int]] = [(0.0, 0, None, -1)]
    tie = 1
    boost = 0
    turn = 0
    best_h = INF
    nodes = generated = 0
    while open_pref or open_all:
        if (limits.nodes is not None and nodes >= limits.nodes) or time.monotonic() > deadline:
            return SearchResult(Status.TIMEOUT, nodes=nodes, generated=generated,
                                time_s=time.monotonic() - start_t, decisions=counts)
        use_pref = bool(open_pref) and (boost > 0 or turn % 2 == 0 or not open_all)
        turn += 1
        if use_pref:
            boost = max(0, boost - 1)
            _, _, parent, i = heapq.heappop(open_pref)
        else:
            _, _, parent, i = heapq.heappop(open_all)
        state = gt.init if parent is None else gt.apply(parent, i)
        if state in parents:
            continue
        parents[state] = None if parent is None else (parent, i)
        nodes += 1
        rx = h_add(gt, state, unit=True, until_goal=True)
        rplan = relaxed_plan(gt, state, rx)
        if rplan is None:
            continue
        h = float(len(rplan))
        if gt.is_goal(state):
            steps = _extract(gt, parents, state)
            plan, cost = plan_of(gt, steps)
            return SearchResult(Status.SOLVED, plan, steps, cost, nodes, generated,
                                time.monotonic() - start_t, counts)
        if h < best_h:
            best_h = h
            boost += 1000
        ctx = Context(gt, state, rx, counts=counts)
        preferred = means_ends(ctx, policy)
        pref_set = set(preferred)
        # FF's helpful actions complete the means-ends candidates: the relaxed plan sees
        # interactions between goals that a goal-by-goal descent misses.
        for j in rplan:
            if j not in pref_set and gt.applicable(state, j):
                preferred.append(j)
                pref_set.add(j)
        for j in preferred:
            heapq.heappush(open_pref, (h, tie, state, j))
            tie += 1
        for j in applicable(gt, state):
            if j not in pref_set:
                heapq.heappush(open_all, (h, tie, state, j))
                tie += 1
        for j in preferred:
            heapq.heappush(open_all, (h, tie, state, j))
            tie += 1
        generated += len(preferred)
    return SearchResult(Status.UNSOLVABLE, nodes=nodes, generated=generated,
                        time_s=time.monotonic() - start_t, decisions=counts)


def dfs(
    gt: GroundTask, policy: Policy | None = None, limits: Limits = Limits(),
    use_estimate: bool = True,
) -> SearchResult:
    """Depth-first search with backtracking in the policy's order; first plan found."""
    with gc_paused():
        return _dfs(gt, policy, limits, use_estimate)


def _dfs(
    gt: GroundTask, policy: Policy | None, limits: Limits, use_estimate: bool
) -> SearchResult:
    policy = policy or EstimatePolicy()
    start_t = time.monotonic()
    deadline = limits.deadline(start_t)
    counts: dict[str, int] = {}
    parents: dict[frozenset[int], tuple[frozenset[int], int] | None] = {gt.init: None}
    stack: list[tuple[frozenset[int], Iterator[int]]] = []
    nodes = generated = 0

    lazy = use_estimate and getattr(policy, "lazy_estimate", False)

    def successors(state: frozenset[int]) -> Iterator[int]:
        rx: Relaxed | None = h_add(gt, state) if use_estimate and not lazy else None
        if rx is not None and rx.of(gt.goal) == INF:
            return
        ctx = Context(gt, state, rx, counts=counts,
                      estimate_fn=(lambda: h_add_costs(gt, state)) if lazy else None)
        preferred = means_ends(ctx, policy)
        if not preferred and lazy and _dead_end(ctx):
            return
        pref = set(preferred)
        for n, j in enumerate(itertools.chain(preferred, (
                i for i in applicable(gt, state) if i not in pref))):
            # Lazily, a dead end is detected when the search comes back to the state for
            # a second successor: free along the rules' greedy path, and a dead region is
            # still left after one descent instead of being searched.
            if n == 1 and lazy and _dead_end(ctx):
                return
            yield j

    def _dead_end(ctx: Context) -> bool:
        rx = ctx.estimate()
        return rx is not None and rx.of(gt.goal) == INF

    if gt.is_goal(gt.init):
        return SearchResult(Status.SOLVED, [], [], 0, 0, 0, time.monotonic() - start_t, counts)
    stack.append((gt.init, successors(gt.init)))
    nodes = 1
    while stack:
        if (limits.nodes is not None and nodes >= limits.nodes) or time.monotonic() > deadline:
            return SearchResult(Status.TIMEOUT, nodes=nodes, generated=generated,
                                time_s=time.monotonic() - start_t, decisions=counts)
        state, it = stack[-1]
        j = next(it, None)
        if j is None:
            stack.pop()
            continue
        generated += 1
        child = gt.apply(state, j)
        if child in parents:
            continue
        parents[child] = (state, j)
        if gt.is_goal(child):
            steps = _extract(gt, parents, child)
            plan, cost = plan_of(gt, steps)
            return SearchResult(Status.SOLVED, plan, steps, cost, nodes, generated,
                                time.monotonic() - start_t, counts)
        nodes += 1
        stack.append((child, successors(child)))
    return SearchResult(Status.UNSOLVABLE, nodes=nodes, generated=generated,
                        time_s=time.monotonic() - start_t, decisions=counts)
