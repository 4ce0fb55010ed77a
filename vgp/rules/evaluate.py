"""Evaluating checked formulas and expressions on one ground task's states.

Free variables are bound by joining facts, not by enumerating objects: in a conjunction the
atoms with the most bound arguments go first and each is answered from an index of the state's
(or the statics', or the goals') facts on a bound argument, so ``(on ?l ?b)`` with ``?l`` bound
touches the blocks of that letter, not every cell of a 200x200 board. Only a variable that no
atom can bind (one used only under ``not`` or in a comparison) is enumerated over the objects of
its type.

Which variables are bound where is known before any state is seen (a rule's candidate and goal
patterns bind theirs, its ``:if`` the rest), so each formula is compiled once, for the set of
variables bound when it runs, with its join order fixed: into generated Python source where
:mod:`vgp.rules.joins` has an inline form, else into closures. Indexes of a state
are built on first use and kept for the few most recent states: one decision asks many
questions of the same state.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from functools import cache
from typing import Any, ClassVar, cast

from vgp.gps.ground import GroundTask, same_mapping
from vgp.rules import ast
from vgp.rules.ast import GoalKind
from vgp.rules.joins import compile_join, compile_test, compile_val

Env = dict[str, str]
Args = tuple[str, ...]
GoalAtom = tuple[tuple[str, ...], bool]  # (atom, positive)
Test = Callable[[Env, "View"], bool]
Gen = Callable[[Env, "View"], Iterable[Env]]
Val = Callable[[Env, "View"], "float | None"]
Bound = frozenset[str]

SOURCE_JOINS = True  # joins, tests, values as generated source (off: closures only; tests compare)


class _Facts:
    """Argument tuples of facts, per predicate and per (predicate, position, value)."""

    def __init__(self) -> None:
        self.by_pred: dict[str, list[Args]] = {}
        self._by_pos: dict[tuple[str, int], dict[str, list[Args]]] = {}

    def add(self, atom: tuple[str, ...]) -> None:
        self.by_pred.setdefault(atom[0], []).append(atom[1:])

    def lookup(self, pred: str, pos: int, value: str) -> list[Args]:
        index = self._by_pos.get((pred, pos))
        if index is None:
            index = self._by_pos[(pred, pos)] = {}
            for args in self.by_pred.get(pred, ()):
                index.setdefault(args[pos], []).append(args)
        return index.get(value, [])


@dataclass
class View:
    """One decision's world: the state, the goal decided for and the descent stack."""

    state: frozenset[int]
    current: GoalAtom | None = None
    stack: tuple[GoalAtom, ...] = ()
    facts: _Facts | None = None


def match(pattern: tuple[ast.Term, ...], args: Args, env: Env) -> Env | None:
    """``env`` extended so that ``pattern`` equals ``args``, or None."""
    out = env
    for t, v in zip(pattern, args, strict=True):
        if t[0] == "?":
            cur = out.get(t)
            if cur is None:
                if out is env:
                    out = dict(env)
                out[t] = v
            elif cur != v:
                return None
        elif t != v:
            return None
    return out


_COMPARE: dict[str, Callable[[float, float], bool]] = {
    "<": lambda a, b: a < b, "<=": lambda a, b: a <= b, ">": lambda a, b: a > b,
    ">=": lambda a, b: a >= b, "=": lambda a, b: a == b, "!=": lambda a, b: a != b,
}


def _getter(t: ast.Term) -> Callable[[Env], str]:
    if t[0] == "?":
        return lambda env: env[t]
    return lambda env: t


def _atom_builder(pred: str, args: tuple[ast.Term, ...]) -> Callable[[Env], tuple[str, ...]]:
    if all(t[0] == "?" for t in args):
        if len(args) == 1:
            (a,) = args
            return lambda env: (pred, env[a])
        if len(args) == 2:
            a, b = args
            return lambda env: (pred, env[a], env[b])
    getters = [_getter(t) for t in args]
    return lambda env: (pred, *(g(env) for g in getters))


@dataclass
class Evaluator:
    """Answers formulas for one ground task; built once per task and rule set."""

    gt: GroundTask
    var_types: Mapping[str, str | None]
    max_states: int = 8
    _statics: _Facts = field(default_factory=_Facts)
    _static_set: frozenset[tuple[str, ...]] = frozenset()
    _goal_set: frozenset[GoalAtom] = frozenset()
    _goal_facts: dict[bool, _Facts] = field(default_factory=dict)
    _states: dict[frozenset[int], _Facts] = field(default_factory=dict)
    _compiled: dict[tuple[str, object, Bound], object] = field(default_factory=dict)
    # Static function values looked up so far: a computed table (a board's distances) can
    # cost microseconds per lookup, and rules ask the same few again and again.
    _values: dict[tuple[str, tuple[str, ...]], float | None] = field(default_factory=dict)
    _split: list[tuple[str, Args]] | None = None  # each fact as (predicate, arguments)
    # Capabilities of a state other than a ground one (the lifted engine's): pending_facts
    # holds exactly the pending goals (no state test needed), and off_goal_facts(view) the
    # state's facts that are not goals. Generated joins use them; the closure form does not.
    exact_pending: ClassVar[bool] = False
    has_off_goal: ClassVar[bool] = False
    # A state that holds atoms, not fact ids (the lifted one): membership needs no lookup.
    facts_are_ids: ClassVar[bool] = False

    def __post_init__(self) -> None:
        task = self.gt.task
        statics = task.static_predicates()
        self._static_set = frozenset(a for a in task.init if a[0] in statics)
        for a in sorted(self._static_set):  # a join meets them in this order: not hashing's
            self._statics.add(a)
        goals = [(g, True) for g in task.goal] + [(g, False) for g in task.goal_neg]
        self._goal_set = frozenset(goals)
        self._goal_facts = {True: _Facts(), False: _Facts()}
        for atom, positive in goals:
            self._goal_facts[positive].add(atom)

    def rebind(self, gt: GroundTask) -> bool:
        """Serve ``gt`` with what is compiled when that is still right: the same facts (a
        rebased grounding), statics and goals; a replanner then skips recompiling."""
        old = self.gt
        if gt is old:
            return True
        if gt.facts is not old.facts or gt.task.goal != old.task.goal:
            return False
        if gt.task.goal_neg != old.task.goal_neg or not (
                gt.task.functions is old.task.functions
                or same_mapping(gt.task.functions, old.task.functions)):
            return False
        statics = gt.task.static_predicates()
        if frozenset(a for a in gt.task.init if a[0] in statics) != self._static_set:
            return False
        self.gt = gt
        return True

    def close(self) -> None:
        """Drop what is compiled: its closures refer back to this evaluator, a cycle that
        would otherwise wait for the cyclic collector."""
        self._compiled.clear()
        self._states.clear()

    # ------------------------------------------------------------ facts

    def state_facts(self, view: View) -> _Facts:
        facts = view.facts
        if facts is None:
            facts = self._states.get(view.state)
            if facts is None:
                if len(self._states) >= self.max_states:
                    self._states.pop(next(iter(self._states)))
                facts = self._states[view.state] = _Facts()
                split = self._split
                if split is None:  # the facts stay while this evaluator serves them
                    split = self._split = [(a[0], a[1:]) for a in self.gt.facts]
                by_pred = facts.by_pred
                for f in view.state:
                    pred, args = split[f]
                    got = by_pred.get(pred)
                    if got is None:
                        by_pred[pred] = [args]
                    else:
                        got.append(args)
            view.facts = facts
        return facts

    def true_in(self, atom: tuple[str, ...], view: View) -> bool:
        if atom in self._static_set:
            return True
        f = self.gt.fact_id.get(atom)
        return f is not None and f in view.state

    # ------------------------------------------------------------ convenience entry points

    def holds(self, f: ast.Formula, env: Env, view: View) -> bool:
        """Whether ``f`` holds for some values of its variables unbound in ``env``."""
        bound = frozenset(v for v in f.fv if v in env)
        if f.fv <= bound:
            return self.test(f, bound)(env, view)
        return next(iter(self.gen(f, bound)(env, view)), None) is not None

    def solutions(self, f: ast.Formula, env: Env, view: View) -> Iterator[Env]:
        """Extensions of ``env`` binding every free variable of ``f`` for which ``f`` holds."""
        return iter(self.gen(f, frozenset(v for v in f.fv if v in env))(env, view))

    def value(self, e: ast.Expr, env: Env, view: View) -> float | None:
        """The value of ``e`` (every free variable bound); None where undefined."""
        return self.val(e, frozenset(e.fv))(env, view)

    # ------------------------------------------------------------ compilation

    def binds_by_facts(self, f: ast.Formula, bound: Bound) -> bool:
        """Whether generating ``f``'s solutions binds every free variable from facts (atoms,
        goals), never by enumerating a type's objects."""
        if isinstance(f, ast.Atom | ast.GoalRef):
            return True
        if isinstance(f, ast.And):
            remaining = list(f.args)
            b = set(bound)
            while remaining:
                ready = [c for c in remaining if c.fv <= b]
                if ready:
                    remaining = [c for c in remaining if c not in ready]
                    continue
                gens = [(rank, c) for c in remaining if (rank := _gen_rank(c, b)) is not None]
                if not gens:
                    return False
                best = min(gens, key=lambda rc: rc[0])[1]
                if not self.binds_by_facts(best, frozenset(b)):
                    return False
                remaining.remove(best)
                b |= best.fv
            return True
        if isinstance(f, ast.Or):
            return all(self.binds_by_facts(a, bound) and f.fv - bound <= a.fv for a in f.args)
        if isinstance(f, ast.Exists):
            return self.binds_by_facts(f.body, bound)
        return f.fv <= bound

    def test(self, f: ast.Formula, bound: Bound) -> Test:
        """``f`` as a test, every free variable being bound (``f.fv <= bound``)."""
        key = ("t", f, bound)
        got = self._compiled.get(key)
        if got is None:
            got = self._compiled[key] = self._test(f, bound)
        return got  # type: ignore[return-value]

    def gen(self, f: ast.Formula, bound: Bound) -> Gen:
        """``f`` as a generator of the bindings of its free variables not in ``bound``."""
        key = ("g", f, bound)
        got = self._compiled.get(key)
        if got is None:
            got = self._compiled[key] = self._gen(f, bound)
        return got  # type: ignore[return-value]

    def val(self, e: ast.Expr, bound: Bound) -> Val:
        key = ("v", e, bound)
        got = self._compiled.get(key)
        if got is None:
            fn = self._val(e, bound)
            if e.fv <= bound and not isinstance(e, ast.Number | ast.Func):
                if e.fv and is_static(e):
                    fn = _memoized(fn, tuple(sorted(e.fv)))
                elif isinstance(e, ast.Aggregate | ast.IfExpr) and not _reads_the_descent(e):
                    fn = _memoized(fn, tuple(sorted(e.fv)), per_state=True,
                                   reads=_predicates_read(e))
            got = self._compiled[key] = fn
        return got  # type: ignore[return-value]

    def _namespace(self) -> dict[str, Any]:
        """What generated rule code reads (:mod:`vgp.rules.joins`)."""
        return {
            "statics": self._static_set, "statics_facts": self._statics,
            "fid": self.gt.fact_id, "goals": self._goal_set, "goal_facts": self._goal_facts,
            "true_in": self.true_in, "state_facts": self.state_facts,
            "pending_facts": self.pending_facts, "fval": self.function_value,
        }

    def _test(self, f: ast.Formula, bound: Bound) -> Test:
        if SOURCE_JOINS and not isinstance(f, ast.Exists | ast.Compare | ast.Truth):
            fast = compile_test(self, f, self._namespace(), _test_rank)
            if fast is not None:
                return fast
        if isinstance(f, ast.Atom):
            build = _atom_builder(f.pred, f.args)
            if f.static:
                statics = self._static_set
                return lambda env, view: build(env) in statics
            fact_id = self.gt.fact_id
            if self.facts_are_ids:
                return lambda env, view: build(env) in cast(Any, view.state)

            def atom_test(env: Env, view: View) -> bool:
                i = fact_id.get(build(env))
                return i is not None and i in view.state
            return atom_test
        if isinstance(f, ast.GoalRef):
            return self._goal_test(f)
        if isinstance(f, ast.Same):
            left, right = _getter(f.left), _getter(f.right)
            return lambda env, view: left(env) == right(env)
        if isinstance(f, ast.Truth):
            value = f.value
            return lambda env, view: value
        if isinstance(f, ast.Not):
            inner = self.test(f.arg, bound)
            return lambda env, view: not inner(env, view)
        if isinstance(f, ast.Compare):
            lv, rv, cmp = self.val(f.left, bound), self.val(f.right, bound), _COMPARE[f.op]

            def compare(env: Env, view: View) -> bool:
                a = lv(env, view)
                if a is None:
                    return False
                b = rv(env, view)
                return b is not None and cmp(a, b)
            return compare
        if isinstance(f, ast.And):
            parts = [self.test(a, bound) for a in sorted(f.args, key=_test_rank)]
            return lambda env, view: all(p(env, view) for p in parts)
        if isinstance(f, ast.Or):
            parts = [self.test(a, bound) for a in f.args]
            return lambda env, view: any(p(env, view) for p in parts)
        assert isinstance(f, ast.Exists)
        body = self.gen(f.body, bound)
        return lambda env, view: next(iter(body(env, view)), None) is not None

    def _goal_test(self, f: ast.GoalRef) -> Test:
        build = _atom_builder(f.pred, f.args)
        positive = f.positive
        if f.kind is GoalKind.CURRENT:
            return lambda env, view: view.current == (build(env), positive)
        if f.kind is GoalKind.STACK:
            return lambda env, view: (build(env), positive) in view.stack
        goals = self._goal_set
        if f.kind is GoalKind.GOAL:
            return lambda env, view: (build(env), positive) in goals
        true_in = self.true_in

        def pending(env: Env, view: View) -> bool:
            atom = build(env)
            return (atom, positive) in goals and true_in(atom, view) != positive
        return pending

    def _gen(self, f: ast.Formula, bound: Bound) -> Gen:
        if f.fv <= bound and not isinstance(f, ast.Exists):
            t = self.test(f, bound)
            return lambda env, view: (env,) if t(env, view) else ()
        if isinstance(f, ast.Atom | ast.GoalRef):
            fast = compile_join(self, ast.And((f,), f.fv), bound, self._namespace(),
                                _test_rank, _gen_rank) if SOURCE_JOINS else None
            return fast if fast is not None else self._atom_gen(f, bound)
        if isinstance(f, ast.And):
            return self._join(f, bound)
        if isinstance(f, ast.Or):
            parts = [(self.gen(a, bound), self._complete(f.fv - bound - a.fv, bound | a.fv))
                     for a in f.args]

            def disjunction(env: Env, view: View) -> Iterator[Env]:
                for g, complete in parts:
                    for s in g(env, view):
                        yield from complete(s, view)
            return disjunction
        if isinstance(f, ast.Exists):
            body = self.gen(f.body, bound)
            unbound = sorted(f.fv - bound)
            if not unbound:
                t = self.test(f, bound)
                return lambda env, view: (env,) if t(env, view) else ()

            def exists(env: Env, view: View) -> Iterator[Env]:
                seen: set[tuple[str, ...]] = set()
                for s in body(env, view):
                    key = tuple(s[v] for v in unbound)
                    if key not in seen:
                        seen.add(key)
                        out = dict(env)
                        out.update(zip(unbound, key, strict=True))
                        yield out
            return exists
        # A test with unbound variables (under not, in a comparison): enumerate them.
        complete = self._complete(f.fv - bound, bound)
        t = self.test(f, bound | f.fv)

        def enumerate_test(env: Env, view: View) -> Iterator[Env]:
            for s in complete(env, view):
                if t(s, view):
                    yield s
        return enumerate_test

    def _atom_gen(self, f: ast.Atom | ast.GoalRef, bound: Bound) -> Gen:
        args = f.args
        key_pos = next((i for i, t in enumerate(args) if t[0] != "?" or t in bound), None)
        key_get = _getter(args[key_pos]) if key_pos is not None else None
        pred = f.pred
        checks = [(i, t) for i, t in enumerate(args)
                  if i != key_pos and (t[0] != "?" or t in bound)]
        binds: list[tuple[int, str]] = []
        repeats: list[tuple[int, str]] = []
        for i, t in enumerate(args):
            if t[0] == "?" and t not in bound:
                (repeats if any(t == b for _, b in binds) else binds).append((i, t))

        def source(env: Env, view: View) -> Iterable[Args]:
            facts = self._source(f, view)
            if facts is None:
                return ()
            if key_get is None:
                return facts.by_pred.get(pred, ())
            assert key_pos is not None
            return facts.lookup(pred, key_pos, key_get(env))

        keep = self._goal_filter(f)

        def atoms(env: Env, view: View) -> Iterator[Env]:
            for a in source(env, view):
                if any(a[i] != (env[t] if t[0] == "?" else t) for i, t in checks):
                    continue
                out = dict(env)
                for i, t in binds:
                    out[t] = a[i]
                if any(out[t] != a[i] for i, t in repeats):
                    continue
                if keep is not None and not keep(a, view):
                    continue
                yield out
        return atoms

    def pending_facts(self, positive: bool, view: View) -> Any:
        """What a ``pending`` generator scans: here every goal of that sign (filtered by the
        state after); the lifted engine keeps an index of the pending ones instead."""
        return self._goal_facts[positive]

    def _source(self, f: ast.Atom | ast.GoalRef, view: View) -> _Facts | None:
        if isinstance(f, ast.Atom):
            return self._statics if f.static else self.state_facts(view)
        if f.kind is GoalKind.PENDING:
            return self.pending_facts(f.positive, view)  # type: ignore[no-any-return]
        if f.kind is GoalKind.GOAL:
            return self._goal_facts[f.positive]
        facts = _Facts()
        entries = [view.current] if f.kind is GoalKind.CURRENT else list(view.stack)
        for e in entries:
            if e is not None and e[1] == f.positive:
                facts.add(e[0])
        return facts

    def _goal_filter(self, f: ast.Atom | ast.GoalRef) -> Callable[[Args, View], bool] | None:
        if not isinstance(f, ast.GoalRef) or f.kind is not GoalKind.PENDING:
            return None
        pred, positive, true_in = f.pred, f.positive, self.true_in
        return lambda a, view: true_in((pred, *a), view) != positive

    def _join(self, f: ast.And, bound: Bound) -> Gen:
        """A conjunction in a fixed join order: ready tests first, then the best generator;
        as generated source when its conjuncts allow (:mod:`vgp.rules.joins`)."""
        fast = compile_join(self, f, bound, self._namespace(), _test_rank, _gen_rank) \
            if SOURCE_JOINS else None
        if fast is not None:
            return fast
        remaining = list(f.args)
        b = set(bound)
        steps: list[Gen] = []
        while remaining:
            ready = sorted((c for c in remaining if c.fv <= b), key=_test_rank)
            if ready:
                for c in ready:
                    steps.append(self.gen(c, frozenset(b)))
                    remaining.remove(c)
                continue
            gens = [(rank, c) for c in remaining
                    if (rank := _gen_rank(c, b)) is not None]
            if gens:
                best = min(gens, key=lambda rc: rc[0])[1]
                steps.append(self.gen(best, frozenset(b)))
                remaining.remove(best)
                b |= best.fv
                continue
            var = sorted(remaining[0].fv - b)[0]
            steps.append(self._complete(frozenset((var,)), frozenset(b)))
            b.add(var)
        return _chain(steps)

    def _complete(self, variables: frozenset[str], bound: Bound) -> Gen:
        """Every extension of the environment to ``variables`` over their types' objects."""
        missing = sorted(variables - bound)
        if not missing:
            return lambda env, view: (env,)
        objects = [self.gt.task.objects_of(self.var_types.get(v)) for v in missing]

        def complete(env: Env, view: View) -> Iterator[Env]:
            def rec(i: int, e: Env) -> Iterator[Env]:
                if i == len(missing):
                    yield e
                    return
                for o in objects[i]:
                    e2 = dict(e)
                    e2[missing[i]] = o
                    yield from rec(i + 1, e2)
            return rec(0, env)
        return complete

    # ------------------------------------------------------------ expressions

    def function_value(self, key: tuple[str, tuple[str, ...]]) -> float | None:
        """A static function's value (None where the problem gives none), looked up once."""
        try:
            return self._values[key]
        except KeyError:
            pass
        v = self.gt.task.functions.get(key)
        out = self._values[key] = None if v is None else float(v)
        return out

    def _val(self, e: ast.Expr, bound: Bound) -> Val:
        """``e`` as a function; ``None`` where undefined (a function without a value, division
        by zero, the minimum of nothing)."""
        if SOURCE_JOINS and isinstance(e, ast.IfExpr | ast.Func) and e.fv <= bound:
            fast = compile_val(self, e, self._namespace(), _test_rank)
            if fast is not None:
                return fast
        if isinstance(e, ast.Number):
            x = e.value
            return lambda env, view: x
        if isinstance(e, ast.Func):
            functions = self.gt.task.functions
            memo = self._values
            getters = [_getter(t) for t in e.args]
            name = e.name

            def func(env: Env, view: View) -> float | None:
                key = (name, tuple([g(env) for g in getters]))
                try:
                    return memo[key]
                except KeyError:
                    pass
                v = functions.get(key)
                out = memo[key] = None if v is None else float(v)
                return out
            return func
        if isinstance(e, ast.Arith):
            return self._arith(e, bound)
        if isinstance(e, ast.IfExpr):
            cond = self.test(e.cond, bound) if e.cond.fv <= bound else None
            cond_gen = self.gen(e.cond, bound)
            then, other = self.val(e.then, bound), self.val(e.other, bound)

            def if_expr(env: Env, view: View) -> float | None:
                yes = (cond(env, view) if cond is not None
                       else next(iter(cond_gen(env, view)), None) is not None)
                return then(env, view) if yes else other(env, view)
            return if_expr
        return self._aggregate(e, bound)

    def _arith(self, e: ast.Arith, bound: Bound) -> Val:
        parts = [self.val(a, bound) for a in e.args]
        op = e.op

        def arith(env: Env, view: View) -> float | None:
            vals: list[float] = []
            for p in parts:
                x = p(env, view)
                if x is None:
                    return None
                vals.append(x)
            if op == "+":
                return sum(vals)
            if op == "*":
                out = 1.0
                for x in vals:
                    out *= x
                return out
            if op == "-":
                return -vals[0] if len(vals) == 1 else vals[0] - vals[1]
            if op == "/":
                return None if vals[1] == 0 else vals[0] / vals[1]
            return abs(vals[0])
        return arith

    def _aggregate(self, e: ast.Aggregate, bound: Bound) -> Val:
        cond = self.gen(e.cond, bound)
        unbound = frozenset(e.variables) - e.cond.fv - bound
        if unbound:  # (count (?s - stack) F) with F not about ?s: every stack counts if F
            cond = _chain([cond, self._complete(unbound, bound | e.cond.fv)])
        expr = self.val(e.expr, bound | e.cond.fv | frozenset(e.variables)) if e.expr else None
        variables, kind = e.variables, e.kind

        def aggregate(env: Env, view: View) -> float | None:
            seen: set[tuple[str, ...]] = set()
            values: list[float] = []
            for s in cond(env, view):
                key = tuple(s[v] for v in variables)
                if key in seen:
                    continue
                seen.add(key)
                if expr is not None:
                    x = expr(s, view)
                    if x is not None:
                        values.append(x)
            if kind == "count":
                return float(len(seen))
            if kind == "sum":
                return float(sum(values))
            if not values:
                return None
            return min(values) if kind == "minimum" else max(values)
        return aggregate


def _parts(node: ast.Formula | ast.Expr) -> tuple[ast.Formula | ast.Expr, ...]:
    if isinstance(node, ast.Compare):
        return node.left, node.right
    if isinstance(node, ast.Not):
        return (node.arg,)
    if isinstance(node, ast.And | ast.Or | ast.Arith):
        return node.args
    if isinstance(node, ast.Exists):
        return (node.body,)
    if isinstance(node, ast.IfExpr):
        return node.cond, node.then, node.other
    if isinstance(node, ast.Aggregate):
        return (node.cond,) if node.expr is None else (node.cond, node.expr)
    return ()


def _mentions(node: ast.Formula | ast.Expr,
              hit: Callable[[ast.Formula | ast.Expr], bool]) -> bool:
    return hit(node) or any(_mentions(p, hit) for p in _parts(node))


@cache
def is_static(node: ast.Formula | ast.Expr) -> bool:
    """Whether ``node`` reads only static facts and functions: its value depends on its free
    variables alone (a container's priority, not a stack's height)."""
    return not _mentions(node, lambda n: isinstance(n, ast.GoalRef) or (
        isinstance(n, ast.Atom) and not n.static))


def _reads_the_descent(node: ast.Formula | ast.Expr) -> bool:
    """Whether ``node`` reads the current goal or the goal stack (not only the state)."""
    return _mentions(node, lambda n: isinstance(n, ast.GoalRef) and n.kind in (
        ast.GoalKind.CURRENT, ast.GoalKind.STACK))


def _predicates_read(node: ast.Formula | ast.Expr) -> tuple[str, ...]:
    """The state predicates ``node``'s value depends on: its non-static atoms' and its
    pending goals' (a goal is pending while its fact is absent: that fact's predicate)."""
    preds: set[str] = set()

    def visit(n: ast.Formula | ast.Expr) -> bool:
        if (isinstance(n, ast.Atom) and not n.static) or (
                isinstance(n, ast.GoalRef) and n.kind is ast.GoalKind.PENDING):
            preds.add(n.pred)
        return False

    _mentions(node, visit)
    return tuple(sorted(preds))


def _memoized(fn: Val, variables: tuple[str, ...], per_state: bool = False,
              reads: tuple[str, ...] | None = None) -> Val:
    """``fn`` answered once per value of ``variables`` (a static expression's all), or with
    ``per_state``, once per value while the state stays the same: the lifted engine's state
    counts its changes (``version``, and per predicate ``pred_version``); other views are
    then not memoized. With ``reads`` (the predicates the value depends on), the memo lasts
    while those stay unchanged: a container's priority outlives the moves around it, where
    the whole state's version changes at every step. A decision asks for a stack's earliest
    retrieval once per candidate and per level."""
    memo: dict[tuple[str, ...], float | None] = {}
    seen: list[Any] = [None, None]  # (the state, its stamp) the memo is for

    def memo_val(env: Env, view: View) -> float | None:
        if per_state:
            facts = view.facts
            pv = getattr(facts, "pred_version", None)
            stamp: Any
            if pv is None:
                return fn(env, view)
            if reads is None:
                stamp = getattr(facts, "version", None)
            else:
                get = pv.get
                stamp = tuple([get(p, 0) for p in reads])
            if seen[1] != stamp or seen[0] is not facts:
                memo.clear()
                seen[0], seen[1] = facts, stamp
        key = tuple([env[v] for v in variables])
        try:
            return memo[key]
        except KeyError:
            out = memo[key] = fn(env, view)
            return out
    return memo_val


def _chain(steps: list[Gen]) -> Gen:
    if not steps:
        return lambda env, view: (env,)
    if len(steps) == 1:
        return steps[0]
    first, rest = steps[0], _chain(steps[1:])

    def chained(env: Env, view: View) -> Iterator[Env]:
        for e in first(env, view):
            yield from rest(e, view)
    return chained


def _test_rank(f: ast.Formula) -> int:
    if isinstance(f, ast.Atom | ast.GoalRef | ast.Same | ast.Truth):
        return 0
    if isinstance(f, ast.Not) and isinstance(f.arg, ast.Atom | ast.GoalRef | ast.Same):
        return 1
    return 3 if isinstance(f, ast.Exists) else 2


def _gen_rank(f: ast.Formula, bound: set[str]) -> tuple[int, ...] | None:
    """How good a generator ``f`` is with ``bound`` variables (smaller is better)."""
    if isinstance(f, ast.GoalRef):
        nbound = sum(1 for t in f.args if t[0] != "?" or t in bound)
        small = f.kind in (GoalKind.CURRENT, GoalKind.STACK)
        return (0 if small else 1 if nbound else 3, -nbound, len(f.fv - bound))
    if isinstance(f, ast.Atom):
        nbound = sum(1 for t in f.args if t[0] != "?" or t in bound)
        return (1 if nbound else 2 if f.static else 3, -nbound, len(f.fv - bound))
    if isinstance(f, ast.Exists | ast.Or | ast.And):
        return (4, 0, len(f.fv - bound))
    return None
