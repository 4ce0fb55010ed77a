"""Rule formulas solved over a lifted state by the rules' evaluator, each compiled once per
formula and set of bound variables. Compiled forms are found by identity: one ``And`` object
per tuple of conjuncts, one negation per formula."""

from __future__ import annotations

import time
from collections.abc import Iterable, Iterator
from typing import Any, cast

from vgp.gps.task import Task
from vgp.rules import ast
from vgp.rules.evaluate import Env, GoalAtom, View
from vgp.rules.lifted.state import LiftedEvaluator, LiftedState, OutOfTime


class Formulas:
    """Solutions and truth of formulas in the current state; counts what the queries cost
    (``counts``, the ``decisions`` of a result) and keeps the time limit (``deadline``)."""

    def __init__(self, task: Task, state: LiftedState, ev: LiftedEvaluator,
                 var_types: dict[str, str | None]) -> None:
        self.task = task
        self.state = state
        self.ev = ev
        self.var_types = var_types
        self.counts: dict[str, int] = {}
        self.deadline: float | None = None
        self._compiled: dict[tuple[int, frozenset[str]], tuple[Any, Any]] = {}
        self._conj_cache: dict[tuple[int, ...], tuple[ast.And, tuple[ast.Formula, ...]]] = {}
        self._typed: dict[str | None, frozenset[str]] = {}
        self._neg_cache: dict[int, tuple[ast.Formula, ast.Formula]] = {}

    def view(self, current: GoalAtom | None = None, stack: tuple[GoalAtom, ...] = ()) -> View:
        """The evaluator's view of the state, deciding for ``current`` below ``stack``."""
        # ``state`` is only tested for membership: the bare set answers that without a
        # Python-level ``__contains__`` (a third of the lookups' time on a Caserta bay).
        return View(cast(frozenset[int], self.state.atoms), current, stack,
                    facts=cast(Any, self.state))

    def count(self, what: str) -> None:
        """One more ``what``; raises :class:`OutOfTime` past the deadline."""
        self.counts[what] = self.counts.get(what, 0) + 1
        if self.deadline is not None and time.monotonic() > self.deadline:
            raise OutOfTime

    def tally(self, what: str, n: int) -> None:
        self.counts[what] = self.counts.get(what, 0) + n

    def conj(self, conds: tuple[ast.Formula, ...]) -> ast.And:
        """One And object per tuple of conjuncts, so compiled forms are found by identity."""
        key = tuple(map(id, conds))
        got = self._conj_cache.get(key)
        if got is None:
            fv: frozenset[str] = frozenset()
            for c in conds:
                fv |= c.fv
            got = self._conj_cache[key] = (ast.And(conds, fv), conds)
        return got[0]

    def negation(self, f: ast.Formula) -> ast.Formula:
        """One negation object per formula (compiled forms are cached by identity)."""
        got = self._neg_cache.get(id(f))
        if got is None:
            got = self._neg_cache[id(f)] = (f, _negate(f))
        return got[1]

    def compiled_for(self, f: ast.Formula, bound: frozenset[str]) -> tuple[Any, Any]:
        key = (id(f), bound)
        got = self._compiled.get(key)
        if got is None:
            got = self._compiled[key] = (f, self.ev.test(f, bound) if f.fv <= bound
                                         else self.ev.gen(f, bound))
        return got

    def holds(self, f: ast.Formula, env: Env, view: View) -> bool:
        bound = frozenset(f.fv & env.keys())
        fn = self.compiled_for(f, bound)[1]
        if f.fv <= bound:
            return bool(fn(env, view))
        return next(iter(fn(env, view)), None) is not None

    def solutions(self, f: ast.Formula, env: Env, view: View, need: Iterable[str]
                  ) -> Iterator[Env]:
        """Solutions of ``f`` extending ``env``, with ``need`` bound too (over their types'
        objects where ``f`` does not bind them: correct, slow)."""
        fv = f.fv
        bound = frozenset(fv & env.keys())
        if fv <= bound:
            sols: Iterable[Env] = (env,) if self.compiled_for(f, bound)[1](env, view) else ()
        else:
            sols = self.compiled_for(f, bound)[1](env, view)
        # A solution binds every variable of f: only the others can be missing.
        missing = [v for v in need if v not in fv and v not in env]
        if not missing:
            yield from sols
            return
        for s in sols:
            self.count("enumerated")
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

    def objects(self, type_name: str | None) -> frozenset[str]:
        got = self._typed.get(type_name)
        if got is None:
            got = self._typed[type_name] = frozenset(self.task.objects_of(type_name))
        return got

    def close(self) -> None:
        """Drop the compiled forms: their closures and the evaluator refer to each other."""
        self._compiled.clear()


def conjuncts(f: ast.Formula) -> list[ast.Formula]:
    if isinstance(f, ast.And):
        return [c for a in f.args for c in conjuncts(a)]
    if isinstance(f, ast.Truth) and f.value:
        return []
    return [f]


def _negate(f: ast.Formula) -> ast.Formula:
    return f.arg if isinstance(f, ast.Not) else ast.Not(f, f.fv)
