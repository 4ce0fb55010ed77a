"""vgp's own reader of the PDDL subset it plans: STRIPS with typing (``either`` included),
negative preconditions, equality, constants and action costs (``:action-costs``: a constant
or a static function term per action, ``(:metric minimize (total-cost))``).

It exists for start-up: unified-planning's reader imports its engine factory and configuration
machinery (about 3 s here) before reading a byte, and reads a domain in 1.5-2.4 s; this one
reads the shipped domains in milliseconds. Every error is one located ``InputError``; what
lies outside the subset (``or``, ``forall``, conditional effects, derived predicates, ...) is
refused by name, at its place. Names are lower-cased, as unified-planning's reader does, so
both readers give the same task (tests/test_pddl_reader.py checks that on every shipped and
benchmark file).

``(either t1 t2 ...)`` as a parameter's type compiles to a fresh supertype: the parameter
takes any object, constrained by a static precondition on the fresh type's membership
predicate ``(either t1 t2)``, true of every object of a member type (a name no PDDL text can
use: it has spaces). As a predicate's or function's argument type it is the union of its
members for the argument checks.
"""

from __future__ import annotations

import bisect
import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from vgp.errors import InputError

# The words of every refusal of PDDL the engine does not plan with (Fast Downward may)
OUTSIDE_SUBSET = "outside the PDDL subset vgp plans"

TypeRef = str | tuple[str, ...]  # a type name, or the members of an (either ...)
# The type term_type gives a name of an action that the problem must declare as an object
# (no type is called so: names have no parentheses)
PROBLEM_NAME = "(an object of the problem)"
Pattern = tuple[str, ...]  # (predicate, term, ...); variables start with '?'


@dataclass(frozen=True)
class Node:
    """An s-expression: an atom (``items`` None) or a list, with where it starts."""

    text: str
    items: tuple[Node, ...] | None
    line: int
    col: int

    @property
    def is_list(self) -> bool:
        return self.items is not None

    @property
    def kids(self) -> tuple[Node, ...]:
        return self.items or ()

    @property
    def head(self) -> str:
        """The lower-cased first atom of a list ("" if none)."""
        if self.items and self.items[0].items is None:
            return self.items[0].text
        return ""

    def show(self) -> str:
        if self.items is None:
            return self.text
        return "(" + " ".join(k.show() for k in self.items) + ")"


@dataclass
class ActionSchema:
    name: str
    params: tuple[tuple[str, str | None], ...]  # (?var, type or None for any object)
    pre: tuple[Pattern, ...]
    neg: tuple[Pattern, ...]
    eq: tuple[tuple[str, str], ...]
    neq: tuple[tuple[str, str], ...]
    add: tuple[Pattern, ...]
    delete: tuple[Pattern, ...]
    cost: float | Pattern | None  # None: no (increase (total-cost) ...)


@dataclass
class Domain:
    name: str
    type_parents: dict[str, str | None]
    constants: dict[str, str]
    predicates: dict[str, tuple[TypeRef, ...]]
    functions: dict[str, tuple[TypeRef, ...]]
    actions: list[ActionSchema]
    eithers: dict[str, tuple[str, ...]] = field(default_factory=dict)  # fresh predicate -> types
    # Names an action uses that are neither its parameters nor constants (tyreworld's
    # `wrench`): objects the problem must declare, checked there. (name node, the type the
    # atom wants there, where)
    problem_names: list[tuple[Node, TypeRef, str]] = field(default_factory=list)

    @property
    def increases_cost(self) -> bool:
        return any(a.cost is not None for a in self.actions)

    def is_a(self, t: str | None, ancestor: str) -> bool:
        for _ in range(len(self.type_parents) + 2):
            if t is None:
                return ancestor == "object"
            if t == ancestor:
                return True
            t = self.type_parents.get(t)
        return False

    def fits(self, t: str | None, want: TypeRef) -> bool:
        """Whether a term of type ``t`` (None: untyped, any object) may stand where ``want``."""
        members = want if isinstance(want, tuple) else (want,)
        return (t is None and "object" in members) or any(self.is_a(t, m) for m in members)


@dataclass
class ProblemFile:
    name: str
    domain_name: str
    objects: dict[str, str]  # constants first, then the problem's objects
    init: list[Pattern]
    functions: dict[tuple[str, tuple[str, ...]], float]
    goal: list[Pattern]
    goal_neg: list[Pattern]
    minimize_cost: bool


# ---- s-expressions ---------------------------------------------------------------------------

_TOKEN = re.compile(r"[()]|[^\s()]+")


def _code(text: str) -> str:
    return re.sub(r";[^\n]*", lambda m: " " * len(m[0]), text)


def parse_sexp(text: str, path: Path) -> tuple[Node, InputError | None]:
    """The first top-level list of ``text``; an unclosed list is closed at the end of the file
    and the error returned beside it, so that a structural error met first (a section inside
    another, the usual effect of a missing ')') is the one reported."""
    starts = [0] + [m.end() for m in re.finditer("\n", text)]

    def where(index: int) -> tuple[int, int]:
        line = bisect.bisect_right(starts, index)
        return line, index - starts[line - 1] + 1

    stack: list[tuple[int, int, list[Node]]] = []
    top: Node | None = None
    for m in _TOKEN.finditer(_code(text)):
        tok = m[0]
        if top is not None:
            raise InputError(f"unexpected text after the definition: '{tok}'", path,
                             *where(m.start()))
        if tok == "(":
            stack.append((*where(m.start()), []))
        elif tok == ")":
            if not stack:
                raise InputError("unexpected ')'", path, *where(m.start()))
            line, col, items = stack.pop()
            node = Node("", tuple(items), line, col)
            if stack:
                stack[-1][2].append(node)
            else:
                top = node
        else:
            if not stack:
                raise InputError(f"expected '(', found '{tok}'", path, *where(m.start()))
            stack[-1][2].append(Node(tok.lower(), None, *where(m.start())))
    if top is not None:
        return top, None
    if not stack:
        raise InputError("empty PDDL file", path, 1, 1)
    unclosed = InputError(f"Expected ')': the '(' at line {stack[-1][0]}, col {stack[-1][1]} "
                          "is never closed", path, *where(len(text)))
    while len(stack) > 1:
        line, col, items = stack.pop()
        stack[-1][2].append(Node("", tuple(items), line, col))
    line, col, items = stack[0]
    return Node("", tuple(items), line, col), unclosed


# ---- the reader ------------------------------------------------------------------------------


class _Reader:
    def __init__(self, path: Path) -> None:
        self.path = path
        self.in_problem = False

    def error(self, node: Node, message: str) -> InputError:
        return InputError(message, self.path, node.line, node.col)

    def atom(self, node: Node, what: str) -> str:
        if node.is_list:
            raise self.error(node, f"expected {what}, found '{_short(node)}'")
        return node.text

    def define(self, top: Node, kind: str) -> tuple[str, tuple[Node, ...]]:
        """The name a ``(define (KIND NAME) sections...)`` declares, and its sections."""
        kids = top.kids
        if top.head != "define" or len(kids) < 2 or kids[1].head != kind \
                or len(kids[1].kids) != 2:
            raise self.error(top, f"expected '(define ({kind} NAME) ...)'")
        sections = kids[2:]
        for s in sections:
            if not s.is_list or not s.head.startswith(":"):
                raise self.error(s, f"expected a section such as '(:{_KINDS[kind]} ...)', "
                                 f"found '{_short(s)}'")
        return self.atom(kids[1].kids[1], "a name"), sections

    def no_sections_inside(self, nodes: Sequence[Node]) -> None:
        """A section met inside another: the previous one lacks its ')'."""
        for n in nodes:
            if n.is_list and n.head.startswith(":"):
                raise self.error(n, f"Expected ')' before '({n.head}': a section cannot be "
                                 "inside another")

    def typed_list(self, nodes: Sequence[Node], what: str) -> list[tuple[Node, Node | None]]:
        """``a b - t c`` as (name node, type node or None)."""
        out: list[tuple[Node, Node | None]] = []
        pending: list[Node] = []
        i = 0
        while i < len(nodes):
            n = nodes[i]
            if not n.is_list and n.text == "-":
                if i + 1 >= len(nodes):
                    raise self.error(n, f"'-' without a type after it in the {what}")
                if not pending:
                    raise self.error(n, f"'-' with nothing before it in the {what}")
                out += [(p, nodes[i + 1]) for p in pending]
                pending = []
                i += 2
                continue
            self.atom(n, f"a name in the {what}")
            if n.text.startswith("-") and len(n.text) > 1 and pending:
                # '?c -compressor' (IPC fridge): no name starts with '-', so it is '- TYPE'
                out += [(p, Node(n.text[1:], None, n.line, n.col + 1)) for p in pending]
                pending = []
                i += 1
                continue
            pending.append(n)
            i += 1
        out += [(p, None) for p in pending]
        return out


_KINDS = {"domain": "action", "problem": "init"}
_UNSUPPORTED = {"or", "imply", "exists", "forall", "when", "either", "preference",
                "assign", "scale-up", "scale-down", "decrease", "<", ">", "<=", ">="}


def _short(node: Node, limit: int = 60) -> str:
    text = node.show()
    return text if len(text) <= limit else text[: limit - 3] + "..."


class _DomainReader(_Reader):
    def read(self, text: str) -> Domain:
        top, unclosed = parse_sexp(text, self.path)
        name, sections = self.define(top, "domain")
        self.d = Domain(name, {}, {}, {}, {}, [])
        self.typed = False
        self.object_used = False
        seen: dict[str, Node] = {}
        actions: list[Node] = []
        for s in sections:
            self.no_sections_inside(s.kids[1:])
            head = s.head
            if head in seen and head != ":action":
                first = seen[head]
                raise self.error(s, f"a second '({head}' section (the first is on line "
                                 f"{first.line})")
            seen[head] = s
            if head == ":requirements":
                continue
            if head == ":types":
                self.types(s)
            elif head == ":constants":
                self.constants_node = s
            elif head == ":predicates":
                self.predicates_node = s
            elif head == ":functions":
                self.functions_node = s
            elif head == ":action":
                actions.append(s)
            elif head in (":derived", ":durative-action", ":axiom"):
                raise self.error(s, f"'{head}' is {OUTSIDE_SUBSET} (STRIPS, "
                                 "typing, negative preconditions, equality, action costs)")
            else:
                raise self.error(s, f"unknown domain section '{head}'")
        self.finish_types()
        if ":constants" in seen:
            for n, t in self.typed_list(seen[":constants"].kids[1:], "constants"):
                self.d.constants[n.text] = self.simple_type(t)
        if ":predicates" in seen:
            self.signatures(seen[":predicates"], self.d.predicates, "predicate")
        if ":functions" in seen:
            self.signatures(seen[":functions"], self.d.functions, "function")
        for a in actions:
            self.d.actions.append(self.action(a))
        if unclosed is not None:
            raise unclosed
        if self.object_used or not self.typed:
            parents: dict[str, str | None] = {"object": None}
            parents.update({t: p or "object" for t, p in self.d.type_parents.items()})
            self.d.type_parents = parents
        return self.d

    # -- types --
    def types(self, s: Node) -> None:
        self.typed = True
        self.type_nodes: dict[str, Node] = {}
        for n, t in self.typed_list(s.kids[1:], "types"):
            if t is not None and t.is_list:
                raise self.error(t, "a type with several parents ('either' in :types) is "
                                 + OUTSIDE_SUBSET)
            parent = None if t is None else t.text
            if n.text == "object":
                continue
            if parent == "object":  # unified-planning's reading: a root, 'object' unnamed
                parent = None
            self.d.type_parents[n.text] = parent
            self.type_nodes[n.text] = n
        for parent in list(self.d.type_parents.values()):
            if parent is not None and parent not in self.d.type_parents:
                self.d.type_parents[parent] = None  # a parent named only as one: declared

    def finish_types(self) -> None:
        for t, node in getattr(self, "type_nodes", {}).items():
            seen = {t}
            p = self.d.type_parents.get(t)
            while p is not None:
                if p in seen:
                    raise self.error(node, "the types form a cycle (a type is its own "
                                     f"ancestor: '{t}')")
                seen.add(p)
                p = self.d.type_parents.get(p)

    def type_ref(self, node: Node | None) -> TypeRef:
        if node is None:
            if self.typed:
                self.object_used = True
            return "object"
        if node.is_list:
            if node.head != "either" or len(node.kids) < 2:
                raise self.error(node, f"expected a type or '(either TYPE ...)', found "
                                 f"'{_short(node)}'")
            members = tuple(dict.fromkeys(self.declared(k) for k in node.kids[1:]))
            return members[0] if len(members) == 1 else members
        return self.declared(node)

    def declared(self, node: Node) -> str:
        name = self.atom(node, "a type")
        if name == "object":
            self.object_used = True
            return name
        if name not in self.d.type_parents:
            raise self.error(node, f"undeclared type '{name}'")
        return name

    def simple_type(self, node: Node | None) -> str:
        t = self.type_ref(node)
        if isinstance(t, tuple):
            assert node is not None
            raise self.error(node, "an object of an '(either ...)' type is outside the PDDL "
                             "subset vgp plans")
        return t

    def signatures(self, s: Node, into: dict[str, tuple[TypeRef, ...]], what: str) -> None:
        items = s.kids[1:]
        i = 0
        while i < len(items):
            n = items[i]
            i += 1
            if not n.is_list and n.text == "-" and what == "function":  # its value's type
                if i >= len(items) or items[i].is_list or items[i].text not in (
                        "number", "int", "integer", "real"):
                    raise self.error(n, "a function's type must be 'number'")
                i += 1
                continue
            if not n.is_list or not n.kids:
                raise self.error(n, f"expected a {what} declaration '(NAME ?ARG ...)', found "
                                 f"'{_short(n)}'")
            name = self.atom(n.kids[0], f"a {what} name")
            if name in self.d.predicates or name in self.d.functions:
                raise self.error(n, f"'{name}' is declared twice")
            args = self.typed_list(n.kids[1:], f"{what} '{name}'")
            for v, _ in args:
                if not v.text.startswith("?"):
                    raise self.error(v, f"expected a variable '?NAME', found '{v.text}'")
            into[name] = tuple(self.type_ref(t) for _, t in args)

    # -- actions --
    def action(self, s: Node) -> ActionSchema:
        kids = s.kids
        if len(kids) < 2:
            raise self.error(s, "an action needs a name")
        name = self.atom(kids[1], "the action's name")
        parts: dict[str, Node] = {}
        i = 2
        while i < len(kids):
            key = kids[i]
            if key.is_list or key.text not in (":parameters", ":precondition", ":effect"):
                raise self.error(key, f"expected ':parameters', ':precondition' or ':effect' "
                                 f"in action '{name}', found '{_short(key)}'")
            if i + 1 >= len(kids):
                raise self.error(key, f"'{key.text}' without a value in action '{name}'")
            if key.text in parts:
                raise self.error(key, f"'{key.text}' given twice in action '{name}'")
            parts[key.text] = kids[i + 1]
            i += 2
        if any(a.name == name for a in self.d.actions):
            raise self.error(kids[1], f"action '{name}' is declared twice")
        params: list[tuple[str, str | None]] = []
        scope: dict[str, TypeRef] = {}
        pre: list[Pattern] = []
        if ":parameters" in parts:
            pnode = parts[":parameters"]
            if not pnode.is_list:
                raise self.error(pnode, "expected the parameters' list '(?X - TYPE ...)'")
            for v, t in self.typed_list(pnode.kids, f"parameters of '{name}'"):
                if not v.text.startswith("?"):
                    raise self.error(v, f"expected a variable '?NAME', found '{v.text}'")
                if v.text in scope:
                    raise self.error(v, f"parameter '{v.text}' is declared twice")
                ref = self.type_ref(t)
                scope[v.text] = ref
                if isinstance(ref, tuple):  # the fresh supertype: a static membership test
                    fresh = "(either " + " ".join(ref) + ")"
                    self.d.eithers[fresh] = ref
                    params.append((v.text, None))
                    pre.append((fresh, v.text))
                else:
                    params.append((v.text, ref))
        conds = _Conditions(self, scope, f"action '{name}'")
        if ":precondition" in parts:
            conds.precondition(parts[":precondition"], True)
        effects = _Effects(self, scope, f"action '{name}'")
        if ":effect" in parts:
            effects.effect(parts[":effect"])
        return ActionSchema(name, tuple(params), (*pre, *conds.pre), tuple(conds.neg),
                            tuple(conds.eq), tuple(conds.neq), tuple(effects.add),
                            tuple(effects.delete), effects.cost)

    # -- terms and atoms (shared with the problem's reader) --
    def term_type(self, node: Node, scope: dict[str, TypeRef], what: str) -> TypeRef:
        name = self.atom(node, "a term")
        if name.startswith("?"):
            if name not in scope:
                raise self.error(node, f"undeclared variable '{name}' in {what}")
            return scope[name]
        if name not in self.d.constants:
            if self.in_problem:
                raise self.error(node, f"undeclared object '{name}' in {what}")
            return PROBLEM_NAME  # a problem's object, as IPC domains use them (tyreworld)
        return self.d.constants[name]

    def pattern(self, node: Node, scope: dict[str, TypeRef], what: str,
                functions: bool = False) -> Pattern:
        if not node.is_list or not node.kids:
            raise self.error(node, f"expected an atom '(NAME ARG ...)', found '{_short(node)}'"
                             f" in {what}")
        name = self.atom(node.kids[0], "a predicate name")
        table = self.d.functions if functions else self.d.predicates
        if name in _UNSUPPORTED or name in ("and", "not", "increase", "="):
            raise self.error(node, f"'{name}' is not valid here ({what}): "
                             + (OUTSIDE_SUBSET if name in _UNSUPPORTED
                                else f"'{_short(node)}'"))
        if name not in table:
            kind = "function" if functions else "predicate"
            raise self.error(node, f"undeclared predicate or function '{name}' in "
                             f"{_short(node)}"
                             if name not in self.d.predicates and name not in self.d.functions
                             else f"'{name}' is not a {kind} ({_short(node)})")
        args = node.kids[1:]
        want = table[name]
        if len(args) != len(want):
            raise self.error(node, f"wrong number of arguments: '{name}' takes {len(want)}, "
                             f"got {len(args)}")
        terms = []
        for a, w in zip(args, want, strict=True):
            t = self.term_type(a, scope, what)
            if t == PROBLEM_NAME:
                self.d.problem_names.append((a, w, what))
            elif not any(self.d.fits(m, w) for m in (t if isinstance(t, tuple) else (t,))):
                raise self.error(a, f"an argument's type does not fit in '{_short(node)}': "
                                 f"'{a.text}' is {_type_text(t)}, '{name}' takes "
                                 f"{_type_text(w)} there")
            terms.append(a.text)
        return (name, *terms)


def _type_text(t: TypeRef) -> str:
    return f"(either {' '.join(t)})" if isinstance(t, tuple) else f"'{t}'"


class _Conditions:
    """A precondition or goal: a conjunction of atoms, negated atoms and (in)equalities."""

    def __init__(self, r: _DomainReader, scope: dict[str, TypeRef], what: str) -> None:
        self.r, self.scope, self.what = r, scope, what
        self.pre: list[Pattern] = []
        self.neg: list[Pattern] = []
        self.eq: list[tuple[str, str]] = []
        self.neq: list[tuple[str, str]] = []

    def precondition(self, node: Node, positive: bool, allow_eq: bool = True) -> None:
        head = node.head
        if head == "and" and positive:
            for k in node.kids[1:]:
                self.precondition(k, True, allow_eq)
        elif head == "not" and positive:
            if len(node.kids) != 2:
                raise self.r.error(node, f"wrong number of arguments: 'not' takes 1, got "
                                   f"{len(node.kids) - 1}")
            self.precondition(node.kids[1], False, allow_eq)
        elif head == "=" and allow_eq:
            if len(node.kids) != 3:
                raise self.r.error(node, f"wrong number of arguments: '=' takes 2, got "
                                   f"{len(node.kids) - 1}")
            pair = (node.kids[1].text, node.kids[2].text)
            for k in node.kids[1:]:
                if self.r.term_type(k, self.scope, self.what) == PROBLEM_NAME:
                    self.r.d.problem_names.append((k, "object", self.what))
            (self.eq if positive else self.neq).append(pair)
        elif head in _UNSUPPORTED or head in ("and", "not"):
            raise self.r.error(node, f"'{_short(node)}' is {OUTSIDE_SUBSET} "
                               f"({self.what}: conjunctions of atoms, negated atoms and "
                               "equalities)")
        else:
            (self.pre if positive else self.neg).append(
                self.r.pattern(node, self.scope, self.what))


class _Effects:
    def __init__(self, r: _DomainReader, scope: dict[str, TypeRef], what: str) -> None:
        self.r, self.scope, self.what = r, scope, what
        self.add: list[Pattern] = []
        self.delete: list[Pattern] = []
        self.cost: float | Pattern | None = None

    def effect(self, node: Node) -> None:
        head = node.head
        if head == "and":
            for k in node.kids[1:]:
                self.effect(k)
        elif head == "not":
            if len(node.kids) != 2:
                raise self.r.error(node, f"wrong number of arguments: 'not' takes 1, got "
                                   f"{len(node.kids) - 1}")
            _append_new(self.delete, self.r.pattern(node.kids[1], self.scope, self.what))
        elif head == "increase":
            self.increase(node)
        elif head in _UNSUPPORTED or head == "=":
            raise self.r.error(node, f"'{_short(node)}' is {OUTSIDE_SUBSET} "
                               f"({self.what}: atoms, negated atoms, "
                               "(increase (total-cost) ...))")
        else:
            _append_new(self.add, self.r.pattern(node, self.scope, self.what))

    def increase(self, node: Node) -> None:
        if len(node.kids) != 3 or node.kids[1].show() != "(total-cost)":
            raise self.r.error(node, f"only '(increase (total-cost) COST)' is in the PDDL "
                               f"subset vgp plans, not '{_short(node)}'")
        if "total-cost" not in self.r.d.functions:
            raise self.r.error(node.kids[1], "undeclared function 'total-cost' (declare "
                               "'(total-cost) - number' in :functions)")
        if self.cost is not None:
            raise self.r.error(node, f"a second (increase (total-cost) ...) in {self.what}")
        value = node.kids[2]
        if value.is_list:
            self.cost = self.r.pattern(value, self.scope, self.what, functions=True)
        else:
            number = _number(value.text)
            if number is None:
                raise self.r.error(value, f"expected a number or a function term as the "
                                   f"cost, found '{value.text}'")
            self.cost = number


def _append_new(into: list[Pattern], p: Pattern) -> None:
    if p not in into:
        into.append(p)


def _number(text: str) -> float | None:
    if not re.fullmatch(r"[+-]?(\d+\.?\d*|\.\d+)", text):
        return None
    return float(text)


class _ProblemReader(_Reader):
    def __init__(self, path: Path, domain: Domain, domain_reader: _DomainReader) -> None:
        super().__init__(path)
        self.d = domain
        self.dr = domain_reader

    def read(self, text: str) -> ProblemFile:
        top, unclosed = parse_sexp(text, self.path)
        name, sections = self.define(top, "problem")
        self.domain_path = self.dr.path
        self.dr.path = self.path  # its term and atom checks now blame this file
        self.dr.in_problem = True
        objects = dict(self.d.constants)
        p = ProblemFile(name, "", objects, [], {}, [], [], False)
        seen: dict[str, Node] = {}
        for s in sections:
            self.no_sections_inside(s.kids[1:])
            if s.head in seen:
                raise self.error(s, f"a second '({s.head}' section (the first is on line "
                                 f"{seen[s.head].line})")
            seen[s.head] = s
            if s.head not in (":domain", ":requirements", ":objects", ":init", ":goal",
                              ":metric"):
                raise self.error(s, f"unknown problem section '{s.head}'")
        if ":domain" in seen:
            p.domain_name = self.atom(seen[":domain"].kids[-1], "the domain's name")
        if ":objects" in seen:
            for n, t in self.typed_list(seen[":objects"].kids[1:], "objects"):
                t_name = self.dr.simple_type(t)
                if n.text in objects and objects[n.text] != t_name:
                    raise self.error(n, f"object '{n.text}' is declared twice, of types "
                                     f"'{objects[n.text]}' and '{t_name}'")
                objects[n.text] = t_name
        for n, want, what in self.d.problem_names:
            if n.text not in objects or not self.d.fits(objects[n.text], want):
                raise self.dr_error(n, f"'{n.text}' is not valid here: not a parameter, a "
                                    "constant of the domain or an object of the problem"
                                    + (f" of type {_type_text(want)}" if n.text in objects
                                       else "") + f" ({what})")
        self.constants = self.d.constants
        self.d.constants = objects  # terms of the problem: its objects and the constants
        try:
            if ":init" in seen:
                for fact in seen[":init"].kids[1:]:
                    self.init_fact(fact, p)
            if ":goal" in seen:
                goal = _Conditions(self.dr, {}, "the goal")
                g = seen[":goal"]
                if len(g.kids) != 2:
                    raise self.error(g, "expected '(:goal CONDITION)'")
                goal.precondition(g.kids[1], True, allow_eq=False)
                p.goal, p.goal_neg = goal.pre, goal.neg
            else:
                raise self.error(top, "the problem has no (:goal ...)")
        finally:
            self.d.constants = self.constants
        if ":metric" in seen:
            m = seen[":metric"]
            if m.show() not in ("(:metric minimize (total-cost))",):
                raise self.error(m, f"only '(:metric minimize (total-cost))' is in the PDDL "
                                 f"subset vgp plans, not '{_short(m)}'")
            if "total-cost" not in self.d.functions:
                raise self.error(m, "undeclared function 'total-cost' in the :metric")
            p.minimize_cost = True
        if unclosed is not None:
            raise unclosed
        return p

    def dr_error(self, node: Node, message: str) -> InputError:
        """An error at a node of the domain file."""
        return InputError(message, self.domain_path, node.line, node.col)

    def init_fact(self, fact: Node, p: ProblemFile) -> None:
        if fact.head == "=":
            if len(fact.kids) != 3 or not fact.kids[1].is_list:
                raise self.error(fact, f"expected '(= (FUNCTION ARG ...) NUMBER)', found "
                                 f"'{_short(fact)}'")
            term = self.dr.pattern(fact.kids[1], {}, "the initial state", functions=True)
            value = None if fact.kids[2].is_list else _number(fact.kids[2].text)
            if value is None:
                raise self.error(fact.kids[2], f"expected a number, found "
                                 f"'{_short(fact.kids[2])}'")
            key = (term[0], term[1:])
            if key == ("total-cost", ()):  # the metric's accumulator, not a static value
                return
            if key in p.functions and p.functions[key] != value:
                raise self.error(fact, f"{_short(fact.kids[1])} is given two values")
            p.functions[key] = value
            return
        if fact.head in ("not", "and") or fact.head in _UNSUPPORTED:
            raise self.error(fact, f"'{_short(fact)}' is not valid in the initial state (atoms "
                             "and '(= (FUNCTION ...) NUMBER)' only)")
        atom = self.dr.pattern(fact, {}, "the initial state")
        if atom not in p.init:
            p.init.append(atom)


def read_domain(text: str, path: Path) -> Domain:
    """The domain of a PDDL text (errors located in ``path``)."""
    return _DomainReader(path).read(text)


def read_problem(domain_text: str, domain_path: Path, problem_text: str,
                 problem_path: Path) -> tuple[Domain, ProblemFile]:
    """A domain and problem pair; each error is located in the file it is in."""
    dr = _DomainReader(domain_path)
    domain = dr.read(domain_text)
    return domain, _ProblemReader(problem_path, domain, dr).read(problem_text)


def either_facts(domain: Domain, objects: dict[str, str]) -> Iterator[Pattern]:
    """The fresh supertypes' membership facts of ``objects``."""
    for fresh, members in domain.eithers.items():
        for o, t in objects.items():
            if any(domain.is_a(t, m) for m in members):
                yield (fresh, o)
