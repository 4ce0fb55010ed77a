"""vgp.rules.simplify: atoms that can never hold fold out of formulas and expressions."""

from __future__ import annotations

from dataclasses import replace

import pytest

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


def test_quantifiers_over_false_vanish_but_one_that_would_lose_its_variables_stays() -> None:
    assert without(ast.Exists(("?p",), BIG, frozenset({"?c"})), NEVER) == FALSE
    # "some ?p with (not (large-at ?c ?p))" is true only if there are slots: folding would
    # leave ?p unbound, so the quantifier is kept as written
    node = ast.Exists(("?p",), ast.Not(BIG, BIG.fv), frozenset({"?c"}))
    assert without(node, NEVER) is node
    both = ast.Exists(("?p",), ast.And((SMALL, ast.Not(BIG, BIG.fv)), BIG.fv), frozenset())
    assert without(both, NEVER) == ast.Exists(("?p",), SMALL, frozenset({"?c"}))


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


EXPRESSIONS = [
    "(count (?c - container ?p - slot) (not (large-at ?c ?p)))",
    "(count (?c - container) (not (target ?c)))",
    "(sum (?c - container) (not (target ?c)) 1)",
    "(if (exists (?c - large ?p - slot) (not (large-at ?c ?p))) 1 0)",
    "(if (exists (?c - small) (not (target ?c))) 1 0)",
    "(if (forall (?c - container) (not (target ?c))) 1 0)",
    "(if (forall (?c - large ?p - slot) (large-at ?c ?p)) 1 0)",
    "(maximum (?c - container) (not (target ?c)) 7)",
    "(minimum (?c - container) (target ?c) 7)",
    "(count (?s - stack) (not (exists (?c - large) (not (target ?c)))))",
    "(count (?s - stack) (exists (?c - container) (or (target ?c) (in-port ?c))))",
]


@pytest.mark.parametrize("text", EXPRESSIONS)
def test_folding_keeps_the_value_on_a_task_with_empty_types(text: str) -> None:
    """A bay of small containers with free relocations: no large-at, target or
    target-stack can ever hold, and the type large has no objects (reviewed cases: an
    exists over it folded to true, a count over a folded condition raised KeyError)."""
    from vgp.gps.lifted import LiftedPlanner
    from vgp.model.brp import brp_scenario
    from vgp.planning import domain_file, task_from_data
    from vgp.rules.load import domain_signature, load_rules_text

    port = domain_file("port")
    sc = replace(brp_scenario([[1, 3], [2]], "bay"), restricted=False)
    rules = load_rules_text(f"(define (control-rules port) (:lower-bound {text}))",
                            domain_signature(port))
    lp = LiftedPlanner(task_from_data(port, sc.problem()), rules)
    assert rules.lower_bound is not None
    never = frozenset({"large-at", "target", "target-stack"})
    assert lp.estimate(without(rules.lower_bound, never)) == lp.estimate(rules.lower_bound)
