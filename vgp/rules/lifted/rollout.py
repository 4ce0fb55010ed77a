"""Rule-guided pilot (rollout) and beam search over the lifted descent's choices.

The children of a state are the instances the descent reaches from it, in the rules' order
(:meth:`LiftedPlanner.leaves`); the first is the descent's own choice. Neither search knows
the domain: the rules rank, the rule file's ``(:lower-bound E)`` (if any) judges.

- :func:`pilot`: the pilot method (Duin & Voss 1999). At each state, each of the top ``k``
  children is completed by the descent's first choices (a greedy rollout) and the child
  whose completion is cheapest is taken (ties: the rules' order). The best complete plan
  seen is kept throughout: it is the committed steps plus the chosen child's completion, so
  wherever the search stops, its plan is no worse than the plain descent's.
- :func:`beam`: per depth, the ``width`` best states by cost so far plus the lower bound
  (ties: the parent's rank, then the rules' order), each expanded into its top ``width``
  children, duplicate states dropped. Width 1 is the descent itself.

Both count expansions (``leaves`` calls) and stop at ``max_nodes`` of them or the deadline,
whichever comes first: with a node budget the result does not depend on the machine.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

from vgp.gps.replay import replay
from vgp.gps.task import Atom, Operator, Task, gc_paused
from vgp.model.plan import Action
from vgp.rules import ast
from vgp.rules.ast import RuleSet
from vgp.rules.evaluate import Env
from vgp.rules.lifted.descent import LiftedPlanner, LiftedResult, Undo
from vgp.rules.lifted.state import OutOfTime

Step = tuple[Operator, Env]
Key = tuple[str, tuple[str, ...]]
# A rollout checks the bound every this many steps: an estimate costs about as much as a
# step of the descent (a 5x6 bay: 12 ms against 8), a hopeless rollout runs dozens of steps.
BOUND_EVERY = 2


@dataclass
class RolloutStats:
    nodes: int = 0  # expansions: a state's children generated
    rollouts: int = 0  # greedy completions run
    cut_by_bound: int = 0  # children not completed: cost + bound reaches the best plan
    runs: int = 0  # searches run (anytime: one per width)
    width: int = 0  # the last run's k or W
    complete: bool = False  # the last run ended by itself, not at a limit
    saturated: bool = False  # the last run met a state with as many children as its width

    def as_dict(self) -> dict[str, int | bool]:
        return {"nodes": self.nodes, "rollouts": self.rollouts,
                "cut-by-bound": self.cut_by_bound, "runs": self.runs, "width": self.width,
                "complete": self.complete}


class _Stop(Exception):
    pass


def _key(step: Step) -> Key:
    op, b = step
    return op.name, tuple(b[v] for v in op.variables)


class _Search:
    """What both searches share: the planner, its budget, step costs and moves."""

    def __init__(self, lp: LiftedPlanner, deadline: float | None, max_nodes: int | None,
                 stats: RolloutStats) -> None:
        self.lp, self.task = lp, lp.task
        self.deadline, self.max_nodes, self.stats = deadline, max_nodes, stats
        # as the lifted descent's step limit: a rollout this long is given up
        self.max_depth = 50 * (len(lp.task.goal) + len(lp.task.goal_neg) + 10)
        self.bound: ast.Expr | None = lp.lower_bound
        self.statics = lp.task.static_predicates()

    def cost(self, step: Step) -> int:
        return self.task.action_cost(*step) if self.task.has_costs else 1

    def children(self, k: int, search: bool = False) -> list[Step]:
        """Up to ``k`` children (``search``: of the search, not a rollout's: if there are
        ``k``, there may be more, and a wider search could differ)."""
        if (self.max_nodes is not None and self.stats.nodes >= self.max_nodes) or (
                self.deadline is not None and time.monotonic() > self.deadline):
            raise _Stop
        self.stats.nodes += 1
        kids = self.lp.leaves(k)
        if search and len(kids) >= k:
            self.stats.saturated = True
        return kids

    def estimate(self) -> float:
        if self.bound is None:
            return 0.0
        v = self.lp.estimate(self.bound)
        return 0.0 if v is None else float(v)

    def state_key(self) -> frozenset[Atom]:
        return frozenset(a for a in self.lp.state.atoms if a[0] not in self.statics)

    def rollout(self, cap: float = math.inf) -> tuple[int, list[Step]] | None:
        """The descent's completion from here (cost, steps), the planner left where it was;
        None at a dead end, the step limit, or (every ``BOUND_EVERY`` steps, with a bound)
        where its cost so far plus the bound reaches ``cap``: it cannot be cheaper."""
        self.stats.rollouts += 1
        undos: list[Undo] = []
        steps: list[Step] = []
        cost = 0
        try:
            while not self.lp.goals_hold():
                kids = self.children(1)
                if not kids or len(steps) >= self.max_depth:
                    return None
                undos.append(self.lp.apply(*kids[0]))
                steps.append(kids[0])
                cost += self.cost(kids[0])
                if cap < math.inf and len(steps) % BOUND_EVERY == 0 \
                        and cost + self.estimate() >= cap:
                    self.stats.cut_by_bound += 1
                    return None
            return cost, steps
        finally:
            for rec in reversed(undos):
                self.lp.undo(rec)


def pilot(lp: LiftedPlanner, k: int, deadline: float | None, max_nodes: int | None = None,
          stats: RolloutStats | None = None, best: int | None = None
          ) -> tuple[list[Step], int | None, RolloutStats]:
    """The pilot method's plan from the planner's state (left there): see the module. A
    child whose cost plus the lower bound reaches the best child's value so far is not
    completed, nor a rollout past that value (the choice is the same if the bound never
    overestimates). ``best`` (another run's cost) is not used: the pilot follows its best
    child also where none beats the best plan. The cost is None where no rollout
    completed."""
    stats = stats or RolloutStats()
    s = _Search(lp, deadline, max_nodes, stats)
    stats.runs, stats.width, stats.complete, stats.saturated = stats.runs + 1, k, False, False
    prefix: list[Step] = []
    undos: list[Undo] = []
    g = 0
    plan: list[Step] = []
    total: float = math.inf
    tail: list[Step] = []  # the chosen child's completion: plan == prefix + tail
    try:
        first = s.rollout()
        if first is None:
            return [], None, stats
        total, plan = first
        tail = list(plan)
        while not lp.goals_hold() and len(prefix) < s.max_depth:
            kids = s.children(k, True)
            if not kids:
                break
            known = _key(tail[0]) if tail else None
            choice: tuple[float, Step, list[Step]] | None = None
            if len(kids) == 1 and _key(kids[0]) != known:  # no choice: nothing to compare
                choice = (math.inf, kids[0], [])
                kids = []
            for kid in kids:
                c = s.cost(kid)
                if _key(kid) == known:  # the incumbent's own next step: its tail is known
                    value: float = g + sum(map(s.cost, tail))
                    rest = tail[1:]
                else:
                    rec = lp.apply(*kid)
                    try:
                        # only a child that could beat the best one of this step is rolled
                        # out: a bound from the best plan would cut the children that steer
                        # the pilot where none beats it yet
                        cap = math.inf if choice is None else choice[0]
                        if cap < math.inf and g + c + s.estimate() >= cap:
                            stats.cut_by_bound += 1
                            continue
                        done = s.rollout(cap - g - c)
                    finally:
                        lp.undo(rec)
                    if done is None:
                        continue
                    value, rest = g + c + done[0], done[1]
                if choice is None or value < choice[0]:
                    choice = (value, kid, rest)
            if choice is None:  # every completion cut by the bound: the rules' choice
                choice = (math.inf, kids[0], [])
            value, kid, tail = choice
            undos.append(lp.apply(*kid))
            prefix.append(kid)
            g += s.cost(kid)
            if value < total:
                total, plan = value, prefix + tail
        stats.complete = True
    except (_Stop, OutOfTime):
        pass
    finally:
        for rec in reversed(undos):
            lp.undo(rec)
    return plan, (None if total == math.inf else int(total)), stats


def beam(lp: LiftedPlanner, width: int, deadline: float | None, max_nodes: int | None = None,
         stats: RolloutStats | None = None, best: int | None = None
         ) -> tuple[list[Step], int | None, RolloutStats]:
    """Beam search's plan from the planner's state (left there): see the module. ``best``:
    the cost of a plan found otherwise; states whose cost plus the lower bound reach it are
    dropped. The cost is None where no plan was completed."""
    stats = stats or RolloutStats()
    s = _Search(lp, deadline, max_nodes, stats)
    stats.runs, stats.width = stats.runs + 1, width
    stats.complete = stats.saturated = False
    at: list[Step] = []  # the steps applied to reach the planner's state
    undos: list[Undo] = []
    cap: float = math.inf if best is None else best
    plan: list[Step] = []
    found: float = math.inf

    def goto(path: list[Step]) -> None:
        same = 0
        while same < min(len(at), len(path)) and at[same] is path[same]:
            same += 1
        while len(at) > same:
            lp.undo(undos.pop())
            at.pop()
        for step in path[same:]:
            undos.append(lp.apply(*step))
            at.append(step)

    # (path, g, trail): the trail (the places of the state and its ancestors in their
    # layers) orders a layer so that consecutive states share their prefixes
    layer: list[tuple[list[Step], int, tuple[int, ...]]] = [([], 0, ())]
    try:
        if lp.goals_hold():
            return [], 0, stats
        seen: set[frozenset[Atom]] = {s.state_key()}
        for _ in range(s.max_depth):
            # (f, parent's place, rank, path, g, state): ties keep the rules' order
            scored: list[tuple[float, int, int, list[Step], int, frozenset[Atom]]] = []
            for path, g, trail in layer:
                goto(path)
                kids = s.children(width, True)
                for rank, kid in enumerate(kids):
                    g2 = g + s.cost(kid)
                    if g2 >= min(cap, found):
                        stats.cut_by_bound += 1
                        continue
                    rec = lp.apply(*kid)
                    try:
                        key = s.state_key()
                        if key in seen:
                            continue
                        if lp.goals_hold():
                            found, plan = g2, [*path, kid]
                            seen.add(key)
                            continue
                        f = g2 + s.estimate()
                    finally:
                        lp.undo(rec)
                    if f >= min(cap, found):
                        stats.cut_by_bound += 1
                        continue
                    scored.append((f, trail[-1] if trail else 0, rank, [*path, kid], g2, key))
            scored.sort(key=lambda t: t[:3])
            nxt: list[tuple[list[Step], int, tuple[int, ...]]] = []
            by_trail = {(t[-1] if t else 0): t for _, _, t in layer}
            for f, parent, _, path, g2, key in scored:
                if f >= found or key in seen:  # a plan found later in the layer; a duplicate
                    continue
                seen.add(key)
                nxt.append((path, g2, (*by_trail[parent], len(nxt))))
                if len(nxt) == width:
                    break
            if not nxt:
                break
            layer = sorted(nxt, key=lambda t: t[2][:-1])  # stable: places within a parent
        stats.complete = True
    except (_Stop, OutOfTime):
        pass
    finally:
        goto([])
    return plan, (None if found == math.inf else int(found)), stats


STRATEGIES = {"rollout": pilot, "beam": beam}


def plan_lifted_wide(task: Task, rules: RuleSet | None, strategy: str, width: int,
                     time_limit: float | None, max_nodes: int | None = None,
                     anytime: bool = False) -> LiftedResult:
    """``strategy`` (``rollout``: :func:`pilot` with k = ``width``; ``beam``: :func:`beam` of
    that width) on ``task``, the plan replayed. ``anytime``: then again with the width
    doubled, each run cut by the best cost so far, until ``time_limit`` or ``max_nodes``
    expansions in all, or a run that saw no more children than its width (a wider one
    would search the same)."""
    search = STRATEGIES[strategy]
    start = time.monotonic()
    deadline = None if time_limit is None else start + time_limit
    stats = RolloutStats()
    best_steps: list[Step] = []
    best: int | None = None
    with gc_paused():
        try:
            lp = LiftedPlanner(task, rules, deadline)
        except OutOfTime:  # the set-up took the time (a large board)
            return LiftedResult("timeout", [], None, time.monotonic() - start,
                                message="gave up at the time limit (while setting up)")
        try:
            # the bound on the start state (before the clock: it is reported with the plan)
            start_bound = None if lp.lower_bound is None else lp.estimate(lp.lower_bound)
            lp.deadline = deadline
            w = width
            while True:
                steps, cost, _ = search(lp, w, deadline, max_nodes, stats, best)
                if cost is not None and (best is None or cost < best):
                    best_steps, best = steps, cost
                if not anytime or not stats.complete or not stats.saturated:
                    break
                w *= 2
        finally:
            lp.close()
    res = LiftedResult("timeout", [], None, 0.0, decisions=dict(lp.counts),
                       firings=dict(lp.firings), search=stats.as_dict(),
                       start_bound=start_bound)
    if best is None:
        res.message = ("no plan within the limit" if not stats.complete
                       else "no plan among the rules' choices")
        res.status = "timeout" if not stats.complete else "gave-up"
    else:
        actions = [Action(op.name, tuple(b[v] for v in op.variables)) for op, b in best_steps]
        ok, replayed, why = replay(task, actions)
        res.plan, res.cost, res.steps, res.valid, res.status = (
            actions, best, len(actions), ok, "solved")
        if not ok or replayed != best:
            res.status, res.valid = "error", False
            res.message = f"replay: {why or f'cost {replayed} != {best}'}"
    res.time_s = time.monotonic() - start
    return res

