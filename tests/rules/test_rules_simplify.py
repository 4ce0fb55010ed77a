"""vgp.rules.simplify: atoms that can never hold fold out of formulas and expressions."""

from __future__ import annotations

from vgp.rules import ast
from vgp.rules.simplify import without

NEVER = frozenset({"large-at"})


def atom(pred: str, *args: str, static: bool = False) -> ast.Atom:
    return ast.Atom(pred, args, static, frozenset(a for a in args if a.startswith("?")))


BIG, SMALL = atom("large-at", "?c", "?p"), atom("small-at", "?c", "?p")
FALSE, TRUE = ast.Truth(False), ast.Truth(True)


def test_or_branches_and_conjunctions_fold() -> None:
    assert without(ast.Or((BIG, SMALL), BIG.fv), NEVER) == SMALL
    assert without(ast.And((SMALL, BIG), BIG.fv), NEVER) == FALSE
    assert without(ast.Not(BIG, BIG.fv), NEVER) == TRUE
    assert without(SMALL, NEVER) is SMALL  # untouched nodes are the same objects
    assert without(BIG, frozenset()) is BIG


def test_quantifiers_over_false_vanish_but_true_keeps_its_types() -> None:
    assert without(ast.Exists(("?p",), BIG, frozenset({"?c"})), NEVER) == FALSE
    kept = without(ast.Exists(("?p",), ast.Not(BIG, BIG.fv), frozenset({"?c"})), NEVER)
    # "some ?p exists" is true only if its type has objects: the quantifier stays
    assert isinstance(kept, ast.Exists) and kept.body == TRUE and kept.fv == frozenset()


def test_expressions_fold_around_false_conditions() -> None:
    one, two = ast.Number(1.0), ast.Number(2.0)
    assert without(ast.IfExpr(BIG, one, two, BIG.fv), NEVER) == two
    count = ast.Aggregate("count", ("?c",), ast.Exists(("?p",), BIG, frozenset({"?c"})),
                          None, frozenset())
    assert without(count, NEVER) == ast.Number(0.0)
    least = ast.Aggregate("minimum", ("?c",), BIG, one, frozenset())
    folded = without(least, NEVER)
    assert isinstance(folded, ast.Aggregate) and folded.cond == FALSE  # undefined: kept
    total = ast.Arith("+", (count, one), frozenset())
    assert without(total, NEVER) == ast.Arith("+", (ast.Number(0.0), one), frozenset())


def test_static_atoms_are_left_alone() -> None:
    s = atom("large-at", "?c", "?p", static=True)
    assert without(s, NEVER) is s
