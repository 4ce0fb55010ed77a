"""Limited-discrepancy probes over the policy's ordered choices.

The first plan follows the policy's first choice at every decision. A probe departs from it
once: at one state of the incumbent the means-ends descent takes the policy's 2nd (3rd, ...)
candidate at one decision instead of its 1st — a top-level goal (found by asking the policy
again with its earlier choices removed), an operator, or the bindings of an operator (in
block relocation only the next retrieval is a valid goal, and the useful alternatives are a
relocation's destinations) — takes the first action that descent gives, and from there the
policy's first choices finish the plan (depth-first search in the policy's order where they
loop or dead-end), abandoned once it costs as much as the incumbent. Departures are tried at
the incumbent's costliest steps first; at a step, goal departures, then operator and
bindings ones, lower ranks first. Only the public engine interfaces are used (``Policy``,
``Context``, ``means_ends``, ``dfs``), so any domain's rules steer the probes; domain
knowledge stays in the rule file.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import TypeVar

from vgp.gps.ground import GroundTask
from vgp.gps.heuristics import INF, h_add, h_add_costs
from vgp.gps.policy import Context, EstimatePolicy, Goal, Policy
from vgp.gps.search import Limits, dfs, means_ends
from vgp.gps.status import Status

T = TypeVar("T")


@dataclass
class Cache:
    """What probes learn about states, shared between calls (the incumbent changes, the
    states it passes through mostly do not): the policy's first action at a state (the means-
    ends descent is deterministic), the departures found at a state, and the completions found
    from start states (None: none within the node limit)."""

    first: dict[frozenset[int], int | None] = field(default_factory=dict)
    departures: dict[tuple[frozenset[int], int, bool], list[int]] = field(default_factory=dict)
    completions: dict[frozenset[int], list[int] | None] = field(default_factory=dict)


class _Forced:
    """``policy`` with its top-level goal choice forced to one goal."""

    def __init__(self, policy: Policy, goal: Goal) -> None:
        self.policy = policy
        self.goal = goal
        self.needs_estimate = getattr(policy, "needs_estimate", True)

    def goals(self, ctx: Context, candidates: list[Goal]) -> list[Goal]:
        if not ctx.stack and self.goal in candidates:
            return [self.goal]
        return self.policy.goals(ctx, candidates)

    def operators(self, ctx: Context, goal: Goal, candidates: list[str]) -> list[str]:
        return self.policy.operators(ctx, goal, candidates)

    def bindings(self, ctx: Context, goal: Goal, operator: str, candidates: list[int]
                 ) -> list[int]:
        return self.policy.bindings(ctx, goal, operator, candidates)

    def apply_first(self, ctx: Context, action: int) -> bool:
        return self.policy.apply_first(ctx, action)


class _Memo:
    """``policy`` remembering its answers at one state: the descents of one state's probes
    ask the same questions up to their departure, and the rules' answers depend only on the
    state, the goal stack and the question."""

    def __init__(self, policy: Policy) -> None:
        self.policy = policy
        self.needs_estimate = getattr(policy, "needs_estimate", True)
        self.lazy_estimate = getattr(policy, "lazy_estimate", False)
        self.ints: dict[tuple[object, ...], list[int]] = {}  # goals and bindings
        self.ops: dict[tuple[object, ...], list[str]] = {}
        self.apply: dict[tuple[object, ...], bool] = {}

    def goals(self, ctx: Context, candidates: list[Goal]) -> list[Goal]:
        key = ("g", ctx.stack, tuple(candidates))
        if key not in self.ints:
            self.ints[key] = self.policy.goals(ctx, candidates)
        return list(self.ints[key])

    def operators(self, ctx: Context, goal: Goal, candidates: list[str]) -> list[str]:
        key = (ctx.stack, goal, tuple(candidates))
        if key not in self.ops:
            self.ops[key] = self.policy.operators(ctx, goal, candidates)
        return list(self.ops[key])

    def bindings(self, ctx: Context, goal: Goal, operator: str, candidates: list[int]
                 ) -> list[int]:
        key = ("b", ctx.stack, goal, operator, tuple(candidates))
        if key not in self.ints:
            self.ints[key] = self.policy.bindings(ctx, goal, operator, candidates)
        return list(self.ints[key])

    def apply_first(self, ctx: Context, action: int) -> bool:
        key = (ctx.stack, ctx.goal, action)
        if key not in self.apply:
            self.apply[key] = self.policy.apply_first(ctx, action)
        return self.apply[key]


class _Departure:
    """``policy``, except that at the ``n``-th operator or bindings decision (``kind``) of a
    descent its ``rank``-th candidate (0-based) comes first. It records how many candidates
    each decision of that kind offered (``sizes``): a pass with ``n = -1`` lists the decisions
    a departure can take. The descent is deterministic, so the decisions before the ``n``-th
    are the same in every pass."""

    def __init__(self, policy: Policy, kind: str, n: int = -1, rank: int = 0) -> None:
        self.policy = policy
        self.kind, self.n, self.rank = kind, n, rank
        self.sizes: list[int] = []
        self.needs_estimate = getattr(policy, "needs_estimate", True)

    def goals(self, ctx: Context, candidates: list[Goal]) -> list[Goal]:
        return self.policy.goals(ctx, candidates)

    def operators(self, ctx: Context, goal: Goal, candidates: list[str]) -> list[str]:
        out = self.policy.operators(ctx, goal, candidates)
        return self._reorder(out) if self.kind == "operator" else out

    def bindings(self, ctx: Context, goal: Goal, operator: str, candidates: list[int]
                 ) -> list[int]:
        out = self.policy.bindings(ctx, goal, operator, candidates)
        return self._reorder(out) if self.kind == "bindings" else out

    def apply_first(self, ctx: Context, action: int) -> bool:
        return self.policy.apply_first(ctx, action)

    def _reorder(self, out: list[T]) -> list[T]:
        n = len(self.sizes)
        self.sizes.append(len(out))
        if n == self.n and 0 < self.rank < len(out):
            return [out[self.rank], *out[:self.rank], *out[self.rank + 1:]]
        return out


def _context(gt: GroundTask, state: frozenset[int], policy: Policy) -> Context:
    """The context depth-first search gives the policy: the estimate computed now, on first
    use (``lazy_estimate``) or never (``needs_estimate`` False)."""
    if not getattr(policy, "needs_estimate", True):
        return Context(gt, state, None)
    if getattr(policy, "lazy_estimate", False):
        return Context(gt, state, None, estimate_fn=lambda: h_add_costs(gt, state))
    return Context(gt, state, h_add(gt, state))


def ranked_goals(gt: GroundTask, state: frozenset[int], policy: Policy, depth: int
                 ) -> list[Goal]:
    """The pending top-level goals in the policy's order, up to ``depth`` of them: the
    policy's choice, then its choice among the rest, and so on."""
    pending: list[Goal] = [g for g in gt.goal if g not in state]
    pending += [-(n + 1) for n in gt.goal_neg if n in state]
    out: list[Goal] = []
    while pending and len(out) < depth:
        ctx = _context(gt, state, policy)
        chosen = policy.goals(ctx, list(pending))
        if not chosen:
            break
        out.append(chosen[0])
        pending.remove(chosen[0])
    return out


def alternatives(gt: GroundTask, state: frozenset[int], policy: Policy, depth: int = 3,
                 ctx: Context | None = None) -> list[int]:
    """First actions of the means-ends descent for the policy's 2nd..``depth``-th goals.
    ``ctx``: the state's context, shared by the descents (the estimate is computed once)."""
    ctx = ctx or _context(gt, state, policy)
    out: list[int] = []
    first = means_ends(ctx, policy)[:1]
    for g in ranked_goals(gt, state, policy, depth)[1:]:
        leaves = means_ends(ctx, _Forced(policy, g))
        for a in leaves[:1]:
            if a not in out and a not in first:
                out.append(a)
    return out


def choice_alternatives(gt: GroundTask, state: frozenset[int], policy: Policy,
                        depth: int = 3, ctx: Context | None = None) -> list[int]:
    """First actions of the means-ends descents that take the policy's 2nd..``depth``-th
    operator or bindings at one decision: the descent's earlier decisions first (the ones
    nearest the top-level goal), operators before bindings at the same place, by rank."""
    ctx = ctx or _context(gt, state, policy)
    first = means_ends(ctx, policy)[:1]
    out: list[int] = []
    for kind in ("operator", "bindings"):
        plain = _Departure(policy, kind)
        means_ends(ctx, plain)
        for n, size in enumerate(plain.sizes):
            for rank in range(1, min(depth, size)):
                leaves = means_ends(ctx, _Departure(policy, kind, n, rank))
                for a in leaves[:1]:
                    if a not in out and a not in first:
                        out.append(a)
    return out


def _cost(gt: GroundTask, i: int) -> int:
    return gt.actions[i].cost if gt.task.has_costs else 1


def complete(
    gt: GroundTask, start: frozenset[int], policy: Policy, deadline: float,
    bound: float = float("inf"), node_limit: int = 20_000, cache: Cache | None = None,
) -> list[int] | None:
    """The policy's plan from ``start``: its first action at each state, as depth-first
    search takes it, while that neither loops nor dead-ends; from there depth-first search
    itself. None when none is found, or when its cost reaches ``bound`` (branch and bound:
    a probe no cheaper than the incumbent is abandoned as soon as it is known to be)."""
    cache = cache or Cache()
    if start in cache.completions:
        done = cache.completions[start]
        return done if done is not None and sum(_cost(gt, i) for i in done) < bound else None
    steps: list[int] = []
    cost = 0
    state = start
    seen = {start}
    while not gt.is_goal(state):
        if time.monotonic() > deadline:
            return None
        if state in cache.first:
            a = cache.first[state]
        else:
            leaves = means_ends(_context(gt, state, policy), policy)
            a = cache.first[state] = leaves[0] if leaves else None
        nxt = gt.apply(state, a) if a is not None else None
        if nxt is None or nxt in seen:  # the first choice fails here: search from here
            sub = copy.copy(gt)  # the same task from another state; shares the indexes
            sub.init = state
            res = dfs(sub, policy, Limits(time_s=max(0.0, deadline - time.monotonic()),
                                          nodes=node_limit),
                      use_estimate=getattr(policy, "needs_estimate", True))
            if res.status is not Status.SOLVED:
                if time.monotonic() <= deadline:  # a fact about the state, not the clock
                    cache.completions[start] = None
                return None
            steps += res.steps
            cost += sum(_cost(gt, i) for i in res.steps)
            break
        assert a is not None
        cost += _cost(gt, a)
        if cost >= bound:
            return None
        steps.append(a)
        state = nxt
        seen.add(state)
    if cost >= bound:
        return None
    cache.completions[start] = steps
    return steps


def probes(
    gt: GroundTask, steps: list[int], policy: Policy | None, deadline: float,
    depth: int = 3, node_limit: int = 20_000, choices: bool = True,
    cache: Cache | None = None, bound: float | None = None,
) -> Iterator[list[int]]:
    """Plans that depart once from ``steps`` (see the module docstring), costliest step first.

    ``choices``: operator and bindings departures too, not only goal ones. ``cache``: shared
    between calls (see ``Cache``). ``bound``: only plans cheaper than it."""
    policy = policy or EstimatePolicy()
    cache = cache or Cache()
    states = [gt.init]
    prefix = [0]
    for i in steps:
        states.append(gt.apply(states[-1], i))
        prefix.append(prefix[-1] + _cost(gt, i))
    order = sorted(range(len(steps)), key=lambda k: (-gt.actions[steps[k]].cost, k))
    for k in order:
        if time.monotonic() > deadline:
            return
        key = (states[k], depth, choices)
        if key not in cache.departures:
            ctx = _context(gt, states[k], policy)
            asked = _Memo(policy)
            alts = alternatives(gt, states[k], asked, depth, ctx)
            if choices:
                alts += [a for a in choice_alternatives(gt, states[k], asked, depth, ctx)
                         if a not in alts]
            cache.departures[key] = alts
        alts = [a for a in cache.departures[key] if a != steps[k]]
        for a in alts:
            start = gt.apply(states[k], a)
            if start in states[:k + 1]:
                continue
            left = INF if bound is None else bound - prefix[k] - _cost(gt, a)
            if left <= 0:
                continue
            if time.monotonic() > deadline:
                return
            rest = complete(gt, start, policy, deadline, left, node_limit, cache)
            if rest is not None:
                yield [*steps[:k], a, *rest]
