"""Choice points of the means-ends engine and the policies that order them.

At every node the engine asks, in GPS/PRODIGY order: which pending **goal** to work on, which
**operator** can achieve it, which **bindings** (ground instance) of that operator, and whether
to **apply** an applicable instance now or keep subgoaling. A policy may keep only some
candidates (select), drop some (reject) and order the rest (prefer); the control-rule DSL is one
such policy. Whatever a policy answers, every plan is still checked by the validator.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

from vgp.gps.ground import GroundAction, GroundTask
from vgp.gps.heuristics import INF, Relaxed
from vgp.gps.task import Atom

Goal = int  # a fact id f to make true, or -(f + 1) to make false


def goal_fact(goal: Goal) -> tuple[int, bool]:
    """The fact id of ``goal`` and whether it is to be made true."""
    return (goal, True) if goal >= 0 else (-goal - 1, False)


@dataclass
class Context:
    """What a policy may look at while it decides."""

    gt: GroundTask
    state: frozenset[int]
    relaxed: Relaxed | None
    stack: tuple[Goal, ...] = ()  # the goals above the current one, outermost first
    goal: Goal | None = None  # the goal being decided for (set before apply_first)
    counts: dict[str, int] = field(default_factory=dict)  # decisions taken, by kind
    memo: dict[int, tuple[float, int]] = field(default_factory=dict)  # per-state estimates
    estimate_fn: Callable[[], Relaxed] | None = None  # computes ``relaxed`` on first use

    def estimate(self) -> Relaxed | None:
        """The h_add estimate of the state: ``relaxed``, computed now if it is lazy."""
        if self.relaxed is None and self.estimate_fn is not None:
            self.relaxed = self.estimate_fn()
            self.estimate_fn = None
        return self.relaxed

    def atom(self, goal: Goal) -> tuple[Atom, bool]:
        f, positive = goal_fact(goal)
        return self.gt.facts[f], positive

    def holds(self, atom: Atom) -> bool:
        f = self.gt.fact_id.get(atom)
        return f is not None and f in self.state

    def action(self, i: int) -> GroundAction:
        return self.gt.actions[i]


class Policy(Protocol):
    """Orders and filters the candidates at each choice point.

    A policy may set ``needs_estimate = False`` when it decides without the h_add estimate;
    depth-first search then skips computing it. With ``lazy_estimate = True`` depth-first
    search computes it only when the policy asks (``Context.estimate``), and so no longer
    prunes the states where it proves the goal unreachable.
    """

    def goals(self, ctx: Context, candidates: list[Goal]) -> list[Goal]: ...

    def operators(self, ctx: Context, goal: Goal, candidates: list[str]) -> list[str]: ...

    def bindings(self, ctx: Context, goal: Goal, operator: str, candidates: list[int]) -> list[int]:
        ...

    def apply_first(self, ctx: Context, action: int) -> bool: ...


class EstimatePolicy:
    """Domain-independent default: cheapest first by the h_add estimate of the current state.

    Goals: the cheapest pending goal first (easiest first keeps early progress); operators and
    bindings: by the estimated cost of their missing preconditions plus their own cost, then
    by how many achieved goals they would undo (protection); applicable instances are applied
    at once.
    """

    def goals(self, ctx: Context, candidates: list[Goal]) -> list[Goal]:
        rx = ctx.estimate() if len(candidates) > 1 else None
        if rx is None:
            return candidates
        return sorted(candidates, key=lambda g: rx.cost.get(goal_fact(g)[0], INF) if g >= 0 else 0)

    def operators(self, ctx: Context, goal: Goal, candidates: list[str]) -> list[str]:
        if len(candidates) <= 1 or ctx.estimate() is None:
            return candidates
        best = self._estimate_achievers(ctx, goal)
        return sorted(candidates, key=lambda n: best.get(n, (INF, 0)))

    def bindings(self, ctx: Context, goal: Goal, operator: str, candidates: list[int]) -> list[int]:
        if len(candidates) <= 1 or ctx.estimate() is None:
            return candidates
        if any(i not in ctx.memo for i in candidates):
            self._estimate_achievers(ctx, goal)
        return sorted(candidates, key=ctx.memo.__getitem__)

    def apply_first(self, ctx: Context, action: int) -> bool:
        return True

    @staticmethod
    def _estimate_achievers(ctx: Context, goal: Goal) -> dict[str, tuple[float, int]]:
        """Estimate every instance achieving ``goal`` into ``ctx.memo``; best per operator."""
        assert ctx.relaxed is not None
        f, positive = goal_fact(goal)
        memo, actions, of = ctx.memo, ctx.gt.actions, ctx.relaxed.of
        achieved = ctx.gt.goal & ctx.state
        best: dict[str, tuple[float, int]] = {}
        for i in (ctx.gt.achievers if positive else ctx.gt.deleters).get(f, []):
            est = memo.get(i)
            a = actions[i]
            if est is None:
                est = memo[i] = (of(a.pre) + a.cost, len(a.delete & achieved))
            if a.name not in best or est < best[a.name]:
                best[a.name] = est
        return best
