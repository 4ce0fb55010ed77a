"""Control rules as an engine policy: select, reject and prefer at the four choice points.

Semantics (PRODIGY's, made precise):

- The rules whose ``:choice`` is the engine's current choice apply to its candidates in file
  order, by kind: first every **select**, each keeping only the candidates that match its
  ``:candidate`` (and ``:goal``) and satisfy it — a select that would keep none is skipped, so
  a select never leaves a choice empty; then every **reject**, each dropping the matching
  candidates that satisfy it (rejects may leave none: the engine then has no means-ends
  candidate there and the search falls back to its other successors); then the survivors are
  put in the fallback policy's order and stably sorted by the **prefer** rules, the first
  prefer rule being the primary key.
- "Satisfies" is existential over ``:if``: the candidate qualifies when some binding of the
  ``:if`` formula's free variables makes both ``:if`` and the action's formula true. A
  ``(min E ...)``/``(max E ...)`` action gives the candidate the best key (lexicographic) over
  those bindings; ``:select (min ...)`` keeps the candidates with the best key of all.
  Candidates a prefer rule does not apply to (no match, no binding, undefined key) come after
  those it does apply to.
- Apply choices: a firing reject defers the instance (other instances are tried first), else a
  firing select applies it now, else the fallback decides.

A rule has *fired* at a decision when it applied to at least one candidate (for a select: and
was not skipped; a choice with a single candidate is left to rejects, as selects and prefers
cannot change it). Plans stay sound whatever the rules say: rules only filter and order the
engine's candidates, and the search still checks every step.

The procedure is :func:`vgp.rules.decide.decide`, which the lifted planner shares; here
each rule is compiled for the ground task and tested one candidate at a time.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from vgp.gps.ground import GroundTask
from vgp.gps.policy import Context, EstimatePolicy, Goal, Policy, goal_fact
from vgp.rules import ast
from vgp.rules.ast import Action, Choice, Rule, RuleSet
from vgp.rules.decide import ChoiceRules, Fired, Key, decide
from vgp.rules.evaluate import Env, Evaluator, Gen, GoalAtom, Test, Val, View, match

CandidateIndex = dict[object, list[tuple[int, "Candidate"]]]
COMPILED_KEPT = 4  # rule sets kept compiled, for as many ground tasks (goals)


@dataclass(frozen=True)
class Decision:
    """One choice the rules took part in, for ``vgp solve --trace``."""

    choice: Choice
    goal: str | None  # the goal decided for (goal choices: the parent goal), if any
    depth: int  # goals on the descent stack above it
    before: tuple[str, ...]
    after: tuple[str, ...]
    fired: tuple[Fired, ...]


@dataclass(slots=True)
class Candidate:
    """A candidate as rules see it: the engine's item and what a pattern matches."""

    item: Any
    name: str
    args: tuple[str, ...]
    positive: bool
    kind: Choice

    @property
    def text(self) -> str:
        if self.kind is Choice.OPERATOR:
            return self.name
        return goal_text((self.name, *self.args), self.positive)


class Program:
    """One rule compiled for one ground task: its formulas as closures, join orders fixed."""

    def __init__(self, rule: Rule, ev: Evaluator) -> None:
        self.rule = rule
        self.ev = ev
        pattern_vars = {t for t in rule.candidate.args if ast.is_var(t)}
        if rule.goal is not None:
            pattern_vars |= {t for t in rule.goal.args if ast.is_var(t)}
        bound0 = frozenset(pattern_vars)
        self.cond: Gen | None = ev.gen(rule.cond, bound0) if rule.cond is not None else None
        bound1 = bound0 | (rule.cond.fv if rule.cond is not None else frozenset())
        self.test: Test | None = ev.test(rule.test, bound1) if rule.test is not None else None
        self.keys: list[Val] = [ev.val(e, bound1) for e in rule.keys]
        self.sign = -1.0 if rule.maximize else 1.0
        # A candidate pattern of distinct variables binds by position, without matching.
        args = rule.candidate.args
        self.pvars = tuple(args)
        self.plain = all(ast.is_var(t) for t in args) and len(set(args)) == len(args)
        # The :if's solutions depend only on the bound variables it mentions: candidates
        # agreeing on those (e.g. goals of one letter) share them within a decision.
        cfv = rule.cond.fv if rule.cond is not None else frozenset()
        self.cond_in = tuple(sorted(cfv & bound0))
        self.cond_out = tuple(sorted(cfv - bound0))
        # Where the candidate's own arguments give cond_in: its group is found without
        # binding anything (most candidates of a keyed select are settled by their group).
        # (Not where the goal binds a candidate variable too: matching may then fail.)
        self.cond_in_pos: tuple[int, ...] | None = None
        goal_args = frozenset(rule.goal.args) if rule.goal is not None else frozenset()
        if self.plain and set(self.cond_in) <= set(args) and not goal_args & set(args):
            self.cond_in_pos = tuple(args.index(v) for v in self.cond_in)
        self._memo: dict[tuple[str, ...], list[tuple[str, ...]]] = {}
        self._memo_for: tuple[object, object] | None = None
        # A plain select whose formula binds its variables through facts is answered set at
        # a time: its solutions are generated once and the candidates looked up in them
        # (arm moves from where the arm is: one solution, not one test per cell).
        goal_vars = frozenset(t for t in (rule.goal.args if rule.goal else ()) if ast.is_var(t))
        self.fast: Gen | None = None
        if (rule.action is Action.SELECT and not rule.keys and rule.cond is None
                and rule.test is not None and self.plain
                and ev.binds_by_facts(rule.test, goal_vars)):
            self.fast = ev.gen(rule.test, goal_vars)
            self.proj = tuple(v for v in args if v in rule.test.fv and v not in goal_vars)
            self.proj_pos = tuple(args.index(v) for v in self.proj)
            self.goal_pos = tuple((args.index(v), v) for v in args if v in goal_vars)
        # Leading keys that read only the :if's variables and the goal's are the same for
        # every candidate of a group sharing the :if's solutions (nearest-block-first's
        # distance from the arm to the block, for every goal cell of the block's letter):
        # they are evaluated once per group, and a candidate takes only its group's best.
        self.shared = 0
        if rule.cond is not None:
            for e in rule.keys:
                if not e.fv <= cfv | goal_vars:
                    break
                self.shared += 1
        self._groups: dict[tuple[str, ...], tuple[Key | None, list[tuple[str, ...]]]] = {}
        # The :if's conjuncts that read no candidate variable ((hand-empty), (arm-at ?a)) are
        # asked once per decision: when they fail, the rule applies to no candidate there.
        self.pre: Gen | None = None
        if rule.cond is not None:
            own = frozenset(t for t in rule.candidate.args if ast.is_var(t)) - goal_vars
            parts = rule.cond.args if isinstance(rule.cond, ast.And) else (rule.cond,)
            free = tuple(a for a in parts if not a.fv & own)
            if free:
                f = free[0] if len(free) == 1 else ast.And(
                    free, frozenset().union(*(a.fv for a in free)))
                self.pre = ev.gen(f, goal_vars)

    def select_many(self, env0: Env, live: list[Candidate], view: View,
                    index: CandidateIndex | None = None) -> list[Candidate] | None:
        """The candidates this select keeps, from its generated solutions; None when there
        are more solutions than candidates (testing each candidate is then cheaper).

        ``index`` (from :meth:`index`, for ``live`` as given) finds the kept ones without
        scanning ``live``: an arm move's 64 candidates, one kept."""
        assert self.fast is not None
        limit = 2 * len(live)
        proj = self.proj
        one = len(proj) == 1
        sols: set[object] = set()
        for n, sol in enumerate(self.fast(env0, view)):
            if n >= limit:
                return None
            sols.add(sol[proj[0]] if one else tuple([sol[v] for v in proj]))
        checks = [(i, env0[v]) for i, v in self.goal_pos if v in env0]
        if index is not None:
            hits = [h for s in sols for h in index.get(s, ())]
            hits.sort(key=_first)
            return [c for _, c in hits if all(c.args[i] == x for i, x in checks)]
        p = self.rule.candidate
        name, positive, pos = p.name, p.positive, self.proj_pos
        if one and not checks:
            (i0,) = pos
            return [c for c in live
                    if c.name == name and c.positive == positive and c.args[i0] in sols]
        return [c for c in live
                if c.name == name and c.positive == positive
                and all(c.args[i] == x for i, x in checks)
                and (c.args[pos[0]] if one else tuple([c.args[i] for i in pos])) in sols]

    def index(self, live: list[Candidate]) -> CandidateIndex:
        """``live``'s candidates matching the pattern, by the values :meth:`select_many`
        projects solutions on, with their positions in ``live``."""
        p = self.rule.candidate
        pos = self.proj_pos
        out: CandidateIndex = {}
        for j, c in enumerate(live):
            if c.name == p.name and c.positive == p.positive:
                k = c.args[pos[0]] if len(pos) == 1 else tuple([c.args[i] for i in pos])
                out.setdefault(k, []).append((j, c))
        return out

    def goal_env(self, view: View) -> Env | None:
        """Bindings from the goal decided for, or None when the rule's :goal does not match
        or its candidate-independent conditions fail (it applies to no candidate then)."""
        g = self.rule.goal
        if g is None:
            env: Env | None = {}
        else:
            cur = view.current
            if cur is None or cur[0][0] != g.name or cur[1] != g.positive:
                return None
            env = match(g.args, cur[0][1:], {})
        if env is not None and self.pre is not None and next(
                iter(self.pre(env, view)), None) is None:
            return None
        return env

    def _bind(self, env0: Env, c: Candidate) -> Env | None:
        """``env0`` extended by matching the candidate pattern, or None."""
        p = self.rule.candidate
        if p.name != c.name or p.positive != c.positive:
            return None
        if self.plain and not env0:
            return dict(zip(self.pvars, c.args, strict=True))
        return match(p.args, c.args, env0) if p.args else env0

    def _solutions(self, env: Env, view: View, env0: Env) -> tuple[tuple[str, ...],
                                                                     list[tuple[str, ...]]]:
        """The :if's solutions (values of ``cond_out``) for ``env``, shared within a decision
        by the candidates agreeing on ``cond_in``; with the group's key."""
        assert self.cond is not None
        memo_for = self._memo_for
        if memo_for is None or memo_for[0] is not view or memo_for[1] is not env0:
            self._memo = {}
            self._groups = {}
            self._memo_for = (view, env0)
        key = tuple([env[v] for v in self.cond_in])
        sols = self._memo.get(key)
        if sols is None:
            out = self.cond_out
            sols = self._memo[key] = [tuple([s[v] for v in out]) for s in self.cond(env, view)]
        return key, sols

    def envs(self, env0: Env, c: Candidate, view: View) -> Iterable[Env]:
        env = self._bind(env0, c)
        if env is None:
            return ()
        if self.cond is None:
            return (env,)
        sols = self._solutions(env, view, env0)[1]
        if not self.cond_out:
            return (env,) if sols else ()
        return _extended(env, self.cond_out, sols)

    def satisfies(self, env0: Env, c: Candidate, view: View) -> bool:
        test = self.test
        if test is None:
            return any(True for _ in self.envs(env0, c, view))
        for env in self.envs(env0, c, view):  # noqa: SIM110 - a loop: no generator frame
            if test(env, view):
                return True
        return False

    def key(self, env0: Env, c: Candidate, view: View, cutoff: Key | None = None
            ) -> Key | None:
        """The best (lexicographic) key for ``c`` over the rule's bindings; None if none.

        With ``cutoff`` (the best key of other candidates), bindings whose key prefix already
        exceeds it are given up early, and a candidate whose every binding does gets
        ``WORSE``: only whether it can equal or beat ``cutoff`` matters then."""
        pos = self.cond_in_pos
        memo_for = self._memo_for
        if (pos is not None and memo_for is not None and memo_for[0] is view
                and memo_for[1] is env0 and c.name == self.rule.candidate.name
                and c.positive == self.rule.candidate.positive):
            gkey = tuple([c.args[i] for i in pos])
            if self._memo.get(gkey) == []:
                return None  # the group has no bindings
            group = self._groups.get(gkey)
            if group is not None:
                prefix, tied = group
                if prefix is None or self.shared == len(self.keys):
                    return prefix
                if cutoff is not None and prefix > cutoff[:self.shared]:
                    return WORSE
        if not self.shared:
            return self._best(self.envs(env0, c, view), view, cutoff, (), 0)
        env = self._bind(env0, c)
        if env is None:
            return None
        gkey, sols = self._solutions(env, view, env0)
        group = self._groups.get(gkey)
        if group is None:
            group = self._groups[gkey] = self._group_best(env, sols, view)
        prefix, tied = group
        n = self.shared
        if prefix is None or n == len(self.keys):
            return prefix
        if cutoff is not None and prefix > cutoff[:n]:
            return WORSE
        got = self._best(_extended(env, self.cond_out, tied), view, cutoff, prefix, n)
        if got is None:  # every best-prefix binding leaves a later key undefined: all count
            return self._best(_extended(env, self.cond_out, sols), view, cutoff, (), 0)
        return got

    def _group_best(self, env: Env, sols: list[tuple[str, ...]], view: View
                    ) -> tuple[Key | None, list[tuple[str, ...]]]:
        """The best value of the shared leading keys over a group's solutions, and the
        solutions that reach it."""
        best: Key | None = None
        tied: list[tuple[str, ...]] = []
        sign, vals = self.sign, self.keys[:self.shared]
        for sol, e in zip(sols, _extended(env, self.cond_out, sols), strict=True):
            key: list[float] = []
            for val in vals:
                v = val(e, view)
                if v is None:
                    break
                key.append(sign * v)
            else:
                k = tuple(key)
                if best is None or k < best:
                    best, tied = k, [sol]
                elif k == best:
                    tied.append(sol)
        return best, tied

    def _best(self, envs: Iterable[Env], view: View, cutoff: Key | None, prefix: Key,
              start: int) -> Key | None:
        """The least key over ``envs``, its first ``start`` components being ``prefix``."""
        best: Key | None = None
        pruned = False
        sign = self.sign
        vals = self.keys
        for env in envs:
            ref = best if best is not None and (cutoff is None or best < cutoff) else cutoff
            key: list[float] = list(prefix)
            for j in range(start, len(vals)):
                v = vals[j](env, view)
                if v is None:
                    break
                key.append(sign * v)
                if ref is not None and key[j] > ref[j] and tuple(key) > ref[:j + 1]:
                    pruned = True  # already worse: the later keys cannot help
                    break
            else:
                k = tuple(key)
                if best is None or k < best:
                    best = k
        if best is None and pruned:
            return WORSE
        return best

    def prefer_key(self, env0: Env, c: Candidate, view: View) -> Key:
        """Sort key of a prefer rule: (0, ...) where it applies, (1,) where not."""
        if self.keys:
            k = self.key(env0, c, view)
            return (1.0,) if k is None else (0.0, *k)
        return (0.0,) if self.satisfies(env0, c, view) else (1.0,)


WORSE: Key = (float("inf"),)  # a key known to be worse than the cutoff it was computed for


def _first(hit: tuple[int, Candidate]) -> int:
    return hit[0]


def _extended(env: Env, out: tuple[str, ...], sols: list[tuple[str, ...]]) -> Iterator[Env]:
    """``env`` extended by each solution in turn: one dictionary, rebound in place (the
    callers read each binding before asking for the next)."""
    e = dict(env)
    for sol in sols:
        for v, x in zip(out, sol, strict=True):
            e[v] = x
        yield e


def goal_text(atom: tuple[str, ...], positive: bool) -> str:
    inner = "(" + " ".join(atom) + ")"
    return inner if positive else f"(not {inner})"


class _Candidates:
    """The ground engine's candidates at one decision (:class:`vgp.rules.decide.Space`):
    each rule tested one candidate at a time by its program; ``indexed`` gives a fast
    select its index of a candidate list, where there is one."""

    singles = True

    def __init__(self, progs: dict[str, Program], view: View,
                 indexed: Callable[[Program, list[Candidate]], CandidateIndex | None]) -> None:
        self.progs = progs
        self.view = view
        self.indexed = indexed

    def many(self, parts: list[Candidate]) -> bool:
        return len(parts) > 1

    def select(self, rule: Rule, parts: list[Candidate]) -> list[tuple[Key, Candidate]]:
        prog, view = self.progs[rule.name], self.view
        env0 = prog.goal_env(view)
        if env0 is None:
            return []
        if rule.keys:
            scored: list[tuple[Key, Candidate]] = []
            running: Key | None = None  # the best key so far: worse ones are given up early
            for c in parts:
                k = prog.key(env0, c, view, running)
                if k is not None:
                    scored.append((k, c))
                    if running is None or k < running:
                        running = k
            return scored
        got = None
        if prog.fast is not None:
            got = prog.select_many(env0, parts, view, self.indexed(prog, parts))
        kept = got if got is not None else [c for c in parts if prog.satisfies(env0, c, view)]
        return [((), c) for c in kept]

    def reject(self, rule: Rule, parts: list[Candidate]) -> list[Candidate]:
        prog, view = self.progs[rule.name], self.view
        env0 = prog.goal_env(view)
        if env0 is None:
            return parts
        return [c for c in parts if not prog.satisfies(env0, c, view)]

    def prefer(self, rule: Rule, parts: list[Candidate]) -> list[tuple[Key, Candidate]] | None:
        prog, view = self.progs[rule.name], self.view
        env0 = prog.goal_env(view)
        if env0 is None:
            return None
        return [(prog.prefer_key(env0, c, view), c) for c in parts]


class RulePolicy:
    """A :class:`~vgp.gps.policy.Policy` that applies a rule set over a fallback policy."""

    def __init__(
        self, rules: RuleSet, fallback: Policy | None = None, trace: bool = False,
        trace_limit: int = 100_000, needs_estimate: bool = True, lazy_estimate: bool = True,
    ) -> None:
        # The estimate only orders the ties the rules leave; rule files that leave none can
        # skip it (rule-guided dfs on 8x8 boards: 54 ms instead of 266 ms).
        self.needs_estimate = needs_estimate
        # Lazily: computed at a state only when a tie the rules leave is to be broken.
        self.lazy_estimate = lazy_estimate
        self.rules = rules
        self.fallback: Policy = fallback if fallback is not None else EstimatePolicy()
        self.firings: dict[str, int] = dict.fromkeys(rules.names, 0)
        self.trace: list[Decision] | None = [] if trace else None
        self.trace_limit = trace_limit
        self._by_choice = {c: rules.for_choice(c) for c in Choice}
        self._evaluator: Evaluator | None = None
        self._progs: dict[str, Program] = {}
        self._kinds = {c: ChoiceRules.of(rules.rules, c) for c in Choice}
        self._compiled: list[tuple[Evaluator, dict[str, Program]]] = []
        self._last_goal: Goal | None = None
        self._cand_key: tuple[object, object] | None = None
        self._cand_cache: dict[int, Candidate] = {}
        self._action_cands: list[Candidate | None] = []
        self._lists: dict[tuple[int, ...], list[Candidate]] = {}
        self._indexes: dict[tuple[str, int], CandidateIndex] = {}
        self._seen: set[tuple[str, int]] = set()  # lists a select has met once
        self._listed: list[Candidate] | None = None  # this decision's list, if a cached one

    # ------------------------------------------------------------ Policy protocol

    def goals(self, ctx: Context, candidates: list[Goal]) -> list[Goal]:
        if not self._by_choice[Choice.GOAL]:
            return self.fallback.goals(ctx, candidates)
        parent = ctx.stack[-1] if ctx.stack else None
        return self.decide(Choice.GOAL, ctx, parent, candidates,
                           lambda items: self.fallback.goals(ctx, items))

    def operators(self, ctx: Context, goal: Goal, candidates: list[str]) -> list[str]:
        self._last_goal = goal
        if not self._by_choice[Choice.OPERATOR]:
            return self.fallback.operators(ctx, goal, candidates)
        return self.decide(Choice.OPERATOR, ctx, goal, candidates,
                           lambda items: self.fallback.operators(ctx, goal, items))

    def bindings(self, ctx: Context, goal: Goal, operator: str, candidates: list[int]
                 ) -> list[int]:
        self._last_goal = goal
        if not self._by_choice[Choice.BINDINGS]:
            return self.fallback.bindings(ctx, goal, operator, candidates)
        return self.decide(Choice.BINDINGS, ctx, goal, candidates,
                           lambda items: self.fallback.bindings(ctx, goal, operator, items))

    def apply_first(self, ctx: Context, action: int) -> bool:
        if not self._by_choice[Choice.APPLY]:
            return self.fallback.apply_first(ctx, action)
        # The engine decides apply-or-subgoal right after ordering this goal's bindings and
        # does not pass the goal: it is the one the last bindings call was for.
        return self.decide_apply(ctx, getattr(ctx, "goal", self._last_goal), action)

    def decide_apply(self, ctx: Context, goal: Goal | None, action: int) -> bool:
        """The rules' answer at an apply choice: apply ``action`` now (True) or defer it."""
        rules = self._by_choice[Choice.APPLY]
        view = self._view(ctx, goal)
        progs = self._programs(ctx.gt)
        cand = self._action_candidate(ctx.gt, action)
        fired: list[Fired] = []
        verdict: bool | None = None
        for action_kind in (Action.REJECT, Action.SELECT):
            for r in rules:
                if r.action is not action_kind:
                    continue
                prog = progs[r.name]
                env0 = prog.goal_env(view)
                if env0 is not None and prog.satisfies(env0, cand, view):
                    fired.append(Fired(r.name, "defer" if action_kind is Action.REJECT
                                       else "apply"))
                    if verdict is None:
                        verdict = action_kind is Action.SELECT
        for f in fired:
            self.firings[f.rule] += 1
        result = self.fallback.apply_first(ctx, action) if verdict is None else verdict
        self._record(Choice.APPLY, view, len(ctx.stack), [cand], [cand] if result else [],
                     fired)
        return result

    # ------------------------------------------------------------ the decision

    def decide(
        self, choice: Choice, ctx: Context, goal: Goal | None, items: list[Any],
        order: Callable[[list[Any]], list[Any]] | None = None,
    ) -> list[Any]:
        """The rules' answer at a goal, operator or bindings choice: ``items`` filtered and
        ordered; ``goal`` is the goal decided for (the parent goal for goal choices), ``order``
        the fallback's order for the survivors (default: as given)."""
        gt = ctx.gt
        self._listed = None
        if choice is Choice.GOAL:
            cands = [self._goal_candidate(gt, g) for g in items]
        elif choice is Choice.OPERATOR:
            cands = [Candidate(n, n, (), True, Choice.OPERATOR) for n in items]
        else:
            self._cands(gt)
            # A goal's achievers come as the same list again and again: their candidates
            # (and the selects' indexes of them) are built once.
            ids = tuple(items)
            cands = self._lists.get(ids)  # type: ignore[assignment]
            if cands is None:
                known = self._action_cands
                cands = self._lists[ids] = [known[i] or self._action_candidate(gt, i)
                                            for i in items]
            self._listed = cands
        return self._decide(choice, ctx, goal, cands, order or (lambda xs: xs))

    def _decide(
        self, choice: Choice, ctx: Context, goal: Goal | None, cands: list[Candidate],
        order: Callable[[list[Any]], list[Any]],
    ) -> list[Any]:
        progs = self._programs(ctx.gt)
        view = self._view(ctx, goal)
        listed = self._listed

        def indexed(prog: Program, live: list[Candidate]) -> CandidateIndex | None:
            return self._index(prog, live) if live is listed else None

        def tiebreak(live: list[Candidate]) -> list[Candidate]:
            by_item = {id(c.item): c for c in live}
            return [by_item[id(x)] for x in order([c.item for c in live])]

        got = decide(_Candidates(progs, view, indexed), self._kinds[choice], cands,
                     self.firings, tiebreak=tiebreak)
        self._record(choice, view, len(ctx.stack), cands, got.order, got.fired)
        return [c.item for c in got.order]

    # ------------------------------------------------------------ plumbing

    def _programs(self, gt: GroundTask) -> dict[str, Program]:
        if self._evaluator is not None and self._evaluator.rebind(gt):
            return self._progs
        # A replanner alternates goals (the scenario's, a repair's target): the rules stay
        # compiled for the last few ground tasks of one grounding; another grounding's are
        # let go (and their groundings with them).
        for stale in [c for c in self._compiled if c[0].gt.facts is not gt.facts]:
            self._compiled.remove(stale)
            stale[0].close()
        found = next((c for c in self._compiled if c[0].rebind(gt)), None)
        if found is None:
            ev = Evaluator(gt, self.rules.var_types)
            found = (ev, {r.name: Program(r, ev) for r in self.rules.rules})
            if len(self._compiled) >= COMPILED_KEPT:
                self._compiled.pop(0)[0].close()
        else:
            self._compiled.remove(found)
        self._compiled.append(found)
        self._evaluator, self._progs = found
        return self._progs

    def _view(self, ctx: Context, goal: Goal | None) -> View:
        facts = ctx.gt.facts

        def atom(g: Goal) -> GoalAtom:
            f, positive = goal_fact(g)
            return facts[f], positive

        return View(ctx.state, atom(goal) if goal is not None else None,
                    tuple(atom(g) for g in ctx.stack))

    def _goal_candidate(self, gt: GroundTask, g: Goal) -> Candidate:
        cache = self._cands(gt)
        c = cache.get(-g - 1 if g >= 0 else g)  # goals keyed below zero, actions from zero
        if c is None:
            f, positive = goal_fact(g)
            a = gt.facts[f]
            c = cache[-g - 1 if g >= 0 else g] = Candidate(g, a[0], a[1:], positive, Choice.GOAL)
        return c

    def _action_candidate(self, gt: GroundTask, i: int) -> Candidate:
        self._cands(gt)
        c = self._action_cands[i]
        if c is None:
            a = gt.actions[i]
            c = self._action_cands[i] = Candidate(i, a.name, a.args, True, Choice.BINDINGS)
        return c

    def _index(self, prog: Program, cands: list[Candidate]) -> CandidateIndex | None:
        """``prog``'s index of a cached candidate list (kept alive by ``_lists``), from the
        list's second use on: a list met once is scanned, not indexed."""
        key = (prog.rule.name, id(cands))
        got = self._indexes.get(key)
        if got is not None:
            return got
        if key in self._seen:
            got = self._indexes[key] = prog.index(cands)
            return got
        self._seen.add(key)
        return None

    def _cands(self, gt: GroundTask) -> dict[int, Candidate]:
        """Candidates by goal or action id, kept while the ids mean the same (one grounding,
        rebased ones included)."""
        key = self._cand_key
        if key is None or key[0] is not gt.facts or key[1] is not gt.actions:
            self._cand_cache = {}
            self._action_cands = [None] * len(gt.actions)
            self._lists = {}
            self._indexes = {}
            self._seen = set()
            self._cand_key = (gt.facts, gt.actions)
        return self._cand_cache

    def _record(self, choice: Choice, view: View, depth: int, before: Sequence[Candidate],
                after: Sequence[Candidate], fired: list[Fired]) -> None:
        if self.trace is None or len(self.trace) >= self.trace_limit:
            return
        goal = goal_text(*view.current) if view.current is not None else None
        self.trace.append(Decision(choice, goal, depth, tuple(c.text for c in before),
                                   tuple(c.text for c in after), tuple(fired)))


def format_trace(trace: Sequence[Decision], only_fired: bool = False, width: int = 8) -> str:
    """The trace as text, one decision a line: choice, goal, candidates before -> after, rules.

    ``width`` caps how many candidates are listed on each side."""

    def listing(items: tuple[str, ...]) -> str:
        shown = " ".join(items[:width])
        return shown + (f" ...(+{len(items) - width})" if len(items) > width else "")

    lines = []
    for d in trace:
        if only_fired and not d.fired:
            continue
        rules = ", ".join(f"{f.rule}: {f.effect}" for f in d.fired) or "-"
        goal = f" for {d.goal}" if d.goal else ""
        lines.append(f"{'  ' * d.depth}{d.choice.value}{goal}: {listing(d.before)} -> "
                     f"{listing(d.after)}  [{rules}]")
    return "\n".join(lines)


def load_policy(rules_path: str | Path, domain_path: str | Path, trace: bool = False
                ) -> RulePolicy:
    """A rule policy over the default estimate policy, from a rule file and its domain."""
    from vgp.rules.load import load_rules

    return RulePolicy(load_rules(rules_path, domain_path), trace=trace)


__all__ = ["Candidate", "Decision", "RulePolicy", "ast", "format_trace", "load_policy"]
