"""Rule formulas compiled to Python source: a join becomes one generator of nested loops, a
test or a value one expression.

The closure form of a join (:meth:`vgp.rules.evaluate.Evaluator._join`) chains one generator
per conjunct and copies the bindings into a new dictionary at every level; on an 8x8 board a
rule-guided plan spent a third of its time there. Here the same join order becomes one
function whose variables are locals, whose tests are inline expressions, and which builds a
dictionary only for each solution it yields. Conjunctions that bind a variable by anything but
an atom (an ``or``, an ``exists``, enumeration over a type) stay in closure form, as do parts
of tests and values with no inline form (comparisons, quantifiers, arithmetic, aggregates):
those are called as closures from the generated code.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from vgp.rules import ast
from vgp.rules.ast import GoalKind
from vgp.rules.cache import compiled

if TYPE_CHECKING:
    from vgp.rules.evaluate import Evaluator, Gen, Test, Val

Ranker = Callable[[ast.Formula, set[str]], "tuple[int, ...] | None"]


class _Emitter:
    def __init__(self, ev: Evaluator, bound: frozenset[str],
                 rank: Callable[[ast.Formula], int] = lambda f: 0) -> None:
        self.ev = ev
        self.rank = rank  # the closure form's order of a conjunction's tests
        self.lines: list[str] = []
        self.depth = 1
        self.names: dict[str, str] = {}  # variable -> local name
        self.consts: dict[str, Any] = {}
        self.entry = sorted(bound)
        self.new: list[str] = []  # variables bound here, in binding order
        self.uses_state = False
        self.uses_off_goal = False

    def emit(self, line: str) -> None:
        self.lines.append("    " * self.depth + line)

    def const(self, value: Any) -> str:
        name = f"c{len(self.consts)}"
        self.consts[name] = value
        return name

    def var(self, v: str) -> str:
        got = self.names.get(v)
        if got is None:  # bound on entry: read once from the environment
            got = self.names[v] = f"v{len(self.names)}"
            self.lines.insert(1, f"    {got} = env[{v!r}]")
        return got

    def term(self, t: ast.Term) -> str:
        return self.var(t) if ast.is_var(t) else repr(t)

    def atom(self, pred: str, args: tuple[ast.Term, ...]) -> str:
        return "(" + ", ".join([repr(pred), *(self.term(t) for t in args)]) + ",)"

    def fail(self) -> str:
        return "continue" if self.depth > 1 else "return"

    def require(self, cond: str) -> None:
        self.emit(f"if not ({cond}): {self.fail()}")

    # ---- tests (every variable bound)

    def test(self, f: ast.Formula) -> str | None:
        if isinstance(f, ast.Truth):
            return "True" if f.value else "False"
        if isinstance(f, ast.Same):
            return f"{self.term(f.left)} == {self.term(f.right)}"
        if isinstance(f, ast.Atom):
            a = self.atom(f.pred, f.args)
            if f.static:
                return f"{a} in statics"
            self.uses_state = True
            if self.ev.facts_are_ids:  # the lifted state: an atom is its own id
                return f"{a} in state"
            return f"fid.get({a}) in state"
        if isinstance(f, ast.GoalRef):
            a = self.atom(f.pred, f.args)
            g = f"({a}, {f.positive})"
            if f.kind is GoalKind.CURRENT:
                return f"view.current == {g}"
            if f.kind is GoalKind.STACK:
                return f"{g} in view.stack"
            if f.kind is GoalKind.GOAL:
                return f"{g} in goals"
            if self.ev.exact_pending:
                return f"{a} in pending_sets[{f.positive}]"
            return f"({g} in goals and true_in({a}, view) != {f.positive})"
        if isinstance(f, ast.Not):
            inner = self.test(f.arg)
            return None if inner is None else f"not ({inner})"
        if isinstance(f, ast.And | ast.Or):
            args = sorted(f.args, key=self.rank) if isinstance(f, ast.And) else f.args
            parts = [self.test(a) or self.closure_test(a) for a in args]
            if not parts:  # the empty conjunction holds, the empty disjunction does not
                return "True" if isinstance(f, ast.And) else "False"
            return "(" + (" and " if isinstance(f, ast.And) else " or ").join(parts) + ")"
        return None

    def closure_test(self, f: ast.Formula) -> str:
        """A test with no inline form, called on the bindings so far."""
        t = self.const(self.ev.test(f, frozenset(f.fv)))
        env = self.env_expr([v for v in sorted(f.fv) if v in self.new])
        return f"{t}({env}, view)"

    def env_expr(self, extra: list[str]) -> str:
        if not extra:
            return "env"
        items = ", ".join(f"{v!r}: {self.names[v]}" for v in extra)
        return f"{{**env, {items}}}"

    # ---- generators

    def loop(self, f: ast.Atom | ast.GoalRef, bound: set[str], off_goal: bool = False) -> None:
        """A loop binding ``f``'s unbound variables (``off_goal``: over the state's facts
        that are not goals, for ``f`` and ``(not (goal f))`` at once)."""
        args = f.args
        key = next((i for i, t in enumerate(args) if not ast.is_var(t) or t in bound), None)
        pred = repr(f.pred)
        if isinstance(f, ast.Atom):
            src = "statics_facts" if f.static else "og" if off_goal else "sf"
            if not f.static:
                self.uses_state = True
                self.uses_off_goal |= off_goal
            if key is None:
                it = f"{src}.by_pred.get({pred}, ())"
            else:
                it = f"{src}.lookup({pred}, {key}, {self.term(args[key])})"
        elif f.kind in (GoalKind.GOAL, GoalKind.PENDING):
            src = (f"goal_facts[{f.positive}]" if f.kind is GoalKind.GOAL
                   else f"pending_facts({f.positive}, view)")
            it = (f"{src}.by_pred.get({pred}, ())" if key is None
                  else f"{src}.lookup({pred}, {key}, {self.term(args[key])})")
        else:
            entries = "(view.current,)" if f.kind is GoalKind.CURRENT else "view.stack"
            it = (f"[e[0][1:] for e in {entries} if e is not None and e[1] == {f.positive} "
                  f"and e[0][0] == {pred}]")
            key = None
        t = f"t{self.depth}"
        self.emit(f"for {t} in {it}:")
        self.depth += 1
        fresh: dict[str, int] = {}
        for i, a in enumerate(args):
            if i == key:
                continue
            if not ast.is_var(a) or a in bound:
                self.require(f"{t}[{i}] == {self.term(a)}")
            elif a in fresh:
                self.require(f"{t}[{i}] == {self.names[a]}")
            else:
                fresh[a] = i
                name = self.names[a] = f"v{len(self.names)}"
                self.emit(f"{name} = {t}[{i}]")
                self.new.append(a)
        if isinstance(f, ast.GoalRef) and f.kind is GoalKind.PENDING and \
                not self.ev.exact_pending:
            self.require(f"true_in(({pred}, *{t}), view) != {f.positive}")


def compile_test(ev: Evaluator, f: ast.Formula, namespace: dict[str, Any],
                 test_rank: Callable[[ast.Formula], int]) -> Test | None:
    """``f`` (every variable bound) as one generated expression; None when no part of it
    has an inline form (an ``exists``, a comparison: the closure is as good)."""
    return _expression(ev, f.fv, namespace, test_rank, "test",  # type: ignore[no-any-return]
                       lambda em: em.test(f))


def compile_val(ev: Evaluator, e: ast.Expr, namespace: dict[str, Any],
                test_rank: Callable[[ast.Formula], int]) -> Val | None:
    """``e`` (every variable bound) as one generated expression when it is made of numbers,
    function values and ``if``s on inline tests (a board distance: ``(if (= ?x ?y) 0
    (dist ?x ?y))``); None otherwise (arithmetic and aggregates keep their closures)."""
    return _expression(ev, e.fv, namespace, test_rank, "val",  # type: ignore[no-any-return]
                       lambda em: _value(em, e))


def _expression(ev: Evaluator, fv: frozenset[str], namespace: dict[str, Any],
                test_rank: Callable[[ast.Formula], int], name: str,
                build: Callable[[_Emitter], str | None]) -> Any:
    """A function ``name(env, view)`` returning the expression ``build`` writes, or None."""
    em = _Emitter(ev, fv, test_rank)
    em.lines.append(f"def {name}(env, view):")
    expr = build(em)
    if expr is None:
        return None
    if em.uses_state:
        em.lines.insert(1, "    state = view.state")
    em.emit(f"return {expr}")
    return _define(em, namespace, name)


def _value(em: _Emitter, e: ast.Expr) -> str | None:
    if isinstance(e, ast.Number):
        # A constant, not its repr: inf and nan have none that reads back.
        return repr(e.value) if math.isfinite(e.value) else em.const(e.value)
    if isinstance(e, ast.Func):
        key = "(" + "".join(em.term(t) + ", " for t in e.args) + ")"
        return f"fval(({e.name!r}, {key}))"
    if isinstance(e, ast.IfExpr):
        cond = em.test(e.cond)
        then, other = _value(em, e.then), _value(em, e.other)
        if cond is None or then is None or other is None:
            return None
        return f"({then} if {cond} else {other})"
    return None


def _define(em: _Emitter, namespace: dict[str, Any], name: str) -> Any:
    """The generated function, or None (the caller keeps the closure form) should the
    source not compile: a gap here must cost speed, never a rule file."""
    scope = {**namespace, **em.consts}
    try:
        code = compiled("\n".join(em.lines), f"<rule {name}>")
    except SyntaxError:
        return None
    exec(code, scope)
    return scope.pop(name)  # popped: a function in its own globals would be a cycle


def compile_join(ev: Evaluator, f: ast.And, bound: frozenset[str], namespace: dict[str, Any],
                 test_rank: Callable[[ast.Formula], int], gen_rank: Ranker) -> Gen | None:
    """``f`` as one generated function, in the join order of the closure form except that an
    equality with one side known binds the other first (the closure form enumerates its
    type); None when a conjunct binds variables other than by an atom or an equality.
    ``namespace`` holds what the code reads: ``statics``, ``statics_facts``, ``fid``,
    ``goals``, ``goal_facts``, ``true_in``, ``state_facts``, ``pending_facts`` (and
    ``off_goal_facts``, ``pending_sets`` where the evaluator has them)."""
    em = _Emitter(ev, bound, test_rank)
    em.lines.append("def join(env, view):")
    remaining = list(f.args)
    b = set(bound)
    while remaining:
        ready = sorted((c for c in remaining if c.fv <= b), key=test_rank)
        if ready:
            for c in ready:
                inline = em.test(c)
                em.require(inline if inline is not None else em.closure_test(c))
                remaining.remove(c)
            continue
        same = next((c for c in remaining if isinstance(c, ast.Same) and len(c.fv - b) == 1
                     and c.left != c.right), None)
        if same is not None:  # (= ?new ?known): an assignment, not a loop over a type
            assert isinstance(same, ast.Same)
            new, known = (same.left, same.right) if same.left in same.fv - b else \
                (same.right, same.left)
            value = em.term(known)
            name = em.names[new] = f"v{len(em.names)}"
            em.emit(f"{name} = {value}")
            em.new.append(new)
            remaining.remove(same)
            b.add(new)
            continue
        gens = [(rank, c) for c in remaining if (rank := gen_rank(c, b)) is not None]
        if not gens:
            return None
        best = min(gens, key=lambda rc: rc[0])[1]
        if not isinstance(best, ast.Atom | ast.GoalRef):
            return None
        twin = not_goal_twin(best, remaining) if ev.has_off_goal else None
        if twin is not None:
            remaining.remove(twin)
        em.loop(best, b, off_goal=twin is not None)
        remaining.remove(best)
        b |= best.fv
    em.emit(f"yield {em.env_expr(em.new)}")
    if em.uses_state:
        em.lines.insert(1, "    state = view.state")
        em.lines.insert(2, "    sf = state_facts(view)")
        if em.uses_off_goal:
            em.lines.insert(3, "    og = off_goal_facts(view)")
    return _define(em, namespace, "join")  # type: ignore[no-any-return]


def not_goal_twin(f: ast.Formula, conjuncts: list[ast.Formula]) -> ast.Formula | None:
    """The conjunct ``(not (goal f))`` for a state atom ``f``, if there is one: the pair is
    then one loop over the facts that are not goals."""
    if not isinstance(f, ast.Atom) or f.static:
        return None
    for c in conjuncts:
        if (isinstance(c, ast.Not) and isinstance(c.arg, ast.GoalRef)
                and c.arg.kind is GoalKind.GOAL and c.arg.positive
                and c.arg.pred == f.pred and c.arg.args == f.args):
            return c
    return None
