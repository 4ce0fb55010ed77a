"""Reading and checking a rule file against its domain.

Every name is resolved and every variable typed here, once, so a mistake is reported at load
time as ``file:line:col: message`` instead of a rule that silently never fires. The domain's
predicates, functions, operators and types come from its PDDL through unified-planning.

Grammar (S-expressions; ``;`` starts a comment; names are case-insensitive)::

    file     ::= (define (control-rules DOMAIN) item*)
    item     ::= (:derived (NAME typed-var*) formula-or-expr)   ; a named macro
               | (:rule NAME field*)
               | (:lower-bound expr)     ; at most one; no free variables: see RuleSet
    field    ::= :choice goal|operator|bindings|apply
               | :candidate pattern      ; goal: (p t*) | (not (p t*)); operator: OPNAME;
                                         ; bindings/apply: (OPNAME t*) over its parameters
               | :goal goal-pattern      ; the goal decided for (goal choices: the parent goal)
               | :if formula             ; its free variables are bound existentially
               | :select F | :select (min E+) | :select (max E+)
               | :reject F
               | :prefer F | :prefer (min E+) | :prefer (max E+)
               | :doc "text"
    formula  ::= true | false | (p t*) | (goal g) | (pending g) | (current-goal g) | (on-stack g)
               | (not F) | (and F*) | (or F*) | (imply F F)
               | (exists (typed-var+) F) | (forall (typed-var+) F)
               | (< E E) | (<= E E) | (> E E) | (>= E E) | (= X X) | (!= X X)   ; X: E or term
               | (DERIVED t*)
    expr     ::= NUMBER | (f t*) | (+ E+) | (- E E?) | (* E+) | (/ E E) | (abs E) | (if F E E)
               | (minimum (typed-var+) F E) | (maximum (typed-var+) F E)
               | (sum (typed-var+) F E) | (count (typed-var+) F) | (DERIVED t*)
    typed-var::= ?x ... [- TYPE]         ; PDDL typed list
"""

from __future__ import annotations

import functools
from collections import ChainMap
from collections.abc import Iterable, Mapping, MutableMapping
from dataclasses import dataclass, field
from pathlib import Path

from vgp.errors import InputError
from vgp.files import read_text
from vgp.gps.task import Operator, is_subtype
from vgp.rules import ast
from vgp.rules.ast import Choice, GoalKind, Pattern, Rule, RuleSet, Term
from vgp.rules.files import rules_for_domain as rules_for_domain  # its old home
from vgp.rules.sexp import Node, Num, Pos, SList, Str, Sym, describe, read

COMPARISONS = ("<", "<=", ">", ">=", "=", "!=")
NUMERIC_HEADS = ("+", "-", "*", "/", "abs", "if", "minimum", "maximum", "sum", "count")
FORMULA_HEADS = ("and", "or", "not", "imply", "exists", "forall", *COMPARISONS,
                 *(k.value for k in GoalKind))
RESERVED = frozenset((*NUMERIC_HEADS, *FORMULA_HEADS, "min", "max", "true", "false"))
FIELDS = (":choice", ":candidate", ":goal", ":if", ":select", ":reject", ":prefer", ":doc")


class NeverFires(InputError):
    """A use of a variable at a type no object of its other uses has: that part never holds."""


@dataclass(frozen=True)
class Signature:
    """What a rule file may name: the domain's types, predicates, functions and operators."""

    name: str
    type_parents: Mapping[str, str | None]
    predicates: Mapping[str, tuple[str | None, ...]]
    functions: Mapping[str, tuple[str | None, ...]]
    operators: Mapping[str, Operator]
    constants: Mapping[str, str | None] = field(default_factory=dict)

    @functools.cached_property  # asked at every atom of a rule file
    def statics(self) -> frozenset[str]:
        """Predicates no operator changes: facts of the problem, never goals to pursue."""
        changed = {p[0] for op in self.operators.values() for p in (*op.add, *op.delete)}
        return frozenset(p for p in self.predicates if p not in changed)

    def is_a(self, t: str | None, ancestor: str | None) -> bool:
        return ancestor is None or is_subtype(self.type_parents, t, ancestor)

    def meet(self, a: str | None, b: str | None) -> tuple[bool, str | None]:
        """The more specific of two types, or (False, _) when no object has both."""
        if self.is_a(a, b):
            return True, a
        if self.is_a(b, a):
            return True, b
        return False, None

    def join(self, a: str | None, b: str | None) -> str | None:
        """The most specific type both ``a`` and ``b`` are (None: any object)."""
        t = a
        for _ in range(1000):  # bounded, like is_subtype
            if t is None or self.is_a(b, t):
                return t
            t = self.type_parents.get(t)
        return None


def domain_signature(domain_path: str | Path) -> Signature:
    """The signature of a PDDL domain, read by vgp's reader (``either`` argument types
    are untyped here: the rules' checks take any object there)."""
    from vgp.gps.from_pddl import read_domain_file, task_from_pddl

    domain = read_domain_file(domain_path)
    task = task_from_pddl(domain)

    def type_name(t: str | tuple[str, ...]) -> str | None:
        return None if isinstance(t, tuple) or (t == "object" and t not in task.type_parents) \
            else t

    predicates = {n: tuple(type_name(t) for t in args) for n, args in domain.predicates.items()}
    functions = {n: tuple(type_name(t) for t in args) for n, args in domain.functions.items()
                 if n != "total-cost"}
    constants: dict[str, str | None] = {o: type_name(t) for o, t in domain.constants.items()}
    return Signature(domain.name, task.type_parents, predicates, functions,
                     {op.name: op for op in task.operators}, constants)


@dataclass
class _Derived:
    name: str
    params: list[tuple[str, str | None, Pos]]
    body: Node
    numeric: bool
    pos: Pos


@dataclass
class _Ctx:
    """Where a term is compiled: visible variables and whether new ones bind existentially."""

    scope: MutableMapping[str, Term]
    rule_scope: MutableMapping[str, Term] | None  # new variables go here when not None
    what: str  # for messages: where an unbound variable was met

    def child(self, names: Mapping[str, Term]) -> _Ctx:
        return _Ctx(ChainMap(dict(names), self.scope), self.rule_scope, self.what)


class _Compiler:
    def __init__(self, sig: Signature, path: Path | None) -> None:
        self.sig = sig
        self.path = path
        self.var_types: dict[str, str | None] = {}
        self.var_where: dict[str, tuple[Pos, str | None]] = {}
        self.derived: dict[str, _Derived] = {}
        self.counter = 0

    # ------------------------------------------------------------ helpers

    def error(self, message: str, where: Node | Pos) -> InputError:
        pos = where if isinstance(where, Pos) else where.pos
        return InputError(message, self.path, pos.line, pos.col)

    def never(self, message: str, where: Node | Pos) -> NeverFires:
        pos = where if isinstance(where, Pos) else where.pos
        return NeverFires(message, self.path, pos.line, pos.col)

    def fresh(self, src: str, t: str | None, pos: Pos) -> str:
        self.counter += 1
        name = f"{src}#{self.counter}"
        self.var_types[name] = t
        self.var_where[name] = (pos, t)
        return name

    def type_text(self, t: str | None) -> str:
        return "an object" if t is None else f"a {t}"

    def constrain(self, term: Term, t: str | None, pos: Pos, role: str) -> None:
        """Narrow ``term``'s type by a use of type ``t``; incompatible uses can never match."""
        if t is None:
            return
        if not ast.is_var(term):
            have = self.sig.constants.get(term)
            if not self.sig.is_a(have, t):
                raise self.never(
                    f"'{term}' is {self.type_text(have)}, but {role} takes {self.type_text(t)}: "
                    "the rule can never fire", pos)
            return
        cur = self.var_types.get(term)
        ok, narrowed = self.sig.meet(cur, t)
        if not ok:
            first, _ = self.var_where[term]
            raise self.never(
                f"{ast.source_name(term)} is {self.type_text(cur)} (from {first.line}:{first.col})"
                f" but {role} takes {self.type_text(t)}: the rule can never fire", pos)
        if narrowed != cur:
            self.var_types[term] = narrowed
            self.var_where[term] = (pos, narrowed)

    def known(self, names: Mapping[str, object] | list[str]) -> str:
        return ", ".join(sorted(names)) or "none"

    def args_of(self, node: SList, arity: int, what: str) -> tuple[Node, ...]:
        args = node.items[1:]
        if len(args) != arity:
            raise self.error(f"{what} takes {arity} argument{'s' if arity != 1 else ''}, "
                             f"got {len(args)}", node)
        return args

    def term(self, node: Node, ctx: _Ctx, t: str | None, role: str) -> Term:
        if not isinstance(node, Sym):
            raise self.error(f"expected a variable or an object, got {describe(node)}", node)
        text = node.text
        if text.startswith("?"):
            if len(text) < 2:
                raise self.error("a variable needs a name after '?'", node)
            term = ctx.scope.get(text)
            if term is None:
                if ctx.rule_scope is None:
                    raise self.error(f"unbound variable {text} in {ctx.what}", node)
                term = ctx.rule_scope[text] = self.fresh(text, None, node.pos)
        else:
            if text not in self.sig.constants:
                raise self.error(
                    f"unknown object '{text}' (variables start with '?'; domain constants: "
                    f"{self.known(self.sig.constants)})", node)
            term = text
        self.constrain(term, t, node.pos, role)
        return term

    def typed_vars(self, node: Node) -> list[tuple[str, str | None, Pos]]:
        """A PDDL typed variable list: ``(?x ?y - cell ?l - letter)``."""
        if not isinstance(node, SList) or not node.items:
            raise self.error("expected a variable list like (?x - type)", node)
        out: list[tuple[str, str | None, Pos]] = []
        pending: list[Sym] = []
        items = list(node.items)
        i = 0
        while i < len(items):
            it = items[i]
            if isinstance(it, Sym) and it.text == "-":
                if not pending or i + 1 >= len(items) or not isinstance(items[i + 1], Sym):
                    raise self.error("'-' must stand between variables and a type name", it)
                tnode = items[i + 1]
                assert isinstance(tnode, Sym)
                t = self.type_name(tnode)
                out.extend((v.text, t, v.pos) for v in pending)
                pending = []
                i += 2
                continue
            if not isinstance(it, Sym) or not it.text.startswith("?") or len(it.text) < 2:
                raise self.error(f"expected a variable, got {describe(it)}", it)
            pending.append(it)
            i += 1
        out.extend((v.text, None, v.pos) for v in pending)
        seen: set[str] = set()
        for (v, _, p) in out:
            if v in seen:
                raise self.error(f"variable {v} is declared twice", p)
            seen.add(v)
        return out

    def type_name(self, node: Sym) -> str | None:
        if node.text == "object":
            return None
        if node.text not in self.sig.type_parents:
            raise self.error(f"unknown type '{node.text}' (types: "
                             f"{self.known(self.sig.type_parents)})", node)
        return node.text

    # ------------------------------------------------------------ formulas

    def formula(self, node: Node, ctx: _Ctx) -> ast.Formula:
        if isinstance(node, Sym) and node.text in ("true", "false"):
            return ast.Truth(node.text == "true")
        if not isinstance(node, SList):
            raise self.error(f"expected a formula in parentheses, got {describe(node)}", node)
        head = node.head()
        if head is None:
            raise self.error("expected a predicate or a connective at the head of the list",
                             node)
        args = node.items[1:]
        if head == "and":
            return mk_and(tuple(self.formula(a, ctx) for a in args))
        if head == "or":
            return mk_or(self.branches(args, ctx))
        if head == "not":
            (inner,) = self.args_of(node, 1, "not")
            return negate(self.formula(inner, ctx))
        if head == "imply":
            a, b = self.args_of(node, 2, "imply")
            return mk_or((negate(self.formula(a, ctx)), self.formula(b, ctx)))
        if head in ("exists", "forall"):
            vnode, body = self.args_of(node, 2, head)
            names, qctx = self.bind(vnode, ctx)
            f = self.formula(body, qctx)
            variables = tuple(names.values())
            if head == "exists":
                return mk_exists(variables, f)
            return negate(mk_exists(variables, negate(f)))
        if head in COMPARISONS:
            return self.comparison(node, head, ctx)
        kinds = {k.value: k for k in GoalKind}
        if head in kinds:
            (g,) = self.args_of(node, 1, head)
            pred, terms, positive = self.goal_pattern(g, ctx, head)
            return ast.GoalRef(kinds[head], pred, terms, positive, vars_of(terms))
        if head in self.derived:
            d = self.derived[head]
            if d.numeric:
                raise self.error(f"'{head}' is a numeric definition: compare it, e.g. "
                                 f"(< ({head} ...) 10)", node)
            sub = self.expand(d, node, ctx)
            f = self.formula(d.body, sub)
            return f
        if head in self.sig.predicates:
            pred = head
            types = self.sig.predicates[pred]
            nodes = self.args_of(node, len(types), f"predicate '{pred}'")
            terms = tuple(self.term(n, ctx, t, f"'{pred}' argument {i + 1}")
                          for i, (n, t) in enumerate(zip(nodes, types, strict=True)))
            return ast.Atom(pred, terms, pred in self.sig.statics, vars_of(terms))
        if head in self.sig.functions:
            raise self.error(f"'{head}' is a function, not a predicate: compare it, e.g. "
                             f"(< ({head} ...) 100)", node)
        if head in self.sig.operators:
            raise self.error(f"'{head}' is an operator, not a predicate", node)
        raise self.error(f"unknown predicate '{head}' (predicates: "
                         f"{self.known(list(self.sig.predicates) + list(self.derived))})", node)

    def branches(self, args: tuple[Node, ...], ctx: _Ctx) -> tuple[ast.Formula, ...]:
        """The disjuncts of an ``or``, each typed on its own: a variable that one branch uses
        as a small container and another as a large one is a container, not a contradiction."""
        before = dict(self.var_types), dict(self.var_where)
        scope = dict(ctx.rule_scope) if ctx.rule_scope is not None else None
        seen: list[tuple[dict[str, str | None], dict[str, tuple[Pos, str | None]]]] = []
        parts: list[ast.Formula] = []
        impossible: NeverFires | None = None
        for a in args:
            self.var_types, self.var_where = dict(before[0]), dict(before[1])
            try:
                parts.append(self.formula(a, ctx))
            except NeverFires as e:  # this branch can never hold; the others may
                impossible = impossible or e
                if ctx.rule_scope is not None and scope is not None:
                    for v in set(ctx.rule_scope) - set(scope):
                        del ctx.rule_scope[v]
                continue
            seen.append((self.var_types, self.var_where))
        if not seen:
            self.var_types, self.var_where = before
            if impossible is not None:
                raise impossible
            return ()
        # Each variable ends at the most specific type that all branches allow (their join).
        self.var_types, self.var_where = dict(seen[0][0]), dict(seen[0][1])
        for types, where in seen[1:]:
            # Only what differs: a variable of the same type in both needs no join (the
            # table holds every variable of the file so far: hundreds in port.rules).
            for v, t in types.items() - self.var_types.items():
                cur = self.var_types.get(v, t)
                joined = self.sig.join(cur, t)
                if v not in self.var_types or joined != cur:
                    self.var_types[v] = joined
                    self.var_where[v] = before[1].get(v, where[v])
        return tuple(parts)

    def bind(self, vnode: Node, ctx: _Ctx) -> tuple[dict[str, Term], _Ctx]:
        names = {v: self.fresh(v, t, p) for v, t, p in self.typed_vars(vnode)}
        return names, ctx.child(names)

    def comparison(self, node: SList, op: str, ctx: _Ctx) -> ast.Formula:
        a, b = self.args_of(node, 2, f"'{op}'")
        obj_a, obj_b = isinstance(a, Sym), isinstance(b, Sym)
        if obj_a or obj_b:
            if op not in ("=", "!="):
                raise self.error(f"'{op}' compares numbers; {describe(a if obj_a else b)} is "
                                 "an object", a if obj_a else b)
            if not (obj_a and obj_b):
                raise self.error("cannot compare an object with a number", node)
            ta = self.term(a, ctx, None, "'='")
            tb = self.term(b, ctx, None, "'='")
            type_a = self.var_types.get(ta) if ast.is_var(ta) else self.sig.constants.get(ta)
            self.constrain(tb, type_a, b.pos, f"'{op}' with {describe(a)}")
            same = ast.Same(ta, tb, vars_of((ta, tb)))
            return same if op == "=" else ast.Not(same, same.fv)
        ea, eb = self.expr(a, ctx), self.expr(b, ctx)
        return ast.Compare(op, ea, eb, ea.fv | eb.fv)

    def goal_pattern(self, node: Node, ctx: _Ctx, what: str) -> tuple[str, tuple[Term, ...], bool]:
        positive = True
        inner = node
        if isinstance(node, SList) and node.head() == "not":
            (inner,) = self.args_of(node, 1, "not")
            positive = False
        if not isinstance(inner, SList) or inner.head() is None:
            raise self.error(f"{what} takes a goal atom like (p ?x) or (not (p ?x))", node)
        pred = inner.head()
        assert pred is not None
        if pred not in self.sig.predicates:
            hint = " (derived definitions are not goals)" if pred in self.derived else ""
            raise self.error(f"unknown predicate '{pred}'{hint} (predicates: "
                             f"{self.known(self.sig.predicates)})", inner)
        types = self.sig.predicates[pred]
        nodes = self.args_of(inner, len(types), f"predicate '{pred}'")
        terms = tuple(self.term(n, ctx, t, f"'{pred}' argument {i + 1}")
                      for i, (n, t) in enumerate(zip(nodes, types, strict=True)))
        return pred, terms, positive

    def expand(self, d: _Derived, node: SList, ctx: _Ctx) -> _Ctx:
        """The scope in which a derived body is compiled for one use: parameters -> arguments."""
        nodes = self.args_of(node, len(d.params), f"'{d.name}'")
        names: dict[str, Term] = {}
        for i, (n, (v, t, _)) in enumerate(zip(nodes, d.params, strict=True)):
            names[v] = self.term(n, ctx, t, f"'{d.name}' argument {i + 1}")
        return _Ctx(dict(names), None, f"the definition of '{d.name}'")

    # ------------------------------------------------------------ expressions

    def expr(self, node: Node, ctx: _Ctx) -> ast.Expr:
        if isinstance(node, Num):
            return ast.Number(node.value)
        if isinstance(node, Sym):
            if node.text.startswith("?"):
                raise self.error(f"{node.text} is an object, not a number", node)
            raise self.error(f"expected a number or a numeric expression, got '{node.text}'",
                             node)
        if not isinstance(node, SList) or node.head() is None:
            raise self.error(f"expected a numeric expression, got {describe(node)}", node)
        head = node.head()
        assert head is not None
        args = node.items[1:]
        if head in ("+", "*"):
            if not args:
                raise self.error(f"'{head}' needs at least one argument", node)
            parts = tuple(self.expr(a, ctx) for a in args)
            return ast.Arith(head, parts, union(p.fv for p in parts))
        if head == "-":
            if len(args) not in (1, 2):
                raise self.error("'-' takes one or two arguments", node)
            parts = tuple(self.expr(a, ctx) for a in args)
            return ast.Arith("-", parts, union(p.fv for p in parts))
        if head in ("/", "abs"):
            parts = tuple(self.expr(a, ctx)
                          for a in self.args_of(node, 2 if head == "/" else 1, f"'{head}'"))
            return ast.Arith(head, parts, union(p.fv for p in parts))
        if head == "if":
            c, a, b = self.args_of(node, 3, "'if'")
            cond, then, other = self.formula(c, ctx), self.expr(a, ctx), self.expr(b, ctx)
            return ast.IfExpr(cond, then, other, cond.fv | then.fv | other.fv)
        if head in ("minimum", "maximum", "sum", "count"):
            n = 2 if head == "count" else 3
            parts_n = self.args_of(node, n, f"'{head}'")
            names, inner = self.bind(parts_n[0], ctx)
            cond = self.formula(parts_n[1], inner)
            e = self.expr(parts_n[2], inner) if n == 3 else None
            variables = tuple(names.values())
            fv = (cond.fv | (e.fv if e is not None else frozenset())) - frozenset(variables)
            return ast.Aggregate(head, variables, cond, e, fv)
        if head in self.derived:
            d = self.derived[head]
            if not d.numeric:
                raise self.error(f"'{head}' is a formula definition, not a number", node)
            return self.expr(d.body, self.expand(d, node, ctx))
        if head in self.sig.functions:
            types = self.sig.functions[head]
            nodes = self.args_of(node, len(types), f"function '{head}'")
            terms = tuple(self.term(n2, ctx, t, f"'{head}' argument {i + 1}")
                          for i, (n2, t) in enumerate(zip(nodes, types, strict=True)))
            return ast.Func(head, terms, vars_of(terms))
        if head in self.sig.predicates or head in FORMULA_HEADS:
            raise self.error(f"'{head}' is a formula, not a number (use (if F 1 0) to count "
                             "it)", node)
        raise self.error(f"unknown function '{head}' (functions: "
                         f"{self.known(list(self.sig.functions) + list(self.derived))})", node)

    def is_numeric(self, node: Node) -> bool:
        if isinstance(node, Num):
            return True
        if isinstance(node, SList):
            head = node.head()
            if head in NUMERIC_HEADS or head in self.sig.functions:
                return True
            d = self.derived.get(head or "")
            return d is not None and d.numeric
        return False

    # ------------------------------------------------------------ top level

    def define_derived(self, node: SList) -> None:
        if len(node.items) != 3:
            raise self.error("expected (:derived (name ?x - type ...) body)", node)
        sig_node, body = node.items[1], node.items[2]
        if not isinstance(sig_node, SList) or not isinstance(sig_node.head(), str):
            raise self.error("expected (name ?x - type ...) after :derived", sig_node)
        name = sig_node.head()
        assert name is not None
        head_node = sig_node.items[0]
        if (name in RESERVED or name.startswith((":", "?")) or name in self.sig.predicates
                or name in self.sig.functions or name in self.sig.operators):
            raise self.error(f"'{name}' is already a name of the domain or the rule language",
                             head_node)
        if name in self.derived:
            raise self.error(f"'{name}' is defined twice", head_node)
        params = (self.typed_vars(SList(sig_node.items[1:], sig_node.pos))
                  if len(sig_node.items) > 1 else [])
        d = _Derived(name, params, body, self.is_numeric(body), node.pos)
        # Check the body once, with fresh parameters, so mistakes point into the definition.
        scope: dict[str, Term] = {v: self.fresh(v, t, p) for v, t, p in params}
        ctx = _Ctx(scope, None, f"the definition of '{name}'")
        if d.numeric:
            self.expr(body, ctx)
        else:
            self.formula(body, ctx)
        self.derived[name] = d

    def rule(self, node: SList) -> Rule:
        if (len(node.items) < 2 or not isinstance(node.items[1], Sym)
                or node.items[1].text.startswith((":", "?"))):
            raise self.error("expected (:rule NAME :choice ... )", node)
        name = node.items[1].text
        fields: dict[str, Node] = {}
        items = node.items[2:]
        if len(items) % 2:
            last = items[-1]
            raise self.error(f"{describe(last)} has no value", last)
        for key, value in zip(items[::2], items[1::2], strict=True):
            if not isinstance(key, Sym) or not key.text.startswith(":"):
                raise self.error(f"expected a field keyword ({', '.join(FIELDS)}), got "
                                 f"{describe(key)}", key)
            if key.text not in FIELDS:
                raise self.error(f"unknown field {key.text} (fields: {', '.join(FIELDS)})", key)
            if key.text in fields:
                raise self.error(f"{key.text} is given twice", key)
            fields[key.text] = value
        if ":choice" not in fields:
            raise self.error(f"rule {name} has no :choice (goal, operator, bindings or apply)",
                             node)
        cnode = fields[":choice"]
        kinds = {c.value: c for c in Choice}
        if not isinstance(cnode, Sym) or cnode.text not in kinds:
            raise self.error(f"unknown choice kind {describe(cnode)} (goal, operator, bindings "
                             "or apply)", cnode)
        choice = kinds[cnode.text]
        actions = [k for k in (":select", ":reject", ":prefer") if k in fields]
        if len(actions) != 1:
            raise self.error(f"rule {name} needs exactly one of :select, :reject, :prefer"
                             + (f" (has {', '.join(actions)})" if actions else ""), node)
        action = ast.Action(actions[0][1:])
        if ":candidate" not in fields:
            raise self.error(f"rule {name} has no :candidate pattern", node)
        rule_scope: dict[str, Term] = {}
        pctx = _Ctx(rule_scope, rule_scope, ":candidate")
        candidate = self.candidate(choice, fields[":candidate"], pctx)
        goal: Pattern | None = None
        if ":goal" in fields:
            gctx = _Ctx(rule_scope, rule_scope, ":goal")
            pred, terms, positive = self.goal_pattern(fields[":goal"], gctx, ":goal")
            goal = Pattern(pred, terms, positive)
            self.check_goal(choice, candidate, goal, fields[":goal"])
        cond = None
        if ":if" in fields:
            cond = self.formula(fields[":if"], _Ctx(rule_scope, rule_scope, ":if"))
        anode = fields[actions[0]]
        actx = _Ctx(rule_scope, None, f"{actions[0]} (bind it in :candidate, :goal or :if, or "
                                      "quantify it)")
        test: ast.Formula | None = None
        keys: tuple[ast.Expr, ...] = ()
        maximize = False
        if isinstance(anode, SList) and anode.head() in ("min", "max"):
            if action is ast.Action.REJECT or choice is Choice.APPLY:
                raise self.error(
                    "apply rules select (apply now) or reject (defer) with a formula"
                    if choice is Choice.APPLY else ":reject takes a formula, not (min ...)",
                    anode)
            if len(anode.items) < 2:
                raise self.error(f"({anode.head()} E ...) needs at least one expression", anode)
            keys = tuple(self.expr(e, actx) for e in anode.items[1:])
            maximize = anode.head() == "max"
        else:
            if choice is Choice.APPLY and action is ast.Action.PREFER:
                raise self.error("apply rules select (apply now) or reject (defer); there is "
                                 "nothing to order", fields[":prefer"])
            test = self.formula(anode, actx)
        doc = ""
        if ":doc" in fields:
            dnode = fields[":doc"]
            if not isinstance(dnode, Str):
                raise self.error(":doc takes a string", dnode)
            doc = dnode.value
        return Rule(name, choice, action, candidate, goal, cond, test, keys, maximize, doc,
                    self.path, node.pos)

    def candidate(self, choice: Choice, node: Node, ctx: _Ctx) -> Pattern:
        if choice is Choice.OPERATOR:
            if not isinstance(node, Sym) or node.text not in self.sig.operators:
                raise self.error(f"operator choices take an operator name as candidate "
                                 f"(operators: {self.known(self.sig.operators)}), got "
                                 f"{describe(node)}", node)
            return Pattern(node.text)
        if choice is Choice.GOAL:
            pred, terms, positive = self.goal_pattern(node, ctx, ":candidate")
            if pred in self.sig.statics:
                raise self.error(f"'{pred}' is static (no operator changes it): it is never a "
                                 "goal, so the rule can never fire", node)
            return Pattern(pred, terms, positive)
        if not isinstance(node, SList) or node.head() not in self.sig.operators:
            raise self.error(f"{choice.value} choices take (OPERATOR ?param ...) as candidate "
                             f"(operators: {self.known(self.sig.operators)}), got "
                             f"{describe(node)}", node)
        opname = node.head()
        assert opname is not None
        op = self.sig.operators[opname]
        nodes = self.args_of(node, len(op.params), f"operator '{opname}'")
        terms = tuple(self.term(n, ctx, t, f"'{opname}' parameter {v}")
                      for n, (v, t) in zip(nodes, op.params, strict=True))
        return Pattern(opname, terms)

    def check_goal(self, choice: Choice, cand: Pattern, goal: Pattern, node: Node) -> None:
        """Reject a :goal that no candidate of the rule could ever be decided for."""
        sign = "" if goal.positive else "(not ...) of "
        if choice is Choice.GOAL:
            # The parent goal: some operator achieving it must need the candidate.
            for op in self.sig.operators.values():
                effects = op.add if goal.positive else op.delete
                needs = op.pre if cand.positive else op.neg
                if any(e[0] == goal.name for e in effects) and any(
                        p[0] == cand.name for p in needs):
                    return
            raise self.error(
                f"no operator achieving {sign}'{goal.name}' needs "
                f"{'' if cand.positive else 'the absence of '}'{cand.name}': the rule can "
                "never fire", node)
        op = self.sig.operators[cand.name]
        matching = [e for e in (op.add if goal.positive else op.delete) if e[0] == goal.name]
        verb = "adds" if goal.positive else "deletes"
        if not matching:
            raise self.error(f"operator '{op.name}' never {verb} '{goal.name}': the rule can "
                             "never fire", node)
        if choice is Choice.OPERATOR:
            return
        by_param = dict(zip(op.variables, cand.args, strict=True))
        for e in matching:
            if _unifiable([(by_param.get(t, t), g) for t, g in zip(e[1:], goal.args,
                                                                    strict=True)]):
                return
        raise self.error(f"no effect of '{op.name}' matches this :goal with the candidate's "
                         "parameters: the rule can never fire", node)

    def file(self, nodes: list[Node]) -> RuleSet:
        if not nodes:
            raise InputError("empty rule file: expected (define (control-rules DOMAIN) ...)",
                             self.path)
        if len(nodes) > 1:
            raise self.error("text after the closing ')' of define", nodes[1])
        top = nodes[0]
        if not isinstance(top, SList) or top.head() != "define" or len(top.items) < 2:
            raise self.error("expected (define (control-rules DOMAIN) ...)", top)
        header = top.items[1]
        if (not isinstance(header, SList) or header.head() != "control-rules"
                or len(header.items) != 2 or not isinstance(header.items[1], Sym)):
            raise self.error("expected (control-rules DOMAIN) after define", header)
        dname = header.items[1]
        assert isinstance(dname, Sym)
        if dname.text != self.sig.name:
            raise self.error(f"these rules are for domain '{dname.text}', but the domain is "
                             f"'{self.sig.name}'", dname)
        rules: list[Rule] = []
        seen: dict[str, Pos] = {}
        lower: tuple[ast.Expr, Pos] | None = None
        for item in top.items[2:]:
            head = item.head() if isinstance(item, SList) else None
            if head == ":lower-bound":
                assert isinstance(item, SList)
                if lower is not None:
                    raise self.error(f"a second (:lower-bound ...) (the first at "
                                     f"{lower[1].line}:{lower[1].col})", item)
                if len(item.items) != 2:
                    raise self.error("expected (:lower-bound EXPR)", item)
                lower = (self.expr(item.items[1], _Ctx({}, None, "the lower bound")), item.pos)
            elif head == ":derived":
                assert isinstance(item, SList)
                self.define_derived(item)
            elif head == ":rule":
                assert isinstance(item, SList)
                r = self.rule(item)
                if r.name in seen:
                    first = seen[r.name]
                    raise self.error(f"rule {r.name} is defined twice (first at "
                                     f"{first.line}:{first.col})", item.items[1])
                seen[r.name] = item.pos
                rules.append(r)
            else:
                raise self.error(f"expected (:rule ...), (:derived ...) or (:lower-bound ...), "
                                 f"got {describe(item)}", item)
        return RuleSet(self.sig.name, rules, self.var_types, self.path,
                       lower[0] if lower is not None else None)


def _unifiable(pairs: list[tuple[Term, Term]]) -> bool:
    """Whether the term equations have a solution (variables are unknowns)."""
    parent: dict[Term, Term] = {}

    def find(t: Term) -> Term:
        while parent.get(t, t) != t:
            t = parent[t]
        return t

    for a, b in pairs:
        ra, rb = find(a), find(b)
        if ra == rb:
            continue
        if ast.is_var(ra):
            parent[ra] = rb
        elif ast.is_var(rb):
            parent[rb] = ra
        else:
            return False
    return True


# ---------------------------------------------------------------- constructors


def union(parts: Iterable[frozenset[str]]) -> frozenset[str]:
    out: frozenset[str] = frozenset()
    for p in parts:
        out |= p
    return out


def vars_of(terms: tuple[Term, ...]) -> frozenset[str]:
    return frozenset(t for t in terms if ast.is_var(t))


def mk_and(parts: tuple[ast.Formula, ...]) -> ast.Formula:
    flat: list[ast.Formula] = []
    for p in parts:
        if isinstance(p, ast.And):
            flat.extend(p.args)
        elif isinstance(p, ast.Truth):
            if not p.value:
                return p
        else:
            flat.append(p)
    if not flat:
        return ast.Truth(True)
    if len(flat) == 1:
        return flat[0]
    return ast.And(tuple(flat), union(f.fv for f in flat))


def mk_or(parts: tuple[ast.Formula, ...]) -> ast.Formula:
    flat: list[ast.Formula] = []
    for p in parts:
        if isinstance(p, ast.Or):
            flat.extend(p.args)
        elif isinstance(p, ast.Truth):
            if p.value:
                return p
        else:
            flat.append(p)
    if not flat:
        return ast.Truth(False)
    if len(flat) == 1:
        return flat[0]
    return ast.Or(tuple(flat), union(f.fv for f in flat))


def mk_exists(variables: tuple[str, ...], body: ast.Formula) -> ast.Formula:
    if isinstance(body, ast.Truth):
        return body
    return ast.Exists(variables, body, body.fv - frozenset(variables))


def negate(f: ast.Formula) -> ast.Formula:
    """¬f, pushed through connectives so that quantified bodies stay joinable conjunctions."""
    if isinstance(f, ast.Truth):
        return ast.Truth(not f.value)
    if isinstance(f, ast.Not):
        return f.arg
    if isinstance(f, ast.Or):
        return mk_and(tuple(negate(a) for a in f.args))
    if isinstance(f, ast.And):
        return mk_or(tuple(negate(a) for a in f.args))
    return ast.Not(f, f.fv)


def load_rules_text(text: str, sig: Signature, path: str | Path | None = None) -> RuleSet:
    """Rules from ``text`` (``path`` only names it in messages)."""
    p = Path(path) if path is not None else None
    return _Compiler(sig, p).file(read(text, p))


def load_rules(path: str | Path, domain_path: str | Path) -> RuleSet:
    """Read and check the rule file ``path`` against the PDDL domain ``domain_path`` (what
    an earlier run read of the same texts comes from the cache: :mod:`vgp.rules.cache`)."""
    from vgp.pddl import read_pddl
    from vgp.rules.cache import cached_rules

    p = Path(path)
    text = read_text(p)
    domain_text, _ = read_pddl(Path(domain_path), "domain")

    def build() -> RuleSet:
        return _Compiler(domain_signature(domain_path), p).file(read(text, p))

    return cached_rules([str(p).encode(), text.encode(), domain_text.encode()], build)


