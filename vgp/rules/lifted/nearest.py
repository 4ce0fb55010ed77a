"""The least value of a rule's key over the solutions of a formula, in a lifted state.

A key whose first term is a function of two objects ("the closest empty cell to ?a") is
answered by asking the function table for objects in increasing value from the bound one
(its optional ``nearest(name, origin)``; ``symmetric``: names with f(a, b) == f(b, a)) and
stopping at the first value worse than the best found. Where the state's indexes bound the
objects that can qualify to a few (the free goal cells of one letter), those are scanned; a
set asked for repeatedly gets a spatial index from the table (optional
``spatial_index(name)``: ``add``, ``remove``, ``nearest(origin)``), kept up to date as facts
change, and is searched outward through it. A key ``(if F a b)`` with constant branches is
answered by asking whether some solution satisfies the cheaper side. Otherwise the
solutions are scanned. Ties come in the order of the names the key's variables take, the
same whichever way the minimum was found.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, cast

from vgp.rules import ast
from vgp.rules.evaluate import Env, View
from vgp.rules.joins import not_goal_twin as _not_goal_twin
from vgp.rules.lifted.formulas import Formulas, conjuncts
from vgp.rules.lifted.state import Args, LiftedState

PROBE = 48  # fewer qualifying objects than this: scan them rather than look outward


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



class Minimiser:
    """Least values of expressions over solutions, by the function table's optional
    ``nearest``, ``symmetric``, ``spatial_index`` and ``distances`` where they serve."""

    def __init__(self, fs: Formulas, functions: Mapping[tuple[str, tuple[str, ...]], float]
                 ) -> None:
        self.fs = fs
        self.functions = functions
        self.nearest: Callable[[str, str], Iterator[tuple[str, float]]] | None = getattr(
            functions, "nearest", None)
        self.symmetric: frozenset[str] = frozenset(getattr(functions, "symmetric", ()))
        self._spatial: dict[tuple[Any, ...], Any] = {}
        # Per formula and set of bound variables: what only their shape decides (the
        # formula is kept alive with it, so that its id stays its own).
        self._shapes: dict[tuple[Any, ...], tuple[ast.Formula, Any]] = {}
        self._asked: set[tuple[Any, ...]] = set()

    def close(self) -> None:
        self._shapes.clear()

    def least(self, f: ast.And, e: Env, expr: ast.Expr, view: View
              ) -> tuple[float, list[tuple[Env, ast.And]]] | None:
        """The least value of ``expr`` over the solutions of ``f`` extending ``e``, and the
        extensions (by ``expr``'s variables, or by a constraint) reaching it."""
        unbound = sorted(v for v in expr.fv if v not in e)
        if not unbound:
            if not self.fs.holds(f, e, view):
                return None
            v = self.fs.ev.value(expr, e, view)
            return None if v is None else (v, [(e, f)])
        if (isinstance(expr, ast.IfExpr) and isinstance(expr.then, ast.Number)
                and isinstance(expr.other, ast.Number)):
            # (if F a b): the smaller value where some solution satisfies its side of F.
            sides = [(expr.cond, expr.then.value), (self.fs.negation(expr.cond), expr.other.value)]
            for side, v in sorted(sides, key=lambda sv: sv[1]):
                f2 = self.fs.conj((*f.args, *conjuncts(side)))
                if self.fs.holds(f2, e, view):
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

    def _prefix_values(self, f: ast.And, e: Env, var: str, view: View) -> list[str] | None:
        """The few values ``var`` takes under the conjuncts of ``f`` about it alone (the arm's
        cell); None when there are none such or too many."""
        key = (id(f), frozenset(f.fv & e.keys()), var, "prefix")
        got = self._shapes.get(key)
        if got is None:
            bound = set(e)
            prefix = tuple(c for c in f.args if var in c.fv and c.fv <= bound | {var})
            got = self._shapes[key] = (f, self.fs.conj(prefix) if prefix else None)
        if got[1] is None:
            return None
        out: list[str] = []
        for s in self.fs.solutions(got[1], e, view, [var]):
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
        if not self.fs.holds(f, e, view):  # nothing qualifies: no need to look around
            return None
        typed = self.fs.objects(self.fs.var_types.get(y))
        # Only the conjuncts linked to y by unbound variables decide whether a value of y
        # qualifies: the rest hold apart from it (f has a solution), and need no test.
        f = self._linked(f, e, y)
        # Compiled once for the call: each probe is then one test on one reused dictionary.
        bound = frozenset(f.fv & {*e, y})
        fn = self.fs.compiled_for(f, bound)[1]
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
            self.fs.tally("nearest-indexed", 1)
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
                    self.fs.tally("nearest-probes", probes)
                    return self._scan_nearest(e, fname, x, y, self_value, pool.values, typed,
                                              test)
                if pool is None:
                    few = self._few_values(f, e, y, 4 * budget, view)
                    if few is not None:
                        self.fs.tally("nearest-probes", probes)
                        return self._nearest_of(e, fname, x, y, self_value, few)
                budget *= 4  # many qualify: keep looking outward
        else:
            if not own_done and self_value is not None and qualifies(x):
                best, ties = _tie(best, ties, self_value, {**e, y: x})
        self.fs.tally("nearest-probes", probes)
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
        return self.fs.conj(tuple(c for c in f.args if c in part))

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
                src = self.fs.ev.pending[c.positive]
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
            self.fs.tally("spatial-indexes", 1)
        return got

    def _scan_nearest(self, e: Env, fname: str, x: str, y: str, self_value: float | None,
                      values: Iterable[str], typed: frozenset[str],
                      qualifies: Callable[[str], bool]) -> tuple[float, list[Env]] | None:
        self.fs.tally("nearest-scans", 1)
        scanned = dict.fromkeys(values)
        self.fs.tally("nearest-scanned", len(scanned))
        kept = [o for o in scanned if o in typed and qualifies(o)]
        return self._nearest_of(e, fname, x, y, self_value, kept)

    def _source_of(self, atom: ast.Atom, conds: tuple[ast.Formula, ...]) -> LiftedState:
        """The state, or its facts that are not goals where ``conds`` also ask that."""
        state = self.fs.state
        if state.off_goal is not None and _not_goal_twin(atom, list(conds)):
            return state.off_goal
        return state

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
        for n, s in enumerate(self.fs.solutions(self.fs.conj(core), e, view, [y])):
            seen[s[y]] = None
            if n > limit:  # solutions, not values: the other variables multiply them
                return None
        if len(core) == len(f.args):
            return list(seen)
        return [o for o in seen if self.fs.holds(f, {**e, y: o}, view)]

    def _best_of(self, f: ast.And, e: Env, expr: ast.Expr, y: str, values: list[str],
                 view: View, checked: bool = False) -> tuple[float, list[Env]] | None:
        """The least ``expr`` over ``values`` of ``y`` (``checked``: all satisfy ``f``)."""
        envs = ({**e, y: o} for o in values)
        return _least(((self.fs.ev.value(expr, e2, view), e2) for e2 in envs
                       if checked or self.fs.holds(f, e2, view)), (y,))

    def _scan_min(self, f: ast.And, e: Env, expr: ast.Expr, unbound: list[str], view: View
                  ) -> tuple[float, list[Env]] | None:
        self.fs.count("scans")
        seen: set[tuple[str, ...]] = set()

        def envs() -> Iterator[Env]:
            for s in self.fs.solutions(f, e, view, unbound):
                k = tuple(s[v] for v in unbound)
                if k not in seen:
                    seen.add(k)
                    yield {**e, **dict(zip(unbound, k, strict=True))}

        return _least(((self.fs.ev.value(expr, e2, view), e2) for e2 in envs()), unbound)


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
