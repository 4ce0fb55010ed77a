"""Candidate spaces: the candidates of a lifted choice point as groups (an operator's
instances, its parameters free but for those the goal fixes, or a predicate's pending
goals, under the constraints the rules added), never as a list; and the rules tested on a
group by joining their formulas against the state."""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, ClassVar

from vgp.rules import ast
from vgp.rules.ast import Rule
from vgp.rules.decide import Key
from vgp.rules.evaluate import Env, GoalAtom, View, match
from vgp.rules.lifted.formulas import Formulas, conjuncts
from vgp.rules.lifted.nearest import Minimiser


@dataclass
class Group:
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

    def but(self, fixed: Any = _KEEP, conds: Any = _KEEP, explicit: Any = _KEEP) -> Group:
        """A copy with some fields changed (``dataclasses.replace`` costs more: many)."""
        keep = Group._KEEP
        return Group(self.op, self.name, self.positive, self.vars,
                     self.fixed if fixed is keep else fixed,
                     self.conds if conds is keep else conds,
                     self.explicit if explicit is keep else explicit)


@dataclass
class Prepared:
    """A rule rewritten over one group's canonical variables."""

    rule: Rule
    formula: tuple[ast.Formula, ...]  # conjuncts of :if, the action's formula, pattern tests
    keys: tuple[ast.Expr, ...]
    own: tuple[str, ...]  # the rule's variables besides the candidate's and the goal's
    atoms: tuple[ast.Atom, ...] = ()  # the formula's conjuncts that are state atoms


class Spaces:
    """The rules over groups: each rule rewritten once per kind of group, then narrowed,
    counted, enumerated and minimised over it."""

    def __init__(self, fs: Formulas, minimiser: Minimiser) -> None:
        self.fs = fs
        self.minimiser = minimiser
        self._prepared: dict[tuple[str, bool, str, bool], Prepared | None] = {}
        self._exists: dict[int, ast.Formula] = {}

    def rule_for(self, r: Rule, g: Group, current: GoalAtom | None
                 ) -> tuple[Prepared | None, Env | None]:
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

    def _possible(self, prep: Prepared, env: Env, g: Group) -> bool:
        """False when a state atom the rule's formula requires has no fact at all (with
        the values known): ``(hand-empty)`` while holding. Cheap, and skips the search."""
        state = self.fs.state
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

    def _prepare(self, r: Rule, g: Group) -> Prepared | None:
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
                parts.extend(conjuncts(_rename(f, mapping)))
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
        return Prepared(r, tuple(parts), keys, own, atoms)

    def exists(self, prep: Prepared) -> ast.Formula:
        """The rule's formula, its own variables quantified: it holds of a candidate where
        some binding of them satisfies it."""
        body = self.fs.conj(prep.formula)
        own = tuple(v for v in prep.own if v in body.fv)
        if not own:
            return body if len(prep.formula) != 1 else prep.formula[0]
        got = self._exists.get(id(prep))
        if got is None:
            got = self._exists[id(prep)] = ast.Exists(own, body, body.fv - frozenset(own))
        return got

    def narrow(self, g: Group, f: ast.Formula, env: Env, view: View) -> Group:
        if g.explicit is not None:
            return g.but(explicit=[c for c in g.explicit
                                   if self.fs.holds(f, {**env, **c}, view)])
        # The rule's :goal bindings ride along in ``fixed`` (its variables are its own).
        # Conjuncts side by side, so that the join picks the best generator among them all.
        return g.but(fixed={**g.fixed, **env} if env else g.fixed,
                     conds=(*g.conds, *conjuncts(f)))

    def candidates(self, g: Group, view: View) -> Iterator[Env]:
        """Every candidate of ``g`` (its variables bound), each once, in generation order."""
        if g.explicit is not None:
            yield from g.explicit
            return
        free = [v for v in g.vars if v not in g.fixed]
        seen: set[tuple[str, ...]] = set()
        for s in self.fs.solutions(self.fs.conj(g.conds), g.fixed, view, free):
            k = tuple(s[v] for v in g.vars)
            if k not in seen:
                seen.add(k)
                yield {v: s[v] for v in g.vars}

    def count_upto(self, groups: list[Group], limit: int, view: View,
                   memo: dict[int, tuple[Group, int, int]] | None = None) -> int:
        """The number of candidates in ``groups``, counted up to ``limit`` (at least
        ``limit`` when there are more). ``memo``: per group, what an earlier count in the
        same state found (one decision counts the same narrowed group several times:
        once to keep it, again to see whether more than one candidate is left)."""
        n = 0
        for g in groups:
            want = limit - n
            if memo is None:
                n += self._count_one(g, want, view)
            else:
                got = memo.get(id(g))
                # (group, count, limit it was counted to): exact if below that limit
                if got is not None and got[0] is g and (got[1] < got[2] or got[1] >= want):
                    n += got[1]
                else:
                    k = self._count_one(g, want, view)
                    memo[id(g)] = (g, k, want)  # the group is kept: its id stays its own
                    n += k
            if n >= limit:
                return n
        return n

    def _count_one(self, g: Group, limit: int, view: View) -> int:
        if g.explicit is not None:
            return len(g.explicit)
        # Distinct values of the free variables, without building candidates.
        free = [v for v in g.vars if v not in g.fixed]
        quick = self._quick_count(g, free)
        if quick is not None:
            return quick
        f = self.fs.conj(g.conds)
        if not free:
            return int(self.fs.holds(f, g.fixed, view))
        seen: set[object] = set()
        n = 0
        one = free[0] if len(free) == 1 else None
        for s in self.fs.solutions(f, g.fixed, view, free):
            k = s[one] if one is not None else tuple([s[v] for v in free])
            if k not in seen:
                seen.add(k)
                n += 1
                if n >= limit:
                    return n
        return n

    def _quick_count(self, g: Group, free: list[str]) -> int | None:
        """The number of ``g``'s candidates where it needs no join: no constraint (every
        object of the free variables' types), or one state atom or pending goal over
        exactly the free variables (one candidate per fact); None otherwise."""
        if not g.conds:
            n = 1
            for v in free:
                n *= len(self.fs.objects(self.fs.var_types.get(v)))
            return n
        if len(g.conds) != 1:
            return None
        c = g.conds[0]
        if isinstance(c, ast.Atom) and not c.static:
            src = self.fs.state
        elif isinstance(c, ast.GoalRef) and c.kind is ast.GoalKind.PENDING:
            src = self.fs.ev.pending[c.positive]
        else:
            return None
        if list(c.args) != free or len(set(free)) != len(free) or len(free) != len(g.vars):
            return None
        return len(src.by_pred.get(c.pred, ()))

    def argmin(self, g: Group, prep: Prepared, env: Env, view: View
               ) -> tuple[Key, Group] | None:
        """The best key of ``prep`` over ``g`` and the group narrowed to the candidates that
        reach it; None when no candidate has a defined key."""
        f = self.fs.conj((*g.conds, *prep.formula))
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
                got = self.minimiser.least(fe, e, e_key, view)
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
            for s in self.fs.solutions(fe, e, view, free):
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
            for s in self.fs.solutions(self.fs.conj(core), e, view, need):
                k = tuple(s[v] for v in need)
                if k not in seen:
                    seen.add(k)
                    out.append(({**e, **dict(zip(need, k, strict=True))}, f))
        return out

    def prefer_key(self, prefers: Sequence[Rule], g: Group, cand: Env,
                   current: GoalAtom | None, view: View) -> tuple[Key, ...]:
        """Candidate ``cand``'s key under each prefer rule (see :class:`ChoicePoint`)."""
        one = g.but(fixed={**g.fixed, **cand}, conds=(), explicit=None)
        out: list[Key] = []
        for r in prefers:
            prep, env = self.rule_for(r, one, current)
            k: Key = (1.0,)
            if prep is not None and env is not None:
                if prep.keys:
                    got = self.argmin(one, prep, env, view)
                    if got is not None:
                        k = (0.0, *got[0])
                elif self.fs.holds(self.fs.conj((self.exists(prep),)), {**one.fixed, **env},
                                   view):
                    k = (0.0,)
            out.append(k)
        return tuple(out)


class ChoicePoint:
    """One lifted decision as :func:`vgp.rules.decide.decide` sees it
    (:class:`~vgp.rules.decide.Space`): its parts are groups, a rule is tested on a group by
    narrowing it with the rule's formula (or minimising the rule's key over it), a group
    the rule leaves without candidates is dropped."""

    singles = False

    def __init__(self, spaces: Spaces, current: GoalAtom | None, view: View) -> None:
        self.spaces = spaces
        self.current = current
        self.view = view
        # The state stays as it is while one decision is made: counts keep.
        self._counts: dict[int, tuple[Group, int, int]] = {}

    def many(self, parts: list[Group]) -> bool:
        return self.spaces.count_upto(parts, 2, self.view, self._counts) > 1

    def select(self, rule: Rule, parts: list[Group]) -> list[tuple[Key, Group]]:
        return [got for g in parts if (got := self._best(rule, g)) is not None]

    def reject(self, rule: Rule, parts: list[Group]) -> list[Group]:
        sp, view = self.spaces, self.view
        kept: list[Group] = []
        for g in parts:
            prep, env = sp.rule_for(rule, g, self.current)
            if prep is None or env is None:
                kept.append(g)
                continue
            g2 = sp.narrow(g, sp.fs.negation(sp.exists(prep)), env, view)
            if sp.count_upto([g2], 1, view, self._counts):
                kept.append(g2)
        return kept

    def prefer(self, rule: Rule, parts: list[Group]) -> list[tuple[Key, Group]]:
        scored: list[tuple[Key, Group]] = []
        for g in parts:
            got = self._best(rule, g)
            scored.append(((1.0,), g) if got is None else ((0.0, *got[0]), got[1]))
        return scored

    def _best(self, rule: Rule, g: Group) -> tuple[Key, Group] | None:
        """``rule``'s best key over the candidates of ``g`` it applies to (``()`` for a rule
        without a key) and ``g`` narrowed to those that reach it; None where it applies to
        none."""
        sp, view = self.spaces, self.view
        prep, env = sp.rule_for(rule, g, self.current)
        if prep is None or env is None:
            return None
        if prep.keys:
            return sp.argmin(g, prep, env, view)
        g2 = sp.narrow(g, sp.exists(prep), env, view)
        return ((), g2) if sp.count_upto([g2], 1, view, self._counts) else None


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
