"""Lifted means-ends planning guided by control rules: boards too large to ground.

Grounding a 200x200 mixed-pieces board gives 1.6e9 arm moves, so this engine never grounds.
The state is a mutable set of facts with indexes (:mod:`~vgp.rules.lifted.state`); an
operator instance is found by unifying one of its add effects with the goal (PRODIGY-style
means-ends), and its other parameters are left free: the candidates of a choice point are a
*space* (:mod:`~vgp.rules.lifted.space`), never a list, on which the rules' select / reject /
prefer are evaluated by joining their formulas against the state, a ``min`` key by looking
outward from its origin where the function table can (:mod:`~vgp.rules.lifted.nearest`).

A choice point is decided by :func:`vgp.rules.decide.decide`, the ground policy's procedure,
over spaces: prefers narrow to the best candidates and, like selects, stop once one is left
(so a rule's firings count only decisions it could change); rejects' firings are not
counted. Beyond that, semantics differ from :mod:`vgp.rules.policy` in two ways: ties the
rules leave are broken by the names of the objects a ``min`` key's variables take (else by
generation order: there is no h_add estimate without a grounding), the same whichever way
the minimum was found; and a ``(min K1 K2)`` key is minimised term by term over the joint
bindings (a binding whose K1 is best but K2 undefined hides others; the shipped rules never
meet it). The operator and bindings choices are one decision here (operator and apply rules
are not read): a bindings select narrows only its own operator's instances (as the ground
engine's bindings choice, made after the operator's), and instances whose static
preconditions fail or whose values have the wrong type are never candidates.
The descent mirrors :func:`vgp.gps.search.means_ends`: from the top-level goal the rules
prefer, the first instance that is not a goal loop is applied when applicable, else its
missing preconditions are subgoaled; the first applicable instance reached is applied and the
descent starts over from the new state (``commit=False``, the ground engine's regime), or
(``commit=True``) the same descent continues until its top-level goal holds, re-deciding only
below it.

Only each decision's best candidate is found without enumerating; its alternatives (asked for
after a goal loop or a dead end) are enumerated and fully ordered, which is slow on a large
board, and so is planning without rules: there every choice is a full enumeration.

Every plan is replayed by :func:`~vgp.gps.replay.replay` on a plain set of facts before it is
returned.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from functools import cache

from vgp.gps.grounding_size import possible_operators
from vgp.gps.replay import replay
from vgp.gps.task import Atom, Operator, Task, gc_paused, is_var, substitute
from vgp.model.plan import Action
from vgp.rules import ast
from vgp.rules.ast import Choice, RuleSet
from vgp.rules.decide import ChoiceRules, Key, decide, ordered
from vgp.rules.evaluate import Env, GoalAtom, match
from vgp.rules.lifted.formulas import Formulas
from vgp.rules.lifted.nearest import Minimiser
from vgp.rules.lifted.space import ChoicePoint, Group, Spaces
from vgp.rules.lifted.state import LiftedState, OutOfTime, lifted_evaluator
from vgp.rules.simplify import rule_without, without

Undo = tuple[list[Atom], list[Atom]]  # the facts an action removed and added
# Subgoals below a top-level goal beyond which a branch is given up (each is a Python frame:
# a rule-less descent on a large board went past the interpreter's recursion limit).
MAX_DEPTH = 300


@dataclass
class LiftedResult:
    status: str  # solved | gave-up (the descent found no action: no proof) | timeout | error
    plan: list[Action]
    cost: int | None
    time_s: float
    steps: int = 0
    valid: bool = False
    message: str = ""
    decisions: dict[str, int] = field(default_factory=dict)
    firings: dict[str, int] = field(default_factory=dict)
    first_cost: int | None = None  # anytime runs: the first plan's cost
    search: dict[str, int | bool] = field(default_factory=dict)  # anytime runs: its figures
    start_bound: float | None = None  # the rule file's lower bound on the start state, if known


@dataclass
class _Want:
    """What a descent still asks of a choice point: after its first leaf, only instances
    that apply as they stand (alternatives one choice away), not subgoals."""

    applicable_only: bool = False


class LiftedPlanner:
    """Plans one task by lifted means-ends descent under a rule set."""

    def __init__(self, task: Task, rules: RuleSet | None, deadline: float | None = None
                 ) -> None:
        """``deadline`` (``time.monotonic()``): :class:`OutOfTime` where the set-up passes it
        (a 200x200 board's takes seconds)."""
        self.task = task
        self.rules = rules.rules if rules is not None else []
        self.lower_bound = rules.lower_bound if rules is not None else None
        self.pred_types = _predicate_types(task.operators)
        var_types: dict[str, str | None] = dict(rules.var_types if rules is not None else {})
        for op in task.operators:
            for v, t in op.params:
                var_types[_op_var(op.name, v)] = t
        for pred, types in self.pred_types.items():
            for i, t in enumerate(types):
                var_types[_goal_var(pred, i)] = t
        self.var_types = var_types
        self.ev = lifted_evaluator(task, var_types)
        # Per operator: its parameters' canonical variables (one name space for all rules),
        # and per effect the achievers of a goal, the effect's arguments in those names.
        self._ops: dict[str, tuple[Operator, tuple[tuple[str, str], ...]]] = {
            op.name: (op, tuple((v, _op_var(op.name, v)) for v in op.variables))
            for op in task.operators}
        self.achievers: dict[tuple[str, bool],
                             list[tuple[Operator, tuple[str, ...], tuple[str, ...]]]] = {}
        # An instance whose static precondition is false can never apply (grounding drops
        # it): the operator's static preconditions constrain its candidates from the start.
        statics = task.static_predicates()
        self._static_conds: dict[str, tuple[ast.Formula, ...]] = {}
        possible = {op.name for op in possible_operators(task)}
        _check(deadline)
        for op in task.operators:
            names = dict(self._ops[op.name][1])
            conds: list[ast.Formula] = []
            for p, positive in [(p, True) for p in op.pre] + [(p, False) for p in op.neg]:
                if p[0] not in statics:
                    continue
                args = tuple(names.get(t, t) if is_var(t) else t for t in p[1:])
                a = ast.Atom(p[0], args, True, frozenset(t for t in args if is_var(t)))
                conds.append(a if positive else ast.Not(a, a.fv))
            self._static_conds[op.name] = tuple(conds)
            canon = tuple(names.values())
            if op.name not in possible:
                continue  # never a candidate (a bay without large containers moves none)
            for p, positive in [(p, True) for p in op.add] + [(p, False) for p in op.delete]:
                eff = tuple(_op_var(op.name, t) if is_var(t) else t for t in p[1:])
                self.achievers.setdefault((p[0], positive), []).append((op, eff, canon))
        # What can never hold here (no facts, and no operator left adds it) folds away.
        added = {p[0] for ops in self.achievers.values() for op, _, _ in ops for p in op.add}
        present = {a[0] for a in task.init}
        never = frozenset(p for p in self.pred_types
                          if p not in statics and p not in added and p not in present)
        self.rules = [rule_without(r, never) for r in self.rules]
        if self.lower_bound is not None:
            self.lower_bound = without(self.lower_bound, never)
        self.firings: dict[str, int] = {r.name: 0 for r in self.rules}
        self._kinds = {c: ChoiceRules.of(self.rules, c) for c in Choice}
        self._goal_pos = frozenset(task.goal)
        # Sorted: the order facts enter the indexes is the order joins meet them, and a
        # frozenset's order changes with the interpreter's string hashing.
        self.state = LiftedState(sorted(task.init), self._goal_pos, deadline)
        self._goal_neg = frozenset(task.goal_neg)
        self.ev.pending = {
            True: LiftedState(g for g in task.goal if g not in self.state),
            False: LiftedState(g for g in task.goal_neg if g in self.state)}
        self.fs = Formulas(task, self.state, self.ev, var_types)
        self.counts = self.fs.counts
        self.spaces = Spaces(self.fs, Minimiser(self.fs, task.functions))
        self._top: list[Group] | None = None
        self._goals: list[GoalAtom] = [(g, True) for g in task.goal] + [
            (g, False) for g in task.goal_neg]
        _check(deadline)

    @property
    def deadline(self) -> float | None:
        """When the planner gives up (:class:`OutOfTime`), if ever."""
        return self.fs.deadline

    @deadline.setter
    def deadline(self, at: float | None) -> None:
        self.fs.deadline = at

    # ------------------------------------------------------------ the descent

    def solve(self, time_limit: float | None = None, max_steps: int | None = None,
              commit: bool = False) -> LiftedResult:
        start = time.monotonic()
        self.deadline = None if time_limit is None else start + time_limit
        plan: list[tuple[Operator, Env]] = []
        limit = max_steps if max_steps is not None else 50 * (len(self._goals) + 10)
        try:
            status, message = self._descend(plan, limit, commit)
        except OutOfTime:
            status, message = "timeout", "gave up at the time limit"
        finally:
            self.deadline = None  # the limit is this call's
        actions = [Action(op.name, tuple(b[v] for v in op.variables)) for op, b in plan]
        res = LiftedResult(status, actions if status == "solved" else [], None,
                           time.monotonic() - start, len(plan), message=message,
                           decisions=dict(self.counts), firings=dict(self.firings))
        if status == "solved":
            ok, cost, why = replay(self.task, actions)
            res.valid, res.cost = ok, cost
            if not ok:
                res.status, res.message = "error", f"replay: {why}"
        res.time_s = time.monotonic() - start
        return res

    def _descend(self, plan: list[tuple[Operator, Env]], limit: int, commit: bool
                 ) -> tuple[str, str]:
        """Descents until the goals hold, appending each one's action to ``plan``."""
        deadline = self.deadline
        top: GoalAtom | None = None
        while True:
            if deadline is not None and time.monotonic() > deadline:
                return "timeout", "gave up at the time limit"
            if len(plan) >= limit:
                return "timeout", f"gave up after {limit} actions"
            if top is not None and self._holds_goal(top):
                top = None
            visited: set[GoalAtom] = set()
            leaf: tuple[Operator, Env] | None = None
            if top is not None:  # commit: keep descending for the same top-level goal
                visited.add(top)
                leaf = self._achieve(top, (), visited)
            if leaf is None:
                top = None
                if self.goals_hold():
                    return "solved", ""
                for g in self._decide_goals(self._top_groups(), None, ()):
                    if g in visited:
                        continue
                    visited.add(g)
                    leaf = self._achieve(g, (), visited)
                    if leaf is not None:
                        top = g if commit else None
                        break
            if leaf is None:
                why = "no applicable action reached by the descent"
                if self.counts.get("depth-limit"):
                    why += f" (branches cut at {MAX_DEPTH} subgoals deep)"
                return "gave-up", why
            self.apply(*leaf)
            plan.append(leaf)

    def close(self) -> None:
        """Drop the compiled rules: their closures and the evaluator refer to each other, a
        cycle that would wait for the cyclic collector (whose pass then lands in the timed
        part of the next run)."""
        self.fs.close()
        self.spaces.minimiser.close()
        self.ev.close()

    def _holds_goal(self, g: GoalAtom) -> bool:
        return (g[0] in self.state.atoms) == g[1]

    def _achieve(self, goal: GoalAtom, stack: tuple[GoalAtom, ...],
                 visited: set[GoalAtom]) -> tuple[Operator, Env] | None:
        return next(self._achieve_all(goal, stack, visited), None)

    def _achieve_all(self, goal: GoalAtom, stack: tuple[GoalAtom, ...],
                     visited: set[GoalAtom], shallow: bool = False
                     ) -> Iterator[tuple[Operator, Env]]:
        """Applicable instances the descent reaches for ``goal``, in the rules' order. The
        first is the descent's (an instance that needs subgoals and reaches none ends it,
        as in GPS); resuming yields its alternatives, the deepest choice varied first, each
        an instance that applies as it stands (after the first leaf, or when ``shallow``,
        nothing is subgoaled: an alternative is one choice away from the descent's)."""
        atom, positive = goal
        groups: list[Group] = []
        for op, eff, canon in self.achievers.get((atom[0], positive), []):
            fixed = match(eff, atom[1:], {})
            if fixed is None:
                continue
            groups.append(Group(True, op.name, True, canon, fixed,
                                self._static_conds[op.name]))
        want = _Want(shallow)
        for grp, cand in self._decide(Choice.BINDINGS, groups, goal, stack, want):
            got = self._instance(grp, cand)
            if got is None:
                continue
            op, binding = got
            missing = self._missing(op, binding)
            if not missing:
                want.applicable_only = True  # reached: the rest are alternatives
                yield op, binding
                continue
            if want.applicable_only:
                continue
            if any((m[0][0], m[1]) not in self.achievers for m in missing):
                self.fs.count("unreachable")  # no operator left can make it hold
                continue
            if goal in missing or any(m in stack for m in missing):
                self.fs.count("goal-loop")
                continue
            if len(stack) >= MAX_DEPTH:
                self.fs.count("depth-limit")
                return
            sub_groups = [Group(False, m[0][0], m[1], _goal_vars(m[0]),
                                dict(zip(_goal_vars(m[0]), m[0][1:], strict=True)))
                          for m in missing]
            below = (*stack, goal)
            for sub in self._decide_goals(sub_groups, goal, below):
                if sub in visited:
                    continue
                visited.add(sub)
                for leaf in self._achieve_all(sub, below, visited, want.applicable_only):
                    want.applicable_only = True
                    yield leaf
            if not want.applicable_only:
                return

    def _instance(self, grp: Group, cand: Env) -> tuple[Operator, Env] | None:
        """The operator instance of a bindings candidate; None where its types or
        (in)equalities rule it out (the joins bind by facts, which know no types)."""
        op, pairs = self._ops[grp.name]
        binding = {v: cand[c] for v, c in pairs}
        if not self._well_typed(op, binding):
            return None
        if any(binding.get(a, a) != binding.get(b, b) for a, b in op.eq) or any(
                binding.get(a, a) == binding.get(b, b) for a, b in op.neq):
            return None
        return op, binding

    def _missing(self, op: Operator, binding: Env) -> list[GoalAtom]:
        state = self.state.atoms  # the bare set: membership without a Python-level call
        missing: list[GoalAtom] = [(a, True) for a in (substitute(p, binding)
                                                       for p in op.pre) if a not in state]
        missing += [(a, False) for a in (substitute(p, binding) for p in op.neg)
                    if a in state]
        return missing

    def _applies(self, grp: Group, cand: Env) -> bool:
        got = self._instance(grp, cand)
        return got is not None and not self._missing(*got)

    def leaves(self, limit: int) -> list[tuple[Operator, Env]]:
        """Up to ``limit`` distinct applicable instances the descent reaches from the current
        state, in the rules' order: the first is the one the descent applies, the others its
        alternatives (the choices of an anytime search). Empty when the goals hold or the
        descent reaches nothing. The state must not change while they are generated."""
        out: list[tuple[Operator, Env]] = []
        if limit <= 0 or self.goals_hold():
            return out
        seen: set[tuple[str, tuple[str, ...]]] = set()
        visited: set[GoalAtom] = set()
        for g in self._decide_goals(self._top_groups(), None, ()):
            if g in visited:
                continue
            visited.add(g)
            for op, b in self._achieve_all(g, (), visited, bool(out)):
                key = (op.name, tuple(b[v] for v in op.variables))
                if key not in seen:
                    seen.add(key)
                    out.append((op, b))
                    if len(out) >= limit:
                        return out
        return out

    def goals_hold(self) -> bool:
        return all(self._holds_goal(g) for g in self._goals)

    def estimate(self, e: ast.Expr) -> float | None:
        """The value of a closed expression (a rule file's lower bound) in the current state."""
        view = self.fs.view()
        return self.ev.value(e, {}, view)

    def _well_typed(self, op: Operator, binding: Env) -> bool:
        return all(t is None or binding[v] in self.fs.objects(t) for v, t in op.params)

    def apply(self, op: Operator, binding: Env) -> Undo:
        """Apply the instance; what changed, for :meth:`undo`."""
        state = self.state.atoms
        removed = [a for a in (substitute(p, binding) for p in op.delete) if a in state]
        for a in removed:
            self._set(a, False)
        added = [a for a in (substitute(p, binding) for p in op.add) if a not in state]
        for a in added:
            self._set(a, True)
        return removed, added

    def undo(self, change: Undo) -> None:
        """Take back one :meth:`apply` (the last one not taken back)."""
        removed, added = change
        for a in reversed(added):
            self._set(a, False)
        for a in reversed(removed):
            self._set(a, True)

    def _set(self, a: Atom, present: bool) -> None:
        pending = self.ev.pending
        if present:
            self.state.add(a)
            if a in self._goal_pos:
                pending[True].remove(a)
            if a in self._goal_neg:
                pending[False].add(a)
        else:
            self.state.remove(a)
            if a in self._goal_pos:
                pending[True].add(a)
            if a in self._goal_neg:
                pending[False].remove(a)

    def _top_groups(self) -> list[Group]:
        if self._top is None:
            self._top = self._make_top_groups()
        return self._top

    def _make_top_groups(self) -> list[Group]:
        groups: dict[tuple[str, bool], Group] = {}
        for atom, positive in self._goals:
            if (atom[0], positive) in groups:
                continue
            vs = _goal_vars(atom)
            ref = ast.GoalRef(ast.GoalKind.PENDING, atom[0], vs, positive, frozenset(vs))
            groups[(atom[0], positive)] = Group(False, atom[0], positive, vs, {}, (ref,))
        return list(groups.values())

    def _decide_goals(self, groups: list[Group], current: GoalAtom | None,
                      stack: tuple[GoalAtom, ...]) -> Iterator[GoalAtom]:
        for grp, cand in self._decide(Choice.GOAL, groups, current, stack):
            yield (grp.name, *(cand[v] for v in grp.vars)), grp.positive

    # ------------------------------------------------------------ one choice point

    def _decide(self, choice: Choice, groups: list[Group], current: GoalAtom | None,
                stack: tuple[GoalAtom, ...], want: _Want | None = None
                ) -> Iterator[tuple[Group, Env]]:
        """The candidates of ``groups``, best first by the rules for ``choice``; after the
        first, only instances that apply now if ``want`` says so when they are asked for.
        The operator and bindings choices are one here: a bindings select keeps only among
        its own operator's instances, never drops another's (as where the operator is
        chosen first)."""
        rules = self._kinds[choice]
        self.fs.count(choice.value)
        view = self.fs.view(current, stack)
        got = decide(ChoicePoint(self.spaces, current, view), rules, groups, self.firings,
                     by=_operator if choice is Choice.BINDINGS else None)
        first = next(((g, c) for g in got.order for c in self.spaces.candidates(g, view)),
                     None)
        if first is None:
            return
        yield first
        # Alternatives (a goal loop, a dead end below): every candidate, fully ordered.
        self.fs.count("alternatives")
        rest: list[tuple[Group, Env]] = []
        keys: list[tuple[Key, ...]] = []
        only = want is not None and want.applicable_only
        for g in got.live:
            for cand in self.spaces.candidates(g, view):
                if g.name == first[0].name and cand == first[1]:
                    continue
                if only and not self._applies(g, cand):
                    continue
                rest.append((g, cand))
                keys.append(self.spaces.prefer_key(rules.prefers, g, cand, current, view))
        yield from ordered(rest, keys)


def plan_lifted(task: Task, rules: RuleSet | None, time_limit: float | None = None,
                commit: bool = False) -> LiftedResult:
    """Plan ``task`` without grounding (see the module's docstring); the plan is replayed."""
    with gc_paused():  # many small acyclic objects: the collector's passes would double it
        start = time.monotonic()
        # the limit counts the planner's set-up (a 200x200 board's indexes) too
        try:
            lp = LiftedPlanner(task, rules, None if time_limit is None else start + time_limit)
        except OutOfTime:
            return LiftedResult("timeout", [], None, time.monotonic() - start,
                                message="gave up at the time limit (while setting up)")
        left = None if time_limit is None else max(0.0, time_limit - (time.monotonic() - start))
        try:
            return lp.solve(left, commit=commit)
        finally:
            lp.close()


def _check(deadline: float | None) -> None:
    if deadline is not None and time.monotonic() > deadline:
        raise OutOfTime


def _operator(g: Group) -> str:
    return g.name


def _op_var(op: str, v: str) -> str:
    return f"{v}#{op}"


def _goal_var(pred: str, i: int) -> str:
    return f"?{i}#{pred}"


@cache
def _goal_vars_of(pred: str, arity: int) -> tuple[str, ...]:
    return tuple(_goal_var(pred, i) for i in range(arity))


def _goal_vars(atom: Atom) -> tuple[str, ...]:
    return _goal_vars_of(atom[0], len(atom) - 1)


def _predicate_types(ops: Iterable[Operator]) -> dict[str, tuple[str | None, ...]]:
    out: dict[str, tuple[str | None, ...]] = {}
    for op in ops:
        types = dict(op.params)
        for p in (*op.pre, *op.neg, *op.add, *op.delete):
            if p[0] not in out:
                out[p[0]] = tuple(types.get(t) if is_var(t) else None for t in p[1:])
    return out
