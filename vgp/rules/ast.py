"""The checked form of a rule file: formulas, numeric expressions and rules.

Produced by :mod:`vgp.rules.load` after every name, arity and type check, so evaluation never
meets an unknown symbol. Variables carry unique internal names (``?b#7``): quantifiers and
inlined derived definitions never capture one another, and one type table serves the whole
rule set.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

from vgp.errors import InputError
from vgp.rules.sexp import Pos

Term = str  # '?name#k' is a variable, anything else an object


def is_var(term: Term) -> bool:
    return term.startswith("?")


def source_name(term: Term) -> str:
    """The variable as the user wrote it: ``?b#7`` -> ``?b``."""
    return term.split("#", 1)[0]


class Choice(Enum):
    GOAL = "goal"
    OPERATOR = "operator"
    BINDINGS = "bindings"
    APPLY = "apply"


class Action(Enum):
    SELECT = "select"
    REJECT = "reject"
    PREFER = "prefer"


class GoalKind(Enum):
    GOAL = "goal"  # a top-level goal of the problem
    PENDING = "pending"  # a top-level goal not yet achieved in the state
    CURRENT = "current-goal"  # the goal being decided for (the parent goal for goal choices)
    STACK = "on-stack"  # a goal on the means-ends descent stack


# ---------------------------------------------------------------- formulas


@dataclass(frozen=True)
class Truth:
    value: bool
    fv: frozenset[str] = frozenset()


@dataclass(frozen=True)
class Atom:
    """A fact of the current state (``static``: of the problem's unchanging facts)."""

    pred: str
    args: tuple[Term, ...]
    static: bool
    fv: frozenset[str] = frozenset()


@dataclass(frozen=True)
class GoalRef:
    kind: GoalKind
    pred: str
    args: tuple[Term, ...]
    positive: bool
    fv: frozenset[str] = frozenset()


@dataclass(frozen=True)
class Same:
    """Object (in)equality."""

    left: Term
    right: Term
    fv: frozenset[str] = frozenset()


@dataclass(frozen=True)
class Compare:
    op: str  # < <= > >= = !=
    left: Expr
    right: Expr
    fv: frozenset[str] = frozenset()


@dataclass(frozen=True)
class Not:
    arg: Formula
    fv: frozenset[str] = frozenset()


@dataclass(frozen=True)
class And:
    args: tuple[Formula, ...]
    fv: frozenset[str] = frozenset()


@dataclass(frozen=True)
class Or:
    args: tuple[Formula, ...]
    fv: frozenset[str] = frozenset()


@dataclass(frozen=True)
class Exists:
    variables: tuple[str, ...]
    body: Formula
    fv: frozenset[str] = frozenset()


Formula = Truth | Atom | GoalRef | Same | Compare | Not | And | Or | Exists


# ---------------------------------------------------------------- numeric expressions


@dataclass(frozen=True)
class Number:
    value: float
    fv: frozenset[str] = frozenset()


@dataclass(frozen=True)
class Func:
    """A static numeric function of the domain; undefined where the problem gives no value."""

    name: str
    args: tuple[Term, ...]
    fv: frozenset[str] = frozenset()


@dataclass(frozen=True)
class Arith:
    op: str  # + - * / abs
    args: tuple[Expr, ...]
    fv: frozenset[str] = frozenset()


@dataclass(frozen=True)
class IfExpr:
    cond: Formula
    then: Expr
    other: Expr
    fv: frozenset[str] = frozenset()


@dataclass(frozen=True)
class Aggregate:
    kind: str  # minimum maximum count sum
    variables: tuple[str, ...]
    cond: Formula
    expr: Expr | None  # None for count
    fv: frozenset[str] = frozenset()


Expr = Number | Func | Arith | IfExpr | Aggregate


def _cached_hash(self: Any) -> int:
    """A node's hash, computed once: nodes key the compiled-closure caches, and a frozen
    dataclass would otherwise hash its whole subtree at every lookup."""
    got: int | None = self.__dict__.get("_hash")
    if got is None:
        got = hash((type(self).__name__, *(getattr(self, f) for f in self.__dataclass_fields__)))
        object.__setattr__(self, "_hash", got)
    return got


for _node in (Truth, Atom, GoalRef, Same, Compare, Not, And, Or, Exists,
              Number, Func, Arith, IfExpr, Aggregate):
    _node.__hash__ = _cached_hash  # type: ignore[method-assign]


# ---------------------------------------------------------------- rules


@dataclass(frozen=True)
class Pattern:
    """What a candidate or the current goal must look like.

    Goal choices and ``:goal``: ``name`` is a predicate, ``positive`` its polarity. Bindings and
    apply choices: ``name`` is an operator and ``args`` its parameters. Operator choices: an
    operator name, no args.
    """

    name: str
    args: tuple[Term, ...] = ()
    positive: bool = True


@dataclass(frozen=True)
class Rule:
    name: str
    choice: Choice
    action: Action
    candidate: Pattern
    goal: Pattern | None
    cond: Formula | None
    test: Formula | None  # the formula of select/reject/prefer F
    keys: tuple[Expr, ...] = ()  # of (min E ...) / (max E ...), lexicographic
    maximize: bool = False
    doc: str = ""
    path: Path | None = None
    pos: Pos = field(default_factory=lambda: Pos(0, 0))

    @property
    def where(self) -> str:
        return f"{self.path or '<rules>'}:{self.pos.line}:{self.pos.col}"

    def describe_action(self) -> str:
        if self.keys:
            return f"{self.action.value} ({'max' if self.maximize else 'min'} ...)"
        return self.action.value


@dataclass
class RuleSet:
    """The rules of one file for one domain, in file order."""

    domain: str
    rules: list[Rule]
    var_types: dict[str, str | None]
    path: Path | None = None
    # (:lower-bound E): never more than the cost still to pay from a state; anytime
    # searches cut paths with it (no variables: it reads the state, the goals, the functions)
    lower_bound: Expr | None = None

    def for_choice(self, choice: Choice) -> list[Rule]:
        return [r for r in self.rules if r.choice is choice]

    def rule(self, name: str) -> Rule:
        for r in self.rules:
            if r.name == name:
                return r
        known = ", ".join(r.name for r in self.rules)
        raise InputError(f"no rule {name!r} (rules: {known})", self.path)

    @property
    def names(self) -> list[str]:
        return [r.name for r in self.rules]
