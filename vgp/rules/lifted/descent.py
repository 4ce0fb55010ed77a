"""Lifted means-ends planning guided by control rules: boards too large to ground.

Grounding a 200x200 mixed-pieces board gives 1.6e9 arm moves, so this engine never grounds.
The state is a mutable set of facts with indexes by predicate and by argument position; an
operator instance is found by unifying one of its add effects with the goal (PRODIGY-style
means-ends), and its other parameters are left free: the candidates of a choice point are a
*space* (the operator's free parameters, or the pending goals of a predicate, under the
constraints the rules added), never a list. The rules' select / reject / prefer are evaluated
on that space by joining their formulas against the state (``vgp.rules.evaluate``), and a
``(min E ...)`` key whose first term is a function of two objects ("the closest empty cell to
?a") is answered by asking the function table for objects in increasing value from the bound
one (its optional ``nearest(name, origin)``; ``symmetric``: names with f(a, b) == f(b, a)) and
stopping at the first value worse than the best found. Where the state's indexes bound the
objects that can qualify to a few (the free goal cells of one letter), those are scanned; a set
asked for repeatedly gets a spatial index from the table (optional ``spatial_index(name)``:
``add``, ``remove``, ``nearest(origin)``), kept up to date as facts change, and is searched
outward through it. Without these methods the space is scanned.

Semantics follow :mod:`vgp.rules.policy` with two differences: ties the rules leave are broken
by the names of the objects a ``min`` key's variables take (else by generation order: there is
no h_add estimate without a grounding), the same whichever way the minimum was found; and a
``(min K1 K2)`` key is minimised term by term over the joint bindings (a binding whose K1 is
best but K2 undefined hides others; the shipped rules never meet it). Prefers, like selects,
stop once one candidate is left, so a rule's firings count only decisions it could change.
The operator and bindings choices are one decision here: a bindings select narrows only its
own operator's instances (as the ground engine's bindings choice, made after the operator's),
and instances whose static preconditions fail or whose values have the wrong type are never
candidates.
The descent mirrors :func:`vgp.gps.search.means_ends`: from the top-level goal the rules
prefer, the first instance that is not a goal loop is applied when applicable, else its
missing preconditions are subgoaled; the first applicable instance reached is applied and the
descent starts over from the new state (``commit=False``, the ground engine's regime), or
(``commit=True``) the same descent continues until its top-level goal holds, re-deciding only
below it.

A key ``(if F a b)`` with constant branches is answered by asking whether some candidate
satisfies the cheaper side. Only each decision's best candidate is found that way; its
alternatives (asked for after a goal loop or a dead end) are enumerated and fully ordered,
which is slow on a large board, and so is planning without rules: there every choice is a
full enumeration.

Every plan is replayed by :func:`replay` on a plain set of facts before it is returned.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import cache
from typing import Any, ClassVar, cast

from vgp.gps.ground import GroundTask
from vgp.gps.grounding_size import possible_operators
from vgp.gps.replay import replay
from vgp.gps.task import Atom, Operator, Task, gc_paused, is_var, substitute
from vgp.model.plan import Action
from vgp.rules import ast
from vgp.rules.ast import Action as RuleAction
from vgp.rules.ast import Choice, Rule, RuleSet
from vgp.rules.evaluate import Env, Evaluator, GoalAtom, View, match
from vgp.rules.joins import not_goal_twin as _not_goal_twin
from vgp.rules.simplify import rule_without, without

Args = tuple[str, ...]
Key = tuple[float, ...]
Undo = tuple[list[Atom], list[Atom]]  # the facts an action removed and added
PROBE = 48  # fewer qualifying objects than this: scan them rather than look outward
# Subgoals below a top-level goal beyond which a branch is given up (each is a Python frame:
# a rule-less descent on a large board went past the interpreter's recursion limit).
MAX_DEPTH = 300


class LiftedState:
    """Facts with incremental indexes: per predicate, and per (predicate, position, value).

    Serves :class:`vgp.rules.evaluate.Evaluator` in place of a ground state's index (the same
    ``by_pred`` / ``lookup`` / ``in`` interface, atoms instead of fact ids).

    Given ``goals``, it also keeps ``off_goal``: its atoms that are not among them (the
    blocks still to move), in the same order as here, so that a join over "a fact that is
    not a goal" scans those rather than every fact."""

    def __init__(self, atoms: Iterable[Atom] = (), goals: frozenset[Atom] | None = None
                 ) -> None:
        self.atoms: set[Atom] = set()
        self.version = 0  # counts the changes: what is computed from the state keys on it
        self.by_pred: dict[str, dict[Args, None]] = {}
        self._by_pos: dict[tuple[str, int], dict[str, dict[Args, None]]] = {}
        self._goals = goals if goals is not None else frozenset()
        self.off_goal: LiftedState | None = None if goals is None else LiftedState()
        # Indexes kept up to date with the values at one position of some facts (see watch).
        self._watches: dict[str, list[tuple[int | None, str | None, int, Any]]] = {}
        for a in atoms:
            self.add(a)

    def __contains__(self, atom: object) -> bool:
        return atom in self.atoms

    def __len__(self) -> int:
        return len(self.atoms)

    def add(self, atom: Atom) -> None:
        if atom in self.atoms:
            return
        self.version += 1
        self.atoms.add(atom)
        pred, args = atom[0], atom[1:]
        self.by_pred.setdefault(pred, {})[args] = None
        for i, v in enumerate(args):
            self._by_pos.setdefault((pred, i), {}).setdefault(v, {})[args] = None
        if self.off_goal is not None and atom not in self._goals:
            self.off_goal.add(atom)
        for kpos, kval, pos, index in self._watches.get(pred, ()):
            if kpos is None or args[kpos] == kval:
                index.add(args[pos])

    def remove(self, atom: Atom) -> None:
        if atom not in self.atoms:
            return
        self.version += 1
        self.atoms.discard(atom)
        pred, args = atom[0], atom[1:]
        del self.by_pred[pred][args]
        for i, v in enumerate(args):
            index = self._by_pos[(pred, i)]
            at = index[v]
            del at[args]
            if not at:  # so that the index's size counts the values that have facts
                del index[v]
        if self.off_goal is not None:
            self.off_goal.remove(atom)
        for kpos, kval, pos, index in self._watches.get(pred, ()):
            if kpos is None or args[kpos] == kval:
                index.remove(args[pos])

    def watch(self, pred: str, kpos: int | None, kval: str | None, pos: int, index: Any) -> None:
        """Keep ``index`` (``add``/``remove`` of a value, a multiset) holding the values at
        ``pos`` of the facts of ``pred`` (those with ``kval`` at ``kpos``, if given)."""
        facts = self.by_pred.get(pred, {}) if kpos is None else \
            self._by_pos.get((pred, kpos), {}).get(cast(str, kval), {})
        for args in facts:
            index.add(args[pos])
        self._watches.setdefault(pred, []).append((kpos, kval, pos, index))

    def values_at(self, pred: str, pos: int) -> dict[str, dict[Args, None]]:
        """The facts of ``pred`` by their value at ``pos`` (only values that have some)."""
        return self._by_pos.setdefault((pred, pos), {})

    def lookup(self, pred: str, pos: int, value: str) -> Iterable[Args]:
        index = self._by_pos.get((pred, pos))
        if index is None:
            return ()
        return index.get(value, ())


class _LiftedEvaluator(Evaluator):
    """The rules' evaluator over a lifted state; pending goals come from an index kept up to
    date as actions apply (the ground evaluator filters every goal of the predicate), and
    so do the state's facts that are not goals."""

    pending: dict[bool, LiftedState]
    exact_pending = True
    has_off_goal = True

    def pending_facts(self, positive: bool, view: View) -> Any:
        return self.pending[positive]

    def off_goal_facts(self, view: View) -> Any:
        got = cast(LiftedState, view.facts).off_goal
        assert got is not None, "a lifted state built without its goals"
        return got

    def _namespace(self) -> dict[str, Any]:
        return {**super()._namespace(), "off_goal_facts": self.off_goal_facts,
                "pending_sets": {k: v.atoms for k, v in self.pending.items()}}


class _Identity:
    """``fact_id`` of the evaluator's ground task: here a fact is its own id."""

    def get(self, atom: Atom, default: object = None) -> Atom:
        return atom


@dataclass
class _LiftedTask:
    """What :class:`Evaluator` reads of a ground task, for a lifted one."""

    task: Task
    fact_id: _Identity = field(default_factory=_Identity)
    facts: tuple[Atom, ...] = ()


@dataclass
class _Group:
    """Candidates of one kind: a goal predicate (``op`` False) or an operator's instances.

    ``vars`` are the positions' canonical variables, ``fixed`` the values known (from the
    goal the instance achieves), ``conds`` the constraints on the others; ``explicit`` lists
    the candidates once a select has narrowed them to a few."""

    op: bool
    name: str
    positive: bool
    vars: tuple[str, ...]
    fixed: Env
    conds: tuple[ast.Formula, ...] = ()
    explicit: list[Env] | None = None

    _KEEP: ClassVar[Any] = object()

    def but(self, fixed: Any = _KEEP, conds: Any = _KEEP, explicit: Any = _KEEP) -> _Group:
        """A copy with some fields changed (``dataclasses.replace`` costs more: many)."""
        keep = _Group._KEEP
        return _Group(self.op, self.name, self.positive, self.vars,
                      self.fixed if fixed is keep else fixed,
                      self.conds if conds is keep else conds,
                      self.explicit if explicit is keep else explicit)


@dataclass
class _Prepared:
    """A rule rewritten over one group's canonical variables."""

    rule: Rule
    formula: tuple[ast.Formula, ...]  # conjuncts of :if, the action's formula, pattern tests
    keys: tuple[ast.Expr, ...]
    own: tuple[str, ...]  # the rule's variables besides the candidate's and the goal's
    atoms: tuple[ast.Atom, ...] = ()  # the formula's conjuncts that are state atoms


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


@dataclass
class _Pool:
    """Where the values of a variable can come from: the facts of one conjunct ``atom`` in
    ``src`` (with ``kval`` at ``kpos`` when a position is bound), ``size`` of them."""

    size: int
    facts: Iterable[Any]  # the index by y's value (kpos None), or the facts with kval there
    atom: ast.Atom | ast.GoalRef
    src: LiftedState
    kpos: int | None
    kval: str | None
    pos: int

    @property
    def values(self) -> Iterable[str]:
        """The values of y the pool holds (repeats possible), afresh at each call."""
        if self.kpos is None:
            return cast(Iterable[str], self.facts)
        return (a[self.pos] for a in self.facts)


@dataclass
class _Want:
    """What a descent still asks of a choice point: after its first leaf, only instances
    that apply as they stand (alternatives one choice away), not subgoals."""

    applicable_only: bool = False


class OutOfTime(Exception):
    """The time limit passed inside a descent (one descent may enumerate for long)."""


class LiftedPlanner:
    """Plans one task by lifted means-ends descent under a rule set."""

    def __init__(self, task: Task, rules: RuleSet | None) -> None:
        self.task = task
        self.rules = rules.rules if rules is not None else []
        self.lower_bound = rules.lower_bound if rules is not None else None
        self.functions: Mapping[tuple[str, tuple[str, ...]], float] = task.functions
        self.nearest: Callable[[str, str], Iterator[tuple[str, float]]] | None = getattr(
            task.functions, "nearest", None)
        self.symmetric: frozenset[str] = frozenset(getattr(task.functions, "symmetric", ()))
        self.pred_types = _predicate_types(task.operators)
        var_types: dict[str, str | None] = dict(rules.var_types if rules is not None else {})
        for op in task.operators:
            for v, t in op.params:
                var_types[_op_var(op.name, v)] = t
        for pred, types in self.pred_types.items():
            for i, t in enumerate(types):
                var_types[_goal_var(pred, i)] = t
        self.var_types = var_types
        self.ev = _LiftedEvaluator(cast(GroundTask, _LiftedTask(task)), var_types)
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
        # Per choice point: its select, reject and prefer rules, in file order, and its name.
        self._kinds = {c: ([r for r in self.rules if r.choice is c
                            and r.action is RuleAction.SELECT],
                           [r for r in self.rules if r.choice is c
                            and r.action is RuleAction.REJECT],
                           [r for r in self.rules if r.choice is c
                            and r.action is RuleAction.PREFER], c.value) for c in Choice}
        self.counts: dict[str, int] = {}
        self._prepared: dict[tuple[str, bool, str, bool], _Prepared | None] = {}
        self._compiled: dict[tuple[int, frozenset[str]], tuple[Any, Any]] = {}
        self._conj_cache: dict[tuple[int, ...], tuple[ast.And, tuple[ast.Formula, ...]]] = {}
        self._typed: dict[str | None, frozenset[str]] = {}
        self._neg_cache: dict[int, tuple[ast.Formula, ast.Formula]] = {}
        self.deadline: float | None = None
        self._spatial: dict[tuple[Any, ...], Any] = {}
        # Per formula and set of bound variables: what only their shape decides (the
        # formula is kept alive with it, so that its id stays its own).
        self._shapes: dict[tuple[Any, ...], tuple[ast.Formula, Any]] = {}
        self._asked: set[tuple[Any, ...]] = set()
        self._goal_pos = frozenset(task.goal)
        # Sorted: the order facts enter the indexes is the order joins meet them, and a
        # frozenset's order changes with the interpreter's string hashing.
        self.state = LiftedState(sorted(task.init), self._goal_pos)
        self._goal_neg = frozenset(task.goal_neg)
        self.ev.pending = {
            True: LiftedState(g for g in task.goal if g not in self.state),
            False: LiftedState(g for g in task.goal_neg if g in self.state)}
        self._top: list[_Group] | None = None
        self._goals: list[GoalAtom] = [(g, True) for g in task.goal] + [
            (g, False) for g in task.goal_neg]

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
        self._compiled.clear()
        self._shapes.clear()
        self.ev.close()

    def _holds_goal(self, g: GoalAtom) -> bool:
        return (g[0] in self.state) == g[1]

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
        groups: list[_Group] = []
        for op, eff, canon in self.achievers.get((atom[0], positive), []):
            fixed = match(eff, atom[1:], {})
            if fixed is None:
                continue
            groups.append(_Group(True, op.name, True, canon, fixed,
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
                self._count("unreachable")  # no operator left can make it hold
                continue
            if goal in missing or any(m in stack for m in missing):
                self._count("goal-loop")
                continue
            if len(stack) >= MAX_DEPTH:
                self._count("depth-limit")
                return
            sub_groups = [_Group(False, m[0][0], m[1], _goal_vars(m[0]),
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

    def _instance(self, grp: _Group, cand: Env) -> tuple[Operator, Env] | None:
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
        state = self.state
        missing: list[GoalAtom] = [(a, True) for a in (substitute(p, binding)
                                                       for p in op.pre) if a not in state]
        missing += [(a, False) for a in (substitute(p, binding) for p in op.neg)
                    if a in state]
        return missing

    def _applies(self, grp: _Group, cand: Env) -> bool:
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
        view = View(cast(frozenset[int], self.state), None, (), facts=cast(Any, self.state))
        return self.ev.value(e, {}, view)

    def _well_typed(self, op: Operator, binding: Env) -> bool:
        return all(t is None or binding[v] in self._objects(t) for v, t in op.params)

    def apply(self, op: Operator, binding: Env) -> Undo:
        """Apply the instance; what changed, for :meth:`undo`."""
        state = self.state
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

    def _top_groups(self) -> list[_Group]:
        if self._top is None:
            self._top = self._make_top_groups()
        return self._top

    def _make_top_groups(self) -> list[_Group]:
        groups: dict[tuple[str, bool], _Group] = {}
        for atom, positive in self._goals:
            if (atom[0], positive) in groups:
                continue
            vs = _goal_vars(atom)
            ref = ast.GoalRef(ast.GoalKind.PENDING, atom[0], vs, positive, frozenset(vs))
            groups[(atom[0], positive)] = _Group(False, atom[0], positive, vs, {}, (ref,))
        return list(groups.values())

    def _decide_goals(self, groups: list[_Group], current: GoalAtom | None,
                      stack: tuple[GoalAtom, ...]) -> Iterator[GoalAtom]:
        for grp, cand in self._decide(Choice.GOAL, groups, current, stack):
            yield (grp.name, *(cand[v] for v in grp.vars)), grp.positive

    # ------------------------------------------------------------ one choice point

    def _decide(self, choice: Choice, groups: list[_Group], current: GoalAtom | None,
                stack: tuple[GoalAtom, ...], want: _Want | None = None
                ) -> Iterator[tuple[_Group, Env]]:
        """The candidates of ``groups``, best first by the rules for ``choice``; after the
        first, only instances that apply now if ``want`` says so when they are asked for."""
        selects, rejects, prefers, what = self._kinds[choice]
        self._count(what)
        view = View(cast(frozenset[int], self.state), current, stack,
                    facts=cast(Any, self.state))
        if choice is Choice.BINDINGS and len({g.name for g in groups}) > 1:
            # The ground engine chooses the operator first, then its bindings: a bindings
            # select keeps only among its own operator's instances, never drops another's.
            live = []
            for name in dict.fromkeys(g.name for g in groups):
                live += self._selected(selects, [g for g in groups if g.name == name],
                                       current, view)
        else:
            live = self._selected(selects, groups, current, view)
        many: bool | None = None  # more than one candidate in ``live`` (None: not known)
        for r in rejects:
            many = None
            kept: list[_Group] = []
            for g in live:
                prep, env = self._rule_for(r, g, current)
                if prep is None or env is None:
                    kept.append(g)
                    continue
                g2 = self._narrow(g, self._not(self._exists(prep)), env, view)
                if self._count_upto([g2], 1, view):
                    kept.append(g2)
            live = kept
        best_groups = live
        if prefers and (many if many is not None else self._count_upto(live, 2, view) > 1):
            for n, r in enumerate(prefers):
                # One candidate left: the later prefers cannot change it (as for selects).
                if n and self._count_upto(best_groups, 2, view) <= 1:
                    break
                scored = []
                for g in best_groups:
                    prep, env = self._rule_for(r, g, current)
                    pk: tuple[Key, _Group] | None = None
                    if prep is not None and env is not None:
                        if prep.keys:
                            am = self._argmin(g, prep, env, view)
                            if am is not None:
                                pk = ((0.0, *am[0]), am[1])
                        else:
                            g2 = self._narrow(g, self._exists(prep), env, view)
                            if self._count_upto([g2], 1, view):
                                pk = ((0.0,), g2)
                    scored.append(pk if pk is not None else ((1.0,), g))
                if any(k[0] == 0.0 for k, _ in scored):
                    self.firings[r.name] += 1
                best = min(k for k, _ in scored)
                best_groups = [g for k, g in scored if k == best]
        first: tuple[_Group, Env] | None = None
        for g in best_groups:
            for cand in self._candidates(g, view):
                first = (g, cand)
                break
            if first is not None:
                break
        if first is None:
            return
        yield first
        # Alternatives (a goal loop, a dead end below): every candidate, fully ordered.
        self._count("alternatives")
        rest: list[tuple[tuple[Key, ...], int, _Group, Env]] = []
        only = want is not None and want.applicable_only
        for g in live:
            for cand in self._candidates(g, view):
                if g.name == first[0].name and cand == first[1]:
                    continue
                if only and not self._applies(g, cand):
                    continue
                rest.append((self._prefer_key(prefers, g, cand, current, view), len(rest),
                             g, cand))
        rest.sort(key=lambda x: (x[0], x[1]))
        for _, _, g, cand in rest:
            yield g, cand

    def _selected(self, selects: list[Rule], live: list[_Group], current: GoalAtom | None,
                  view: View) -> list[_Group]:
        """``live`` narrowed by the select rules, each keeping the candidates it matches and
        satisfies (with a key: those of the best key); a select that would keep none, or
        with one candidate left, is skipped."""
        many: bool | None = None  # more than one candidate in ``live`` (None: not known)
        for r in selects:
            if many is None:
                many = self._count_upto(live, 2, view) > 1
            if not many:
                break
            scored: list[tuple[Key, _Group]] = []
            for g in live:
                prep, env = self._rule_for(r, g, current)
                if prep is None or env is None:
                    continue
                if prep.keys:
                    got = self._argmin(g, prep, env, view)
                    if got is not None:
                        scored.append(got)
                else:
                    g2 = self._narrow(g, self._exists(prep), env, view)
                    if self._count_upto([g2], 1, view):
                        scored.append(((), g2))
            if not scored:
                continue
            best = min(k for k, _ in scored)
            self.firings[r.name] += 1
            live = [g for k, g in scored if k == best]
            many = None
        return live

    def _prefer_key(self, prefers: list[Rule], g: _Group, cand: Env, current: GoalAtom | None,
                    view: View) -> tuple[Key, ...]:
        one = g.but(fixed={**g.fixed, **cand}, conds=(), explicit=None)
        out: list[Key] = []
        for r in prefers:
            prep, env = self._rule_for(r, one, current)
            k: Key = (1.0,)
            if prep is not None and env is not None:
                if prep.keys:
                    got = self._argmin(one, prep, env, view)
                    if got is not None:
                        k = (0.0, *got[0])
                elif self._holds(self._conj((self._exists(prep),)), {**one.fixed, **env},
                                 view):
                    k = (0.0,)
            out.append(k)
        return tuple(out)

    def _count(self, what: str) -> None:
        self.counts[what] = self.counts.get(what, 0) + 1
        if self.deadline is not None and time.monotonic() > self.deadline:
            raise OutOfTime

    # ------------------------------------------------------------ rules on a group

    def _rule_for(self, r: Rule, g: _Group, current: GoalAtom | None
                  ) -> tuple[_Prepared | None, Env | None]:
        """The rule over ``g``'s variables, and the bindings its ``:goal`` takes from the goal
        decided for (None, None when the rule does not apply to ``g``)."""
        key = (r.name, g.op, g.name, g.positive)
        if key not in self._prepared:
            self._prepared[key] = self._prepare(r, g)
        prep = self._prepared[key]
        if prep is None:
            return None, None
        env: Env = {}
        if r.goal is not None:
            if current is None or current[0][0] != r.goal.name or current[1] != r.goal.positive:
                return None, None
            got = match(r.goal.args, current[0][1:], {})
            if got is None:
                return None, None
            env = got
        if not self._possible(prep, env, g):
            return None, None  # as if evaluated and holding for no candidate
        return prep, env

    def _possible(self, prep: _Prepared, env: Env, g: _Group) -> bool:
        """False when a state atom the rule's formula requires has no fact at all (with
        the values known): ``(hand-empty)`` while holding. Cheap, and skips the search."""
        state = self.state
        for c in prep.atoms:
            for k, t in enumerate(c.args):
                v = env.get(t, g.fixed.get(t)) if ast.is_var(t) else t
                if v is not None:
                    if not state.lookup(c.pred, k, v):
                        return False
                    break
            else:
                if not (state.by_pred.get(c.pred) if c.args else (c.pred,) in state):
                    return False
        return True

    def _prepare(self, r: Rule, g: _Group) -> _Prepared | None:
        p = r.candidate
        if p.name != g.name or (not g.op and p.positive != g.positive):
            return None
        if len(p.args) != len(g.vars):
            return None
        mapping: dict[str, str] = {}
        tests: list[ast.Formula] = []
        for t, canon in zip(p.args, g.vars, strict=True):
            if not ast.is_var(t):
                tests.append(ast.Same(canon, t, frozenset({canon})))
            elif t in mapping:
                tests.append(ast.Same(mapping[t], canon, frozenset({mapping[t], canon})))
            else:
                mapping[t] = canon
        goal_vars = {t for t in (r.goal.args if r.goal else ()) if ast.is_var(t)}
        # A :goal variable that is also the candidate's: the goal's value becomes a test.
        for v in sorted(goal_vars & set(mapping)):
            tests.append(ast.Same(mapping[v], v, frozenset({mapping[v], v})))
        parts: list[ast.Formula] = list(tests)
        for f in (r.cond, r.test):
            if f is not None:
                parts.extend(_conjuncts(_rename(f, mapping)))
        keys = tuple(_rename(k, mapping) for k in r.keys)
        fv: set[str] = set()
        for f in parts:
            fv |= f.fv
        for k in keys:
            fv |= k.fv
        own = tuple(sorted(fv - set(g.vars) - goal_vars))
        if r.maximize:
            keys = tuple(ast.Arith("-", (k,), k.fv) for k in keys)
        atoms = tuple(c for c in parts if isinstance(c, ast.Atom) and not c.static)
        return _Prepared(r, tuple(parts), keys, own, atoms)

    def _exists(self, prep: _Prepared) -> ast.Formula:
        body = self._conj(prep.formula)
        own = tuple(v for v in prep.own if v in body.fv)
        if not own:
            return body if len(prep.formula) != 1 else prep.formula[0]
        key = (id(prep), -1)
        got = self._conj_cache.get(key)
        if got is None:
            ex = ast.Exists(own, body, body.fv - frozenset(own))
            got = self._conj_cache[key] = (cast(ast.And, ex), (ex,))
        return got[0]

    def _narrow(self, g: _Group, f: ast.Formula, env: Env, view: View) -> _Group:
        if g.explicit is not None:
            return g.but(explicit=[c for c in g.explicit
                                   if self._holds(f, {**env, **c}, view)])
        # The rule's :goal bindings ride along in ``fixed`` (its variables are its own).
        # Conjuncts side by side, so that the join picks the best generator among them all.
        return g.but(fixed={**g.fixed, **env} if env else g.fixed,
                     conds=(*g.conds, *_conjuncts(f)))

    def _candidates(self, g: _Group, view: View) -> Iterator[Env]:
        """Every candidate of ``g`` (its variables bound), each once, in generation order."""
        if g.explicit is not None:
            yield from g.explicit
            return
        free = [v for v in g.vars if v not in g.fixed]
        seen: set[tuple[str, ...]] = set()
        for s in self._solutions(self._conj(g.conds), g.fixed, view, free):
            k = tuple(s[v] for v in g.vars)
            if k not in seen:
                seen.add(k)
                yield {v: s[v] for v in g.vars}

    def _count_upto(self, groups: list[_Group], limit: int, view: View) -> int:
        n = 0
        for g in groups:
            if g.explicit is not None:
                n += len(g.explicit)
                if n >= limit:
                    return n
                continue
            # Distinct values of the free variables, without building candidates.
            free = [v for v in g.vars if v not in g.fixed]
            f = self._conj(g.conds)
            quick = self._quick_count(g, free)
            if quick is not None:
                n += quick
            elif not free:
                n += self._holds(f, g.fixed, view)
            else:
                seen: set[object] = set()
                one = free[0] if len(free) == 1 else None
                for s in self._solutions(f, g.fixed, view, free):
                    k = s[one] if one is not None else tuple([s[v] for v in free])
                    if k not in seen:
                        seen.add(k)
                        n += 1
                        if n >= limit:
                            return n
            if n >= limit:
                return n
        return n

    def _quick_count(self, g: _Group, free: list[str]) -> int | None:
        """The number of ``g``'s candidates where it needs no join: no constraint (every
        object of the free variables' types), or one state atom or pending goal over
        exactly the free variables (one candidate per fact); None otherwise."""
        if not g.conds:
            n = 1
            for v in free:
                n *= len(self._objects(self.var_types.get(v)))
            return n
        if len(g.conds) != 1:
            return None
        c = g.conds[0]
        if isinstance(c, ast.Atom) and not c.static:
            src = self.state
        elif isinstance(c, ast.GoalRef) and c.kind is ast.GoalKind.PENDING:
            src = self.ev.pending[c.positive]
        else:
            return None
        if list(c.args) != free or len(set(free)) != len(free) or len(free) != len(g.vars):
            return None
        return len(src.by_pred.get(c.pred, ()))

    # ------------------------------------------------------------ minimising keys

    def _argmin(self, g: _Group, prep: _Prepared, env: Env, view: View
                ) -> tuple[Key, _Group] | None:
        """The best key of ``prep`` over ``g`` and the group narrowed to the candidates that
        reach it; None when no candidate has a defined key."""
        f = self._conj((*g.conds, *prep.formula))
        frontier: list[tuple[Env, ast.And]]
        if g.explicit is not None:
            frontier = [({**env, **c}, f) for c in g.explicit]
        else:
            frontier = [({**env, **g.fixed}, f)]
        key: list[float] = []
        for e_key in prep.keys:
            best: float | None = None
            nxt: list[tuple[Env, ast.And]] = []
            for e, fe in frontier:
                got = self._min_over(fe, e, e_key, view)
                if got is None:
                    continue
                v, envs = got
                if best is None or v < best:
                    best, nxt = v, list(envs)
                elif v == best:
                    nxt.extend(envs)
            if best is None:
                return None
            key.append(best)
            frontier = self._bind_ahead(nxt, prep.keys[len(key):], view)
        free = list(g.vars)
        seen: set[tuple[str, ...]] = set()
        kept: list[Env] = []
        for e, fe in frontier:
            for s in self._solutions(fe, e, view, free):
                k = tuple(s[v] for v in g.vars)
                if k not in seen:
                    seen.add(k)
                    kept.append({v: s[v] for v in g.vars})
        if not kept:
            return None
        return tuple(key), g.but(explicit=kept)

    def _bind_ahead(self, frontier: list[tuple[Env, ast.And]], later: tuple[ast.Expr, ...],
                    view: View) -> list[tuple[Env, ast.And]]:
        """Each frontier binding extended by the variables the later keys do not mention,
        from the conjuncts free of theirs (the letter of the chosen block), so that probing
        for the later keys tests facts rather than joining them."""
        if not later:
            return frontier
        out: list[tuple[Env, ast.And]] = []
        for e, f in frontier:
            lv = frozenset(v for k in later for v in k.fv if v not in e)
            core = tuple(c for c in f.args if not (c.fv & lv) and not c.fv <= e.keys())
            need = sorted(set().union(*(c.fv for c in core)) - e.keys()) if core else []
            if not need:
                out.append((e, f))
                continue
            seen: set[tuple[str, ...]] = set()
            for s in self._solutions(self._conj(core), e, view, need):
                k = tuple(s[v] for v in need)
                if k not in seen:
                    seen.add(k)
                    out.append(({**e, **dict(zip(need, k, strict=True))}, f))
        return out

    def _min_over(self, f: ast.And, e: Env, expr: ast.Expr, view: View
                  ) -> tuple[float, list[tuple[Env, ast.And]]] | None:
        """The least value of ``expr`` over the solutions of ``f`` extending ``e``, and the
        extensions (by ``expr``'s variables, or by a constraint) reaching it."""
        unbound = sorted(v for v in expr.fv if v not in e)
        if not unbound:
            if not self._holds(f, e, view):
                return None
            v = self.ev.value(expr, e, view)
            return None if v is None else (v, [(e, f)])
        if (isinstance(expr, ast.IfExpr) and isinstance(expr.then, ast.Number)
                and isinstance(expr.other, ast.Number)):
            # (if F a b): the smaller value where some solution satisfies its side of F.
            sides = [(expr.cond, expr.then.value), (self._not(expr.cond), expr.other.value)]
            for side, v in sorted(sides, key=lambda sv: sv[1]):
                f2 = self._conj((*f.args, *_conjuncts(side)))
                if self._holds(f2, e, view):
                    return v, [(e, f2)]
            return None
        form = _nearest_form(expr)
        if form is not None and self.nearest is not None:
            fname, a, b, self_value = form
            ua, ub = a in unbound, b in unbound
            if ua and ub:
                origins = self._prefix_values(f, e, a, view)
                if origins is None and fname in self.symmetric:
                    origins = self._prefix_values(f, e, b, view)
                    a, b = b, a
                if origins is not None:
                    best: tuple[float, list[Env]] | None = None
                    for x in origins:
                        got = self._nearest_min(f, {**e, a: x}, expr, fname, x, b, self_value,
                                                view)
                        if got is None:
                            continue
                        if best is None or got[0] < best[0]:
                            best = got
                        elif got[0] == best[0]:
                            best[1].extend(got[1])
                    if best is not None and len(best[1]) > 1:  # by name, as a scan has them
                        best[1].sort(key=lambda t: tuple(t[v] for v in unbound))
                    return self._pairs(best, f)
            elif ub or fname in self.symmetric:
                x_term, y = (a, b) if ub else (b, a)
                x = e.get(x_term, x_term) if ast.is_var(x_term) else x_term
                return self._pairs(self._nearest_min(f, e, expr, fname, x, y, self_value, view),
                                   f)
        if len(unbound) == 1:  # a variable the state fixes (the arm's cell): try its values
            few = self._prefix_values(f, e, unbound[0], view)
            if few is not None:
                return self._pairs(self._best_of(f, e, expr, unbound[0], few, view), f)
        return self._pairs(self._scan_min(f, e, expr, unbound, view), f)

    @staticmethod
    def _pairs(got: tuple[float, list[Env]] | None, f: ast.And
               ) -> tuple[float, list[tuple[Env, ast.And]]] | None:
        return None if got is None else (got[0], [(e, f) for e in got[1]])

    def _not(self, f: ast.Formula) -> ast.Formula:
        """One negation object per formula (compiled forms are cached by identity)."""
        got = self._neg_cache.get(id(f))
        if got is None:
            got = self._neg_cache[id(f)] = (f, _negate(f))
        return got[1]

    def _prefix_values(self, f: ast.And, e: Env, var: str, view: View) -> list[str] | None:
        """The few values ``var`` takes under the conjuncts of ``f`` about it alone (the arm's
        cell); None when there are none such or too many."""
        key = (id(f), frozenset(f.fv & e.keys()), var, "prefix")
        got = self._shapes.get(key)
        if got is None:
            bound = set(e)
            prefix = tuple(c for c in f.args if var in c.fv and c.fv <= bound | {var})
            got = self._shapes[key] = (f, self._conj(prefix) if prefix else None)
        if got[1] is None:
            return None
        out: list[str] = []
        for s in self._solutions(got[1], e, view, [var]):
            if s[var] not in out:
                out.append(s[var])
                if len(out) > PROBE:
                    return None
        return out

    def _nearest_min(self, f: ast.And, e: Env, expr: ast.Expr, fname: str, x: str, y: str,
                     self_value: float | None, view: View) -> tuple[float, list[Env]] | None:
        """The least ``expr`` (``_nearest_form``: f(x, y), or K at y = x) over ``y``, ties in
        name order: objects are taken outward from ``x`` until one qualifies and the next is
        farther. Where an index of the state bounds the objects that can qualify to a few
        (``PROBE``, or four times the probes made so far), those are evaluated instead (the
        far end of a nearly finished board); a larger such set asked for again is walked
        outward through the table's spatial index of it (:meth:`_pool_index`)."""
        assert self.nearest is not None
        if not self._holds(f, e, view):  # nothing qualifies: no need to look around
            return None
        typed = self._objects(self.var_types.get(y))
        # Only the conjuncts linked to y by unbound variables decide whether a value of y
        # qualifies: the rest hold apart from it (f has a solution), and need no test.
        f = self._linked(f, e, y)
        # Compiled once for the call: each probe is then one test on one reused dictionary.
        bound = frozenset(f.fv & {*e, y})
        fn = self._compiled_for(f, bound)[1]
        is_test = f.fv <= bound
        probe_env = dict(e)
        needs, pool = self._needs(f, e, y)
        # Every value the pool holds satisfies f when f is its one conjunct, y alone free.
        # (The pool's lookup fixes one position: the atom may have no other besides y.)
        exact = pool is not None and len(f.args) == 1 and pool.atom is f.args[0] and \
            f.fv - e.keys() == {y} and pool.atom.args.count(y) == 1 and \
            len(pool.atom.args) == 1 + (pool.kpos is not None)

        def qualifies(o: str) -> bool:
            for idx in needs:  # one lookup each, and most probes fail here
                if not idx.get(o):
                    return False
            probe_env[y] = o
            if is_test:
                return bool(fn(probe_env, view))
            return next(iter(fn(probe_env, view)), None) is not None

        test = _always if exact else qualifies
        if pool is not None and pool.size <= PROBE:
            return self._scan_nearest(e, fname, x, y, self_value, pool.values, typed, test)
        best: float | None = None
        ties: list[Env] = []
        probes = 0
        own_done = self_value is None or x not in typed
        budget = PROBE
        # A dense pool is met soon enough looking outward over the board; a sparse one
        # is walked through its spatial index (1/24: where the two cost about the same).
        index = None if pool is None or 24 * pool.size > len(typed) else \
            self._pool_index(pool, fname)
        probe = qualifies
        if index is not None:  # the pool's own values, outward: no budget, nothing else
            probe, budget = test, -1
            self._tally("nearest-indexed", 1)
        for o, d in (self.nearest(fname, x) if index is None else index.nearest(x)):
            if not own_done and self_value is not None and self_value <= d:
                own_done = True
                if qualifies(x):
                    best, ties = _tie(best, ties, self_value, {**e, y: x})
            if best is not None and d > best:
                break
            if o not in typed:
                continue
            probes += 1
            if probe(o):
                best, ties = _tie(best, ties, d, {**e, y: o})
            elif best is None and probes == budget:
                if pool is not None and pool.size <= 4 * budget:
                    self._tally("nearest-probes", probes)
                    return self._scan_nearest(e, fname, x, y, self_value, pool.values, typed,
                                              test)
                if pool is None:
                    few = self._few_values(f, e, y, 4 * budget, view)
                    if few is not None:
                        self._tally("nearest-probes", probes)
                        return self._nearest_of(e, fname, x, y, self_value, few)
                budget *= 4  # many qualify: keep looking outward
        else:
            if not own_done and self_value is not None and qualifies(x):
                best, ties = _tie(best, ties, self_value, {**e, y: x})
        self._tally("nearest-probes", probes)
        if best is None:
            return None
        if len(ties) > 1:
            ties.sort(key=lambda t: t[y])
        return best, ties

    def _linked(self, f: ast.And, e: Env, y: str) -> ast.And:
        """The conjuncts of ``f`` joined to ``y`` through variables ``e`` leaves unbound."""
        key = (id(f), frozenset(f.fv & e.keys()), y, "linked")
        got = self._shapes.get(key)
        if got is None:
            got = self._shapes[key] = (f, self._linked_part(f, e, y))
        return cast(ast.And, got[1])

    def _linked_part(self, f: ast.And, e: Env, y: str) -> ast.And:
        linked = {y}
        rest = list(f.args)
        part: list[ast.Formula] = []
        grew = True
        while grew:
            grew = False
            for c in list(rest):
                if any(v in linked for v in c.fv if v not in e):
                    part.append(c)
                    rest.remove(c)
                    linked |= c.fv - e.keys()
                    grew = True
        if not rest:
            return f
        return self._conj(tuple(c for c in f.args if c in part))

    def _needs(self, f: ast.And, e: Env, y: str) -> tuple[list[dict[str, Any]], _Pool | None]:
        """For each state atom and pending goal of ``f`` that mentions ``y``: the index, by
        ``y``'s value, of the facts there (``y`` qualifies only where each has some); and of
        those sources, the smallest as (its size, the values of ``y`` it holds), sized in
        constant time (a position bound by ``e`` narrows it: the goals of one letter)."""
        key = (id(f), frozenset(f.fv & e.keys()), y, "needs")
        got = self._shapes.get(key)
        if got is None:
            got = self._shapes[key] = (f, self._need_shapes(f, e, y))
        needs: list[dict[str, Any]] = []
        pool: _Pool | None = None
        for c, src, pos, idx, keyed in got[1]:
            needs.append(idx)
            here = _Pool(len(idx), idx, c, src, None, None, pos)
            for k, t in keyed:
                value = e[t] if ast.is_var(t) else t
                facts = cast(dict[Args, None], src.lookup(c.pred, k, value))
                if len(facts) < here.size:
                    here = _Pool(len(facts), facts, c, src, k, value, pos)
            if pool is None or here.size < pool.size:
                pool = here
        return needs, pool

    def _need_shapes(self, f: ast.And, e: Env, y: str) -> list[tuple[Any, ...]]:
        """What :meth:`_needs` reads, for ``f`` with ``e``'s variables bound: per conjunct,
        its source, ``y``'s position, the index by it, and the other bound positions."""
        out: list[tuple[Any, ...]] = []
        for c in f.args:
            if isinstance(c, ast.Atom) and not c.static:
                src = self._source_of(c, f.args)
            elif isinstance(c, ast.GoalRef) and c.kind is ast.GoalKind.PENDING:
                src = self.ev.pending[c.positive]
            else:
                continue
            if y not in c.args:
                continue
            pos = c.args.index(y)
            keyed = [(k, t) for k, t in enumerate(c.args)
                     if k != pos and (not ast.is_var(t) or t in e)]
            out.append((c, src, pos, src.values_at(c.pred, pos), keyed))
        return out

    def _pool_index(self, pool: _Pool, fname: str) -> Any:
        """The function table's spatial index of ``pool``'s values, kept up to date from
        the second time that pool is asked for (None: the table has none)."""
        key = (id(pool.src), pool.atom.pred, pool.kpos, pool.kval, pool.pos, fname)
        got = self._spatial.get(key)
        if got is None:
            make = getattr(self.functions, "spatial_index", None)
            if make is None:
                return None
            if key not in self._asked:  # a first ask: probing may well do
                self._asked.add(key)
                return None
            got = self._spatial[key] = make(fname)
            if got is None:
                return None
            pool.src.watch(pool.atom.pred, pool.kpos, pool.kval, pool.pos, got)
            self._tally("spatial-indexes", 1)
        return got

    def _scan_nearest(self, e: Env, fname: str, x: str, y: str, self_value: float | None,
                      values: Iterable[str], typed: frozenset[str],
                      qualifies: Callable[[str], bool]) -> tuple[float, list[Env]] | None:
        self._tally("nearest-scans", 1)
        scanned = dict.fromkeys(values)
        self._tally("nearest-scanned", len(scanned))
        kept = [o for o in scanned if o in typed and qualifies(o)]
        return self._nearest_of(e, fname, x, y, self_value, kept)

    def _tally(self, what: str, n: int) -> None:
        self.counts[what] = self.counts.get(what, 0) + n

    def _source_of(self, atom: ast.Atom, conjuncts: tuple[ast.Formula, ...]) -> LiftedState:
        """The state, or its facts that are not goals where ``conjuncts`` also ask that."""
        if self.state.off_goal is not None and _not_goal_twin(atom, list(conjuncts)):
            return self.state.off_goal
        return self.state

    def _nearest_of(self, e: Env, fname: str, x: str, y: str, self_value: float | None,
                    values: list[str]) -> tuple[float, list[Env]] | None:
        """The least ``_nearest_form`` value over ``values`` of ``y``, read off the function
        directly (the expression's own evaluation, without an environment per value)."""
        functions = self.functions
        batch = getattr(functions, "distances", None)
        vals: list[float | None]
        if batch is not None:  # the table's own loop (optional protocol)
            vals = batch(fname, x, values)
        else:
            vals = [None if (v := functions.get((fname, (x, o)))) is None else float(v)
                    for o in values]
        if self_value is not None and x in values:
            vals[values.index(x)] = self_value
        got = _least(((v, {y: o}) for v, o in zip(vals, values, strict=True)), (y,))
        return None if got is None else (got[0], [{**e, **b} for b in got[1]])

    def _few_values(self, f: ast.And, e: Env, y: str, limit: int, view: View
                    ) -> list[str] | None:
        """The values of ``y`` over the solutions of ``f``; None if more than ``limit``."""
        # Only the conjuncts about y and its neighbours generate (a block and its letter, not
        # every pending goal of that letter as well); the rest is checked once per value.
        near = {y} | {v for c in f.args if y in c.fv for v in c.fv}
        core = tuple(c for c in f.args if c.fv - e.keys() <= near)
        seen: dict[str, None] = {}
        for n, s in enumerate(self._solutions(self._conj(core), e, view, [y])):
            seen[s[y]] = None
            if n > limit:  # solutions, not values: the other variables multiply them
                return None
        if len(core) == len(f.args):
            return list(seen)
        return [o for o in seen if self._holds(f, {**e, y: o}, view)]

    def _best_of(self, f: ast.And, e: Env, expr: ast.Expr, y: str, values: list[str],
                 view: View, checked: bool = False) -> tuple[float, list[Env]] | None:
        """The least ``expr`` over ``values`` of ``y`` (``checked``: all satisfy ``f``)."""
        envs = ({**e, y: o} for o in values)
        return _least(((self.ev.value(expr, e2, view), e2) for e2 in envs
                       if checked or self._holds(f, e2, view)), (y,))

    def _scan_min(self, f: ast.And, e: Env, expr: ast.Expr, unbound: list[str], view: View
                  ) -> tuple[float, list[Env]] | None:
        self._count("scans")
        seen: set[tuple[str, ...]] = set()

        def envs() -> Iterator[Env]:
            for s in self._solutions(f, e, view, unbound):
                k = tuple(s[v] for v in unbound)
                if k not in seen:
                    seen.add(k)
                    yield {**e, **dict(zip(unbound, k, strict=True))}

        return _least(((self.ev.value(expr, e2, view), e2) for e2 in envs()), unbound)

    # ------------------------------------------------------------ formulas

    def _conj(self, conds: tuple[ast.Formula, ...]) -> ast.And:
        """One And object per tuple of conjuncts, so compiled forms are found by identity."""
        key = tuple(map(id, conds))
        got = self._conj_cache.get(key)
        if got is None:
            fv: frozenset[str] = frozenset()
            for c in conds:
                fv |= c.fv
            got = self._conj_cache[key] = (ast.And(conds, fv), conds)
        return got[0]

    def _compiled_for(self, f: ast.Formula, bound: frozenset[str]) -> tuple[Any, Any]:
        key = (id(f), bound)
        got = self._compiled.get(key)
        if got is None:
            got = self._compiled[key] = (f, self.ev.test(f, bound) if f.fv <= bound
                                         else self.ev.gen(f, bound))
        return got

    def _holds(self, f: ast.Formula, env: Env, view: View) -> bool:
        bound = frozenset(f.fv & env.keys())
        fn = self._compiled_for(f, bound)[1]
        if f.fv <= bound:
            return bool(fn(env, view))
        return next(iter(fn(env, view)), None) is not None

    def _solutions(self, f: ast.Formula, env: Env, view: View, need: Iterable[str]
                   ) -> Iterator[Env]:
        """Solutions of ``f`` extending ``env``, with ``need`` bound too (over their types'
        objects where ``f`` does not bind them: correct, slow)."""
        fv = f.fv
        bound = frozenset(fv & env.keys())
        if fv <= bound:
            sols: Iterable[Env] = (env,) if self._compiled_for(f, bound)[1](env, view) else ()
        else:
            sols = self._compiled_for(f, bound)[1](env, view)
        # A solution binds every variable of f: only the others can be missing.
        missing = [v for v in need if v not in fv and v not in env]
        if not missing:
            yield from sols
            return
        for s in sols:
            self._count("enumerated")
            yield from self._complete(s, missing)

    def _complete(self, env: Env, missing: list[str]) -> Iterator[Env]:
        if not missing:
            yield env
            return
        v, rest = missing[0], missing[1:]
        deadline = self.deadline
        for o in self.task.objects_of(self.var_types.get(v)):
            if deadline is not None and time.monotonic() > deadline:
                raise OutOfTime
            yield from self._complete({**env, v: o}, rest)

    def _objects(self, type_name: str | None) -> frozenset[str]:
        got = self._typed.get(type_name)
        if got is None:
            got = self._typed[type_name] = frozenset(self.task.objects_of(type_name))
        return got


def plan_lifted(task: Task, rules: RuleSet | None, time_limit: float | None = None,
                commit: bool = False) -> LiftedResult:
    """Plan ``task`` without grounding (see the module's docstring); the plan is replayed."""
    with gc_paused():  # many small acyclic objects: the collector's passes would double it
        lp = LiftedPlanner(task, rules)
        try:
            return lp.solve(time_limit, commit=commit)
        finally:
            lp.close()


# ---------------------------------------------------------------- helpers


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


def _conjuncts(f: ast.Formula) -> list[ast.Formula]:
    if isinstance(f, ast.And):
        return [c for a in f.args for c in _conjuncts(a)]
    if isinstance(f, ast.Truth) and f.value:
        return []
    return [f]


def _negate(f: ast.Formula) -> ast.Formula:
    return f.arg if isinstance(f, ast.Not) else ast.Not(f, f.fv)


def _nearest_form(e: ast.Expr) -> tuple[str, str, str, float | None] | None:
    """``(f ?a ?b)``, or ``(if (= ?a ?b) K (f ?a ?b))``: (f, ?a, ?b, K or None)."""
    if isinstance(e, ast.Func) and len(e.args) == 2:
        return e.name, e.args[0], e.args[1], None
    if (isinstance(e, ast.IfExpr) and isinstance(e.cond, ast.Same)
            and isinstance(e.then, ast.Number) and isinstance(e.other, ast.Func)
            and len(e.other.args) == 2
            and {e.cond.left, e.cond.right} == set(e.other.args)):
        return e.other.name, e.other.args[0], e.other.args[1], e.then.value
    return None


def _rename(node: Any, mapping: Mapping[str, str]) -> Any:
    """``node`` (a formula or expression) with variables renamed by ``mapping``."""
    if isinstance(node, str):
        return mapping.get(node, node) if node.startswith("?") else node
    if isinstance(node, tuple):
        return tuple(_rename(x, mapping) for x in node)
    if isinstance(node, frozenset):
        return frozenset(_rename(x, mapping) for x in node)
    if hasattr(node, "__dataclass_fields__"):
        changes = {name: _rename(getattr(node, name), mapping)
                   for name in node.__dataclass_fields__}
        return replace(node, **changes)
    return node


def _always(o: str) -> bool:
    return True


def _tie(best: float | None, ties: list[Env], v: float, env: Env
         ) -> tuple[float, list[Env]]:
    """``best`` and ``ties`` updated with one more value ``v`` reached by ``env``."""
    if best is None or v < best:
        return v, [env]
    if v == best:
        ties.append(env)
    return best, ties


def _least(scored: Iterable[tuple[float | None, Env]], by: Sequence[str] = ()
           ) -> tuple[float, list[Env]] | None:
    """The least defined value and every binding that reaches it, in the order of their
    values of ``by`` (names: the same whichever way the bindings were found); None if no
    value is defined."""
    best: float | None = None
    ties: list[Env] = []
    for v, e2 in scored:
        if v is None:
            continue
        if best is None or v < best:
            best, ties = v, [e2]
        elif v == best:
            ties.append(e2)
    if best is None:
        return None
    if by and len(ties) > 1:
        ties.sort(key=lambda t: tuple(t[v] for v in by))
    return best, ties
