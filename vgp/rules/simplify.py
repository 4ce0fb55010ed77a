"""Rules specialised to a task: atoms that can never hold there become ``false``.

A rule file is written for every problem of its domain, so its formulas mention what one
problem may lack: a bay without large containers still joins over ``large-at`` in each
``(or (small-at ...) (large-at ...))``. Where a predicate has no facts and nothing that can
apply adds it, its atoms are false and the formulas around them fold (``or`` branches drop,
``and``s become false, quantifiers over false vanish), before the joins are compiled.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TypeVar

from vgp.rules import ast
from vgp.rules.load import mk_and, mk_exists, mk_or, negate

N = TypeVar("N", ast.Formula, ast.Expr)


def without(node: N, never: frozenset[str]) -> N:
    """``node`` with every state atom of a predicate in ``never`` replaced by false."""
    if not never:
        return node
    return _expr(node, never) if _is_expr(node) else _formula(node, never)  # type: ignore


def rule_without(r: ast.Rule, never: frozenset[str]) -> ast.Rule:
    if not never:
        return r
    return replace(r, cond=None if r.cond is None else without(r.cond, never),
                   test=None if r.test is None else without(r.test, never),
                   keys=tuple(without(k, never) for k in r.keys))


def _keeps(variables: tuple[str, ...], before: ast.Formula, after: ast.Formula) -> bool:
    """Whether ``after`` still mentions every one of ``variables`` that ``before`` did."""
    return all(v in after.fv for v in variables if v in before.fv)


def _is_expr(node: object) -> bool:
    return isinstance(node, ast.Number | ast.Func | ast.Arith | ast.IfExpr | ast.Aggregate)


def _formula(f: ast.Formula, never: frozenset[str]) -> ast.Formula:
    if isinstance(f, ast.Atom):
        return ast.Truth(False) if f.pred in never and not f.static else f
    if isinstance(f, ast.Not):
        inner = _formula(f.arg, never)
        return f if inner is f.arg else negate(inner)
    if isinstance(f, ast.And):
        parts = tuple(_formula(a, never) for a in f.args)
        return f if all(p is a for p, a in zip(parts, f.args, strict=True)) else mk_and(parts)
    if isinstance(f, ast.Or):
        parts = tuple(_formula(a, never) for a in f.args)
        return f if all(p is a for p, a in zip(parts, f.args, strict=True)) else mk_or(parts)
    if isinstance(f, ast.Exists):
        body = _formula(f.body, never)
        if body is f.body:
            return f
        if isinstance(body, ast.Truth) and not body.value:
            return body
        # Folding must not leave a quantified variable unbound: the joins would no longer
        # range it over its type (an empty type makes "some ?x" false).
        return f if not _keeps(f.variables, f.body, body) else mk_exists(f.variables, body)
    if isinstance(f, ast.Compare):
        left, right = _expr(f.left, never), _expr(f.right, never)
        if left is f.left and right is f.right:
            return f
        return ast.Compare(f.op, left, right, left.fv | right.fv)
    return f  # Truth, Same, GoalRef


def _expr(e: ast.Expr, never: frozenset[str]) -> ast.Expr:
    if isinstance(e, ast.Arith):
        parts = tuple(_expr(a, never) for a in e.args)
        if all(p is a for p, a in zip(parts, e.args, strict=True)):
            return e
        fv: frozenset[str] = frozenset().union(*(p.fv for p in parts))
        return ast.Arith(e.op, parts, fv)
    if isinstance(e, ast.IfExpr):
        cond = _formula(e.cond, never)
        then, other = _expr(e.then, never), _expr(e.other, never)
        if isinstance(cond, ast.Truth):
            return then if cond.value else other
        if cond is e.cond and then is e.then and other is e.other:
            return e
        return ast.IfExpr(cond, then, other, cond.fv | then.fv | other.fv)
    if isinstance(e, ast.Aggregate):
        cond = _formula(e.cond, never)
        inner = None if e.expr is None else _expr(e.expr, never)
        if cond is e.cond and inner is e.expr:
            return e
        if isinstance(cond, ast.Truth) and not cond.value and e.kind in ("count", "sum"):
            return ast.Number(0.0)  # over nothing (minimum/maximum: undefined, kept)
        if not (isinstance(cond, ast.Truth) and not cond.value) and not _keeps(
                e.variables, e.cond, cond):
            return e  # its variables would no longer be bound by its condition
        fv = (cond.fv | (inner.fv if inner is not None else frozenset())) - frozenset(
            e.variables)
        return ast.Aggregate(e.kind, e.variables, cond, inner, fv)
    return e  # Number, Func
