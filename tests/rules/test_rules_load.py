"""Reading and checking rule files: the grammar, and every load-time error with its position."""

from __future__ import annotations

from pathlib import Path

import pytest

from vgp.errors import InputError
from vgp.rules import Choice, domain_signature, load_rules, load_rules_text, rules_for_domain
from vgp.rules.sexp import SList, Sym, read

ROOT = Path(__file__).resolve().parent.parent.parent
MIXED = ROOT / "domains/mixed_pieces.pddl"
PORT = ROOT / "domains/port.pddl"


def rules(body: str, domain: Path = MIXED, name: str | None = None) -> str:
    dname = name or domain.stem
    return f"(define (control-rules {dname})\n{body}\n)"


def error(text: str, domain: Path = MIXED) -> InputError:
    with pytest.raises(InputError) as e:
        load_rules_text(text, domain_signature(domain), "r.rules")
    return e.value


def test_reader_positions_and_case() -> None:
    nodes = read('; comment\n(A ?x\n  "doc" -1.5)')
    assert len(nodes) == 1
    top = nodes[0]
    assert isinstance(top, SList) and (top.pos.line, top.pos.col) == (2, 1)
    assert isinstance(top.items[0], Sym) and top.items[0].text == "a"  # names lower-cased
    assert (top.items[2].pos.line, top.items[2].pos.col) == (3, 3)


@pytest.mark.parametrize(("text", "where", "message"), [
    ("(define (x)", (1, 1), "'(' is never closed"),
    ("(a))", (1, 4), "unexpected ')'"),
    ('(a "doc)', (1, 4), "unterminated string"),
])
def test_reader_errors(text: str, where: tuple[int, int], message: str) -> None:
    with pytest.raises(InputError) as e:
        read(text, "r.rules")
    assert (e.value.line, e.value.col) == where and message in e.value.message
    assert str(e.value).startswith(f"r.rules:{where[0]}:{where[1]}: ")


def test_shipped_mixed_pieces_rules_load() -> None:
    rs = load_rules(ROOT / "domains/mixed_pieces.rules", MIXED)
    assert rs.domain == "mixed_pieces" and len(rs.rules) >= 10
    assert {r.choice for r in rs.rules} == {Choice.GOAL, Choice.BINDINGS}
    assert rules_for_domain(MIXED) == ROOT / "domains/mixed_pieces.rules"


def test_rules_for_domain_by_file_stem_then_domain_name(tmp_path: Path) -> None:
    d = tmp_path / "other.pddl"
    d.write_text(MIXED.read_text())
    assert rules_for_domain(d) is None
    (tmp_path / "mixed_pieces.rules").write_text("(define (control-rules mixed_pieces))")
    assert rules_for_domain(d) == tmp_path / "mixed_pieces.rules"
    (tmp_path / "other.rules").write_text("(define (control-rules mixed_pieces))")
    assert rules_for_domain(d) == tmp_path / "other.rules"


def test_the_grammar_in_full_loads() -> None:
    text = rules("""
  (:derived (d ?x ?y - cell) (if (= ?x ?y) 0 (dist ?x ?y)))
  (:derived (free-goal ?l - letter ?c - cell) (and (pending (on ?l ?c)) (empty ?c)))
  (:rule everything
    :doc "uses every construct once"
    :choice goal
    :candidate (on ?l ?c)
    :goal (holding ?l)
    :if (and (arm-at ?a) (not (= ?a ?c)) (or (empty ?c) (on ?l ?c))
             (imply (free-goal ?l ?c) (current-goal (holding ?l)))
             (exists (?b - cell) (on-stack (not (on ?l ?b))))
             (forall (?b - cell) (imply (on ?l ?b) (goal (on ?l ?b))))
             (< (minimum (?b - cell) (on ?l ?b) (d ?a ?b)) 100)
             (>= (maximum (?b - cell) (empty ?b) (abs (- (d ?a ?b) 10))) 0)
             (<= (count (?b - cell) (empty ?b)) (sum (?b - cell) (empty ?b) (/ (* 2 (d ?a ?b)) 3)))
             (!= ?a ?c) (> (+ 1 2 3) -1))
    :prefer (max (d ?a ?c) (- (d ?a ?c))))
  (:rule ops :choice bindings :candidate (move-arm ?f ?t) :goal (arm-at ?t) :reject (= ?f ?t))
  (:rule app :choice apply :candidate (pick ?l ?c) :select true)
  (:rule opc :choice operator :candidate pick :goal (not (on ?l ?c)) :select false)
""")
    rs = load_rules_text(text, domain_signature(MIXED), "r.rules")
    assert rs.names == ["everything", "ops", "app", "opc"]


E = [
    # (rules body, line, col, message fragment)
    ("(:rule r :choice goal :candidate (onn ?l ?c) :prefer true)", 2, 34,
     "unknown predicate 'onn'"),
    ("(:rule r :choice goal :candidate (on ?l) :prefer true)", 2, 34,
     "predicate 'on' takes 2 arguments, got 1"),
    ("(:rule r :choice bindings :candidate (grab ?l ?c) :prefer true)", 2, 38,
     "take (OPERATOR ?param ...)"),
    ("(:rule r :choice bindings :candidate (pick ?l) :prefer true)", 2, 38,
     "operator 'pick' takes 2 arguments"),
    ("(:rule r :choice operator :candidate grab :prefer true)", 2, 38,
     "operator choices take an operator name"),
    ("(:rule r :choice goal :candidate (on ?l ?c) :prefer (min (distance ?c ?c)))", 2, 58,
     "unknown function 'distance'"),
    ("(:rule r :choice goal :candidate (on ?l ?c) :prefer (min (dist ?a ?c)))", 2, 64,
     "unbound variable ?a in :prefer"),
    ("(:rule r :choice goal :candidate (on ?l ?c) :select (arm-at ?a))", 2, 61,
     "unbound variable ?a in :select"),
    ("(:rule r :choice goals :candidate (on ?l ?c) :prefer true)", 2, 18,
     "unknown choice kind goals"),
    ("(:rule r :choice goal :candidate (on ?l ?c) :if (arm-at ?l) :prefer true)", 2, 57,
     "?l is a letter (from 2:38) but 'arm-at' argument 1 takes a cell: the rule can never fire"),
    ("(:rule r :choice bindings :candidate (pick ?l ?c) :if (holding ?c) :prefer true)", 2, 64,
     "?c is a cell"),
    ("(:rule r :choice bindings :candidate (pick ?l ?c) :goal (arm-at ?c) :prefer true)", 2,
     57, "operator 'pick' never adds 'arm-at': the rule can never fire"),
    ("(:rule r :choice bindings :candidate (pick ?l ?c) :goal (not (empty ?c)) :prefer true)",
     2, 57, "operator 'pick' never deletes 'empty'"),
    ("(:rule r :choice goal :candidate (on ?l ?c) :goal (hand-empty) :prefer true)", 2, 51,
     "no operator achieving 'hand-empty' needs 'on'"),
    ("(:rule r :choice goal :candidate (on ?l ?c))", 2, 1, "needs exactly one of :select"),
    ("(:rule r :choice goal :candidate (on ?l ?c) :select true :reject true)", 2, 1,
     "(has :select, :reject)"),
    ("(:rule r :candidate (on ?l ?c) :select true)", 2, 1, "has no :choice"),
    ("(:rule r :choice goal :select true)", 2, 1, "has no :candidate"),
    ("(:rule r :choice goal :candidate (on ?l ?c) :prefr true)", 2, 45, "unknown field :prefr"),
    ("(:rule r :choice goal :candidate (on ?l ?c) :select)", 2, 45, ":select has no value"),
    ("(:rule r :choice goal :choice goal :candidate (on ?l ?c) :select true)", 2, 23,
     ":choice is given twice"),
    ("(:rule r :choice goal :candidate (on ?l ?c) :reject (min 1))", 2, 53,
     ":reject takes a formula"),
    ("(:rule r :choice apply :candidate (pick ?l ?c) :prefer true)", 2, 56,
     "apply rules select (apply now) or reject (defer)"),
    ("(:rule r :choice goal :candidate (on ?l ?c) :prefer (min))", 2, 53, "needs at least one"),
    ("(:rule r :choice goal :candidate (on ?l ?c) :if (exists (?x - celll) (empty ?x)) "
     ":select true)", 2, 63, "unknown type 'celll'"),
    ("(:rule r :choice goal :candidate (on a ?c) :select true)", 2, 38, "unknown object 'a'"),
    ("(:rule r :choice goal :candidate (on ?l ?c) :select (dist ?c ?c))", 2, 53,
     "'dist' is a function, not a predicate"),
    ("(:rule r :choice goal :candidate (on ?l ?c) :prefer (min (empty ?c)))", 2, 58,
     "'empty' is a formula, not a number"),
    ("(:rule r :choice goal :candidate (on ?l ?c) :select (< ?c 3))", 2, 56,
     "'<' compares numbers; ?c is an object"),
    ("(:rule r :choice goal :candidate (on ?l ?c) :select (= ?c 3))", 2, 53,
     "cannot compare an object with a number"),
    ("(:rule r :choice goal :candidate (on ?l ?c) :select (= ?l ?c))", 2, 59,
     "?c is a cell (from 2:41) but '=' with ?l takes a letter"),
    ("(:rule r :choice goal :candidate (on ?l ?c) :select (pick ?l ?c))", 2, 53,
     "'pick' is an operator, not a predicate"),
    ("(:rule r :choice goal :candidate (on ?l ?c) :prefer (min (count (?x) (empty ?x) 1)))", 2,
     58, "'count' takes 2 arguments"),
    ("(:rule r :choice goal :candidate (on ?l ?c) :select (exists (?x ?x) (empty ?x)))", 2, 65,
     "variable ?x is declared twice"),
    ("(:rule r :choice goal :candidate (on ?l ?c) :prefer (min (minimum (?b - cell) (empty ?b) "
     "(dist ?a ?b))))", 2, 96, "unbound variable ?a"),
    ("(:rule r :choice goal :candidate (on ?l ?c) :select true)\n"
     "(:rule r :choice goal :candidate (on ?l ?c) :select true)", 3, 8,
     "rule r is defined twice (first at 2:1)"),
    ("(:derived (on ?x) (empty ?x))", 2, 12, "'on' is already a name"),
    ("(:derived (near ?x - cell) (empty ?y))", 2, 35, "unbound variable ?y in the"),
    ("(:derived (near ?x - cell) (< (dist ?x ?x) 5))\n(:derived (near ?y) (empty ?y))", 3, 12,
     "'near' is defined twice"),
    ("(:derived (d ?x ?y - cell) (dist ?x ?y))\n"
     "(:rule r :choice goal :candidate (on ?l ?c) :select (d ?c ?c))", 3, 53,
     "'d' is a numeric definition"),
    ("(:derived (bad ?x - letter) (holding ?x))\n"
     "(:rule r :choice goal :candidate (on ?l ?c) :select (bad ?c))", 3, 58,
     "?c is a cell (from 3:41) but 'bad' argument 1 takes a letter"),
    ("(:rule r :choice goal :candidate (on ?l ?c) :select (goal (frob ?c)))", 2, 59,
     "unknown predicate 'frob'"),
    ("(:rules r)", 2, 1, "expected (:rule ...), (:derived ...) or (:lower-bound ...)"),
    ("(:rule :choice goal)", 2, 1, "expected (:rule NAME"),
    ("(:lower-bound (dist ?x ?x))", 2, 21, "unbound variable ?x in the lower bound"),
    ("(:lower-bound 0)\n(:lower-bound 1)", 3, 1, "a second (:lower-bound ...) (the first at 2:1)"),
    ("(:lower-bound 0 1)", 2, 1, "expected (:lower-bound EXPR)"),
    ("(:lower-bound (holding ?l))", 2, 15, "'holding' is a formula, not a number"),
]


@pytest.mark.parametrize(("body", "line", "col", "message"), E,
                         ids=[m[:40] for *_, m in E])
def test_load_errors(body: str, line: int, col: int, message: str) -> None:
    e = error(rules(body))
    assert message in e.message, e.message
    assert (e.line, e.col) == (line, col), str(e)
    assert str(e).startswith(f"r.rules:{line}:{col}: ")


def test_wrong_domain_name() -> None:
    e = error(rules("", name="port"))
    assert "these rules are for domain 'port', but the domain is 'mixed_pieces'" in e.message
    assert (e.line, e.col) == (1, 24)


@pytest.mark.parametrize(("text", "message"), [
    ("", "empty rule file"),
    ("(define (rules mixed_pieces))", "expected (control-rules DOMAIN)"),
    ("(domain x)", "expected (define (control-rules DOMAIN) ...)"),
    ("(define (control-rules mixed_pieces)) (x)", "text after the closing"),
])
def test_file_structure_errors(text: str, message: str) -> None:
    assert message in error(text).message


def test_static_predicates_are_never_goal_candidates() -> None:
    e = error(rules("(:rule r :choice goal :candidate (below ?p ?q) :prefer true)", PORT), PORT)
    assert "'below' is static" in e.message and "can never fire" in e.message


def test_subtypes_narrow_and_disjoint_types_are_caught() -> None:
    ok = rules("(:rule r :choice goal :candidate (in-port ?c) "
               ":if (small-at ?c ?p) :prefer true)", PORT)
    assert load_rules_text(ok, domain_signature(PORT)).names == ["r"]
    e = error(rules("(:rule r :choice goal :candidate (in-port ?c) "
                    ":if (and (small-at ?c ?p) (large-at ?c ?q)) :prefer true)", PORT), PORT)
    assert "?c is a small" in e.message and "takes a large" in e.message


def test_missing_rule_file_is_an_input_error(tmp_path: Path) -> None:
    with pytest.raises(InputError) as e:
        load_rules(tmp_path / "none.rules", MIXED)
    assert "no such file" in str(e.value)
