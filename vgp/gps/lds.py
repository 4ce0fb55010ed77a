"""Limited-discrepancy probes over the policy's ordered goal choices.

The first plan follows the policy's first choice at every state. A probe departs from it once:
at one state of the incumbent it works on the policy's 2nd (3rd, ...) top-level goal instead —
found by asking the policy again with its earlier choices removed — takes the first action
the means-ends descent gives for that goal, and from there lets depth-first search in the
policy's order finish the plan. Departures are tried at the incumbent's costliest steps first.
Only the public engine interfaces are used (``Policy``, ``Context``, ``means_ends``, ``dfs``),
so any domain's rules steer the probes; domain knowledge stays in the rule file.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Iterator

from vgp.gps.ground import GroundTask
from vgp.gps.heuristics import h_add
from vgp.gps.policy import Context, EstimatePolicy, Goal, Policy
from vgp.gps.search import Limits, Status, dfs, means_ends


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


def _context(gt: GroundTask, state: frozenset[int], policy: Policy) -> Context:
    rx = h_add(gt, state) if getattr(policy, "needs_estimate", True) else None
    return Context(gt, state, rx)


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


def alternatives(gt: GroundTask, state: frozenset[int], policy: Policy, depth: int = 3
                 ) -> list[int]:
    """First actions of the means-ends descent for the policy's 2nd..``depth``-th goals."""
    out: list[int] = []
    first = means_ends(_context(gt, state, policy), policy)[:1]
    for g in ranked_goals(gt, state, policy, depth)[1:]:
        leaves = means_ends(_context(gt, state, policy), _Forced(policy, g))
        for a in leaves[:1]:
            if a not in out and a not in first:
                out.append(a)
    return out


def probes(
    gt: GroundTask, steps: list[int], policy: Policy | None, deadline: float,
    depth: int = 3, node_limit: int = 20_000,
) -> Iterator[list[int]]:
    """Plans that depart once from ``steps`` (see the module docstring), costliest step first."""
    policy = policy or EstimatePolicy()
    states = [gt.init]
    for i in steps:
        states.append(gt.apply(states[-1], i))
    order = sorted(range(len(steps)), key=lambda k: (-gt.actions[steps[k]].cost, k))
    use_estimate = getattr(policy, "needs_estimate", True)
    for k in order:
        if time.monotonic() > deadline:
            return
        for a in alternatives(gt, states[k], policy, depth):
            start = gt.apply(states[k], a)
            if start in states[:k + 1]:
                continue
            sub = copy.copy(gt)  # the same task from another state; shares the indexes
            sub.init = start
            left = deadline - time.monotonic()
            if left <= 0:
                return
            res = dfs(sub, policy, Limits(time_s=left, nodes=node_limit),
                      use_estimate=use_estimate)
            if res.status is Status.SOLVED:
                yield [*steps[:k], a, *res.steps]
