"""Grounding by relaxed reachability: only actions whose preconditions can all become true.

The fixpoint joins each operator's positive preconditions against the facts reached so far,
statics first; negative preconditions are kept for the search (relaxed away here), except on
static predicates where they are decided now.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from vgp.errors import PlanningError
from vgp.gps.task import Atom, Operator, Pattern, Task, gc_paused, is_var


@dataclass(frozen=True)
class GroundAction:
    name: str
    args: tuple[str, ...]
    pre: frozenset[int]
    neg: frozenset[int]  # facts that must be false
    add: frozenset[int]
    delete: frozenset[int]
    cost: int


@dataclass
class GroundTask:
    """A STRIPS task over integer fact ids."""

    task: Task
    facts: list[Atom]
    fact_id: dict[Atom, int]
    actions: list[GroundAction]
    init: frozenset[int]
    goal: frozenset[int]
    goal_neg: frozenset[int]  # facts that must be false at the end
    achievers: dict[int, list[int]] = field(default_factory=dict)  # fact -> actions adding it
    deleters: dict[int, list[int]] = field(default_factory=dict)  # fact -> actions deleting it
    by_pre: dict[int, list[int]] = field(default_factory=dict)  # fact -> actions needing it
    no_pre: list[int] = field(default_factory=list)  # actions with no positive precondition
    pre_count: list[int] = field(default_factory=list)  # positive preconditions per action
    cache: dict[str, Any] = field(default_factory=dict, repr=False)  # derived tables

    def index(self) -> None:
        self.cache = {}
        self.achievers = {}
        self.deleters = {}
        self.by_pre = {}
        self.no_pre = []
        self.pre_count = [len(a.pre) for a in self.actions]
        for i, a in enumerate(self.actions):
            for f in a.add:
                self.achievers.setdefault(f, []).append(i)
            for f in a.delete:
                self.deleters.setdefault(f, []).append(i)
            for f in a.pre:
                self.by_pre.setdefault(f, []).append(i)
            if not a.pre:
                self.no_pre.append(i)

    def applicable(self, state: frozenset[int], i: int) -> bool:
        a = self.actions[i]
        return a.pre <= state and not (a.neg & state)

    def apply(self, state: frozenset[int], i: int) -> frozenset[int]:
        a = self.actions[i]
        return (state - a.delete) | a.add

    def is_goal(self, state: frozenset[int]) -> bool:
        return self.goal <= state and not (self.goal_neg & state)


class _Index:
    """Facts of one predicate, indexed by (position, value) for joins."""

    def __init__(self) -> None:
        self.all: list[tuple[str, ...]] = []
        self.by_pos: dict[tuple[int, str], list[tuple[str, ...]]] = {}
        self.members: set[tuple[str, ...]] = set()

    def add(self, args: tuple[str, ...]) -> bool:
        if args in self.members:
            return False
        self.members.add(args)
        self.all.append(args)
        for i, v in enumerate(args):
            self.by_pos.setdefault((i, v), []).append(args)
        return True


Slot = tuple[int, str]  # (parameter index, "") for a variable, (-1, constant) for a constant


def _slots(pattern: Pattern, var_index: dict[str, int]) -> tuple[Slot, ...]:
    return tuple((var_index[t], "") if is_var(t) else (-1, t) for t in pattern[1:])


def _builder(pred: str, slots: tuple[Slot, ...]) -> Callable[[tuple[str, ...]], Atom]:
    """A function from an operator's argument tuple to the ground atom of one pattern."""
    if all(i >= 0 for i, _ in slots):
        idx = [i for i, _ in slots]
        if len(idx) == 0:
            atom: Atom = (pred,)
            return lambda args: atom
        if len(idx) == 1:
            (i0,) = idx
            return lambda args: (pred, args[i0])
        if len(idx) == 2:
            i0, i1 = idx
            return lambda args: (pred, args[i0], args[i1])
    return lambda args: (pred, *(args[i] if i >= 0 else c for i, c in slots))


_Step = tuple[str, int, Slot, list[tuple[int, Slot]], list[tuple[int, int]],
              list[tuple[Slot, Slot, bool]]]


@dataclass
class _Plan:
    """A join order compiled: its steps, the parameters no precondition binds (enumerated
    over their type) with the (in)equalities each makes decidable, and those of constants."""

    steps: list[_Step]
    free: list[int]
    free_checks: list[list[tuple[Slot, Slot, bool]]]
    unchecked: list[tuple[Slot, Slot, bool]]


class _Op:
    """One operator compiled for the join: parameters by index, join order and checks fixed."""

    def __init__(self, task: Task, op: Operator, statics: frozenset[str],
                 sizes: Mapping[str, int]) -> None:
        self.op = op
        self.n = len(op.params)
        vi = {v: i for i, (v, _) in enumerate(op.params)}
        self.typed = [frozenset(task.objects_of(t)) for _, t in op.params]
        self.sorted_typed = [sorted(t) for t in self.typed]
        self.vi = vi
        pairs = [(a, b, False) for a, b in op.neq] + [(a, b, True) for a, b in op.eq]
        self.slot_pairs = [(self._slot(a, vi), self._slot(b, vi), same) for a, b, same in pairs]
        self.statics, self.sizes = statics, sizes
        self.plan = self._compile(_order(op.pre, statics, sizes))
        # Join plans that start at one fluent precondition, matched against its predicate's
        # new facts only (semi-naive re-joins), built when first needed
        self.delta_plans: dict[int, _Plan] = {}
        self.fluent_pres = [(j, p[0]) for j, p in enumerate(op.pre) if p[0] not in statics]
        self.static_neg = [_builder(n[0], _slots(n, vi)) for n in op.neg if n[0] in statics]
        self.adds = [_builder(p[0], _slots(p, vi)) for p in op.add]

    def _compile(self, pres: list[Pattern]) -> _Plan:
        vi = self.vi
        bound: set[int] = set()
        # Per join step: predicate, a (position, constant-or-bound-parameter) key to look up,
        # the other checks, the parameters it binds, and the (in)equalities then decidable.
        steps: list[_Step] = []
        pending = list(self.slot_pairs)
        for pat in pres:
            slots = _slots(pat, vi)
            key_pos, key = -1, (-1, "")
            checks: list[tuple[int, Slot]] = []
            binds: list[tuple[int, int]] = []
            newly: set[int] = set()
            for pos, sl in enumerate(slots):
                fixed = sl[0] < 0 or sl[0] in bound
                if fixed and key_pos < 0:
                    key_pos, key = pos, sl
                elif fixed or sl[0] in newly:
                    checks.append((pos, sl))
                else:
                    binds.append((pos, sl[0]))
                    newly.add(sl[0])
            bound |= newly
            ready = [pr for pr in pending if self._decidable(pr, bound)]
            pending = [pr for pr in pending if pr not in ready]
            steps.append((pat[0], key_pos, key, checks, binds, ready))
        free = [i for i in range(self.n) if i not in bound]
        free_checks: list[list[tuple[Slot, Slot, bool]]] = []
        for i in free:
            bound.add(i)
            ready = [pr for pr in pending if self._decidable(pr, bound)]
            pending = [pr for pr in pending if pr not in ready]
            free_checks.append(ready)
        # pending: constants only, decided once for every binding
        return _Plan(steps, free, free_checks, pending)

    def delta_plan(self, j: int) -> _Plan:
        """The join plan whose first step is precondition ``j``."""
        got = self.delta_plans.get(j)
        if got is None:
            pre = self.op.pre
            rest = _order(pre[:j] + pre[j + 1:], self.statics, self.sizes, first=pre[j])
            got = self.delta_plans[j] = self._compile(rest)
        return got

    @staticmethod
    def _slot(t: str, vi: dict[str, int]) -> Slot:
        return (vi[t], "") if is_var(t) else (-1, t)

    @staticmethod
    def _decidable(pr: tuple[Slot, Slot, bool], bound: set[int]) -> bool:
        return all(sl[0] < 0 or sl[0] in bound for sl in pr[:2])

    def bindings(self, index: dict[str, _Index], plan: _Plan | None = None,
                 first: Sequence[tuple[str, ...]] | None = None) -> Iterator[tuple[str, ...]]:
        """The argument tuples that satisfy the static and reached preconditions; with
        ``first``, those whose first step (of ``plan``) matches one of these facts."""
        plan = plan or self.plan
        vals: list[str] = [""] * self.n
        steps, nsteps = plan.steps, len(plan.steps)
        typed = self.typed

        def val(sl: Slot) -> str:
            return vals[sl[0]] if sl[0] >= 0 else sl[1]

        def ok(pairs: list[tuple[Slot, Slot, bool]]) -> bool:
            if len(pairs) == 1:  # the common case: one (in)equality of two parameters
                (a, b, same), = pairs
                if a[0] >= 0 and b[0] >= 0:
                    return (vals[a[0]] == vals[b[0]]) == same
            return all((val(a) == val(b)) == same for a, b, same in pairs)

        if not ok(plan.unchecked):
            return

        def rec(k: int) -> Iterator[tuple[str, ...]]:
            if k == nsteps:
                yield from free(0)
                return
            pred, key_pos, key, checks, binds, ready = steps[k]
            idx = index.get(pred)
            if idx is None:
                return
            cands: Sequence[tuple[str, ...]]
            if k == 0 and first is not None:  # nothing bound yet: a key is a constant
                cands = first if key_pos < 0 else [a for a in first if a[key_pos] == key[1]]
            else:
                cands = idx.all if key_pos < 0 else idx.by_pos.get((key_pos, val(key)), ())
            for args in cands:
                good = True
                for pos, i in binds:
                    v = args[pos]
                    if v not in typed[i]:
                        good = False
                        break
                    vals[i] = v
                if not good:
                    continue
                if checks and any(args[pos] != val(sl) for pos, sl in checks):
                    continue
                if ready and not ok(ready):
                    continue
                yield from rec(k + 1)

        free_vars, free_checks, sorted_typed = plan.free, plan.free_checks, self.sorted_typed
        nfree = len(free_vars)

        def free(j: int) -> Iterator[tuple[str, ...]]:
            if j == nfree:
                yield tuple(vals)
                return
            i, ready = free_vars[j], free_checks[j]
            for o in sorted_typed[i]:
                vals[i] = o
                if not ready or ok(ready):
                    yield from free(j + 1)

        yield from rec(0)


def _order(pres: tuple[Pattern, ...], statics: frozenset[str],
           sizes: Mapping[str, int], first: Pattern | None = None) -> list[Pattern]:
    """Greedy join order: a pattern whose variables are all bound (a lookup that filters)
    first, then one that extends the bound variables (statics, then fewest new ones), and a
    pattern with no bound variable (a cross product) only when nothing connects: ordering
    statics first regardless made Mystery's 5-parameter actions a product of unrelated unary
    facts (73 s to ground prob06). A new component starts at the smallest relation in the
    initial state (``sizes``)."""
    remaining = list(pres)
    out: list[Pattern] = [] if first is None else [first]
    bound: set[str] = {t for p in out for t in p[1:] if is_var(t)}
    while remaining:
        def score(p: Pattern) -> tuple[int, int, int, int]:
            vs = {t for t in p[1:] if is_var(t)}
            new = len(vs - bound)
            kind = 0 if new == 0 else 1 if vs & bound else 2
            return (kind, 0 if p[0] in statics else 1, new, sizes.get(p[0], 0))

        best = min(remaining, key=score)
        remaining.remove(best)
        out.append(best)
        bound.update(t for t in best[1:] if is_var(t))
    return out


def _joins(cop: _Op, index: dict[str, _Index], before: dict[str, int] | None,
           now: dict[str, int]) -> Iterator[tuple[str, ...]]:
    """The operator's bindings: all at its first join, then those that use a fact new since
    ``before`` (index sizes then; repeats are left to the caller)."""
    if before is None:
        yield from cop.bindings(index)
        return
    for j, pred in cop.fluent_pres:
        if now[pred] > before[pred]:
            delta = index[pred].all[before[pred]:now[pred]]
            yield from cop.bindings(index, cop.delta_plan(j), delta)


_CHUNK = 20_000  # actions built at a time, a column per pattern


def ground(task: Task, max_actions: int = 2_000_000, deadline: float | None = None) -> GroundTask:
    """Ground ``task``; raise :class:`PlanningError` beyond ``max_actions`` ground actions."""
    with gc_paused():
        return _ground(task, max_actions, deadline)


def _ground(task: Task, max_actions: int, deadline: float | None) -> GroundTask:
    statics = task.static_predicates()
    index: dict[str, _Index] = {}
    for a in task.init:
        index.setdefault(a[0], _Index()).add(a[1:])
    static_facts = {a for a in task.init if a[0] in statics}
    sizes = {pred: len(idx.all) for pred, idx in index.items()}
    ops = [_Op(task, op, statics, sizes) for op in task.operators]
    grounded: dict[tuple[str, tuple[str, ...]], _Op] = {}
    # An operator is joined again only when a predicate it needs has new facts.
    # Semi-naive: a re-join matches one precondition against the facts its predicate gained
    # since the operator's last join (the rest against all): a binding that holds now and
    # did not then uses one of them. (Joining everything again, round after round, took
    # Visitall 11 s: a round per step of the robot's reach.)
    seen: list[dict[str, int] | None] = [None] * len(ops)
    changed = True
    while changed:
        changed = False
        for k, cop in enumerate(ops):
            sizes_now = {p: len(index[p].all) if p in index else 0 for _, p in cop.fluent_pres}
            before = seen[k]
            if before is not None and all(before[p] == n for p, n in sizes_now.items()):
                continue
            seen[k] = sizes_now
            name = cop.op.name
            adds = cop.adds
            new_facts: list[Atom] = []
            static_neg = cop.static_neg
            for args in _joins(cop, index, before, sizes_now):
                key = (name, args)
                if key in grounded:
                    continue
                if static_neg and any(b(args) in static_facts for b in static_neg):
                    continue
                grounded[key] = cop
                if len(grounded) > max_actions:
                    raise PlanningError(f"grounding exceeds {max_actions} actions")
                for b in adds:
                    new_facts.append(b(args))
            for f in new_facts:
                if index.setdefault(f[0], _Index()).add(f[1:]):
                    changed = True
            if deadline is not None and time.monotonic() > deadline:
                raise TimeoutError("grounding")
    facts: list[Atom] = []
    fact_id: dict[Atom, int] = {}

    def fid(a: Atom) -> int:
        i = fact_id.get(a)
        if i is None:
            i = fact_id[a] = len(facts)
            facts.append(a)
        return i

    builders: dict[str, tuple[list[Callable[[tuple[str, ...]], Atom]], ...]] = {}
    cost_of: dict[str, Callable[[tuple[str, ...]], int]] = {}
    for cop in ops:
        op = cop.op
        vi = {v: i for i, (v, _) in enumerate(op.params)}

        def build(pats: tuple[Pattern, ...], vi: dict[str, int] = vi) -> list[
                Callable[[tuple[str, ...]], Atom]]:
            return [_builder(p[0], _slots(p, vi)) for p in pats if p[0] not in statics]

        builders[op.name] = (build(op.pre), build(op.neg), build(op.add),
                             [_builder(p[0], _slots(p, vi)) for p in op.delete])
        cost_of[op.name] = _cost_function(task, op, vi)
    actions: list[GroundAction] = []
    # Equal fact sets are shared: most actions' sets recur (an arm move's precondition is
    # that of every move from the same cell), and building them dominates this loop. Built
    # an operator at a time, a column per pattern: one comprehension per pattern, not one
    # per action and pattern.
    sets: dict[tuple[int, ...], frozenset[int]] = {(): frozenset()}

    def column_sets(cols: list[list[Atom]], n: int) -> list[frozenset[int]]:
        if not cols:
            return [sets[()]] * n
        out = []
        for key in zip(*([fact_id[a] for a in col] for col in cols), strict=True):
            got = sets.get(key)
            if got is None:
                got = sets[key] = frozenset(key)
            out.append(got)
        return out

    by_op: dict[str, list[tuple[str, ...]]] = {}
    for name, args in grounded:
        by_op.setdefault(name, []).append(args)
    for name in sorted(by_op):  # actions in (name, arguments) order, as plans' ties expect
        cost = cost_of[name]
        ordered = sorted(by_op[name])
        for at in range(0, len(ordered), _CHUNK):  # chunked: the atoms' memory stays bounded
            arg_list = ordered[at:at + _CHUNK]
            n = len(arg_list)
            groups = [[[b(args) for args in arg_list] for b in pats]
                      for pats in builders[name]]
            # Fact ids in order of first use, action by action (pre, neg, add, delete): the
            # numbering, and with it every tie the search breaks by id, as built one by one.
            rows = zip(*(c for g in groups for c in g), strict=True)
            for a in dict.fromkeys(a for row in rows for a in row):
                fid(a)
            columns = zip(arg_list, *(column_sets(g, n) for g in groups), strict=True)
            for args, pre, neg, add, delete in columns:
                if delete & add:
                    delete = delete - add
                actions.append(GroundAction(name, args, pre, neg, add, delete, cost(args)))
    init = frozenset(fid(a) for a in task.init if a[0] not in statics)
    # A false static goal keeps its own fact id: no action adds it, so it is unreachable.
    goal = frozenset(fid(g) for g in task.goal if g[0] not in statics or g not in task.init)
    goal_neg = frozenset(fid(g) for g in task.goal_neg)
    gt = GroundTask(task, facts, fact_id, actions, init, goal, goal_neg)
    gt.index()
    return gt


def _cost_function(
    task: Task, op: Operator, vi: dict[str, int]
) -> Callable[[tuple[str, ...]], int]:
    if isinstance(op.cost, int):
        c = op.cost
        return lambda args: c
    functions = task.functions
    fname, *terms = op.cost
    slots = _slots((fname, *terms), vi)

    def cost(args: tuple[str, ...]) -> int:
        key = (fname, tuple(args[i] if i >= 0 else c for i, c in slots))
        try:
            return round(functions[key])
        except KeyError:
            raise PlanningError(
                f"function value {fname}{key[1]} is not defined (action {op.name})"
            ) from None
    return cost


def reachable_facts(gt: GroundTask) -> frozenset[int]:
    """The facts of the relaxed reachability fixpoint: the initial ones and every add effect."""
    out = set(gt.init)
    for a in gt.actions:
        out |= a.add
    return frozenset(out)


def rebase(
    gt: GroundTask, task: Task, reachable: frozenset[int] | None = None
) -> GroundTask | None:
    """``gt``'s grounding for ``task`` (same operators, objects, statics and action costs;
    another initial state or goal), or None when ``task`` must be grounded afresh.

    Relaxed reachability is monotone: when every fact of the new initial state was reachable
    in ``gt``, what is reachable from it is a subset, so ``gt``'s actions cover it (a few
    more actions than needed only widen the search's fallback, never its soundness).
    """
    old = gt.task
    if task.operators != old.operators or task.objects != old.objects:
        return None
    statics = old.static_predicates()
    if task.has_costs != old.has_costs or task.static_predicates() != statics:
        return None
    if {a for a in task.init if a[0] in statics} != {a for a in old.init if a[0] in statics}:
        return None
    if not same_costs(gt, task):
        return None
    reachable = reachable_facts(gt) if reachable is None else reachable
    fact_id = gt.fact_id
    init: set[int] = set()
    for a in task.init:
        if a[0] in statics:
            continue
        f = fact_id.get(a)
        if f is None or f not in reachable:
            return None
        init.add(f)
    goal: set[int] = set()
    for g in task.goal:
        if g[0] in statics and g in task.init:
            continue
        f = fact_id.get(g)
        if f is None:
            return None
        goal.add(f)
    goal_neg: set[int] = set()
    for g in task.goal_neg:
        f = fact_id.get(g)
        if f is None:
            return None
        goal_neg.add(f)
    return dataclasses.replace(gt, task=task, init=frozenset(init), goal=frozenset(goal),
                               goal_neg=frozenset(goal_neg))


def same_costs(gt: GroundTask, task: Task) -> bool:
    """Whether ``task``'s action costs equal those ``gt`` was grounded with."""
    old, new = gt.task.functions, task.functions
    if new is old or not any(not isinstance(op.cost, int) for op in task.operators):
        return True
    if same_mapping(old, new):
        return True
    ops = {op.name: op for op in task.operators}
    for a in gt.actions:  # exact, one lookup per action: still far cheaper than grounding
        op = ops[a.name]
        if isinstance(op.cost, int):
            continue
        try:
            if task.action_cost(op, dict(zip(op.variables, a.args, strict=True))) != a.cost:
                return False
        except PlanningError:
            return False
    return True


def same_mapping(a: Mapping[Any, float], b: Mapping[Any, float]) -> bool:
    if isinstance(a, dict) and isinstance(b, dict):
        return a == b
    if type(a) is not type(b):
        return False
    if "__eq__" in vars(type(a)):  # a computed table that knows what its values depend on
        return a == b
    # A computed table (e.g. a board's distances) built from equal inputs gives equal values.
    return hasattr(a, "__dict__") and vars(a) == vars(b)
