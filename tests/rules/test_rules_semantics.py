"""What rules mean: select, reject, prefer and their order; formulas; the four choice points."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from pathlib import Path

import pytest

from vgp.errors import InputError
from vgp.gps.engine import plan
from vgp.gps.from_up import task_from_up
from vgp.gps.ground import GroundTask
from vgp.gps.policy import Context
from vgp.gps.status import Status
from vgp.gps.task import Task
from vgp.pddl import parse_problem
from vgp.rules import Choice, RulePolicy, evaluate, format_trace, load_rules
from vgp.rules.testing import check_rule, check_rules

HERE = Path(__file__).resolve().parent
TOY = HERE / "toy.pddl"
MIXED = HERE.parent.parent / "domains/mixed_pieces.pddl"

STATE = ("(at box kitchen) (at ball hall) (door kitchen hall) (door hall yard) (lit kitchen) "
         "(heavy box)")
GOALS = "(at box yard) (clean hall) (not (lit yard))"
SIZES = {"(size kitchen)": 10, "(size hall)": 20, "(scale)": 3}  # yard's size: undefined


def rule_file(tmp_path: Path, body: str, domain: str = "toy") -> Path:
    p = tmp_path / "r.rules"
    p.write_text(f"(define (control-rules {domain})\n{body}\n)\n", encoding="utf-8")
    return p


def goal_rules(tmp_path: Path, *rules: str) -> Path:
    return rule_file(tmp_path, "\n".join(
        f"(:rule r{i} :choice goal :candidate {r})" for i, r in enumerate(rules, start=1)))


# ---------------------------------------------------------------- select, reject, prefer


def test_select_keeps_only_what_satisfies_it(tmp_path: Path) -> None:
    f = goal_rules(tmp_path, "(clean ?r) :select (lit ?r)")
    out = check_rules(f, TOY, "goal", state=STATE,
                      candidates=["(clean hall)", "(clean kitchen)"])
    assert out.kept == ["(clean kitchen)"] and out.fired == ["r1"]


def test_a_select_that_would_keep_none_is_skipped(tmp_path: Path) -> None:
    f = goal_rules(tmp_path, "(clean ?r) :select (lit ?r)")
    out = check_rules(f, TOY, "goal", state="(lit yard)",
                      candidates=["(clean hall)", "(clean kitchen)"])
    assert out.kept == ["(clean hall)", "(clean kitchen)"] and out.fired == []


def test_selects_narrow_in_file_order(tmp_path: Path) -> None:
    # r1 keeps kitchen and hall; r2 would keep only yard among those: none, so it is skipped.
    f = goal_rules(tmp_path, "(clean ?r) :select (not (= ?r yard))",
                   "(clean ?r) :select (= ?r yard)", "(clean ?r) :select (= ?r hall)")
    out = check_rules(f, TOY, "goal", state=STATE,
                      candidates=["(clean yard)", "(clean kitchen)", "(clean hall)"])
    assert out.kept == ["(clean hall)"] and out.fired == ["r1", "r3"]


def test_a_select_applies_only_to_candidates_matching_its_pattern(tmp_path: Path) -> None:
    f = goal_rules(tmp_path, "(clean ?r) :select true")
    out = check_rules(f, TOY, "goal", state=STATE,
                      candidates=["(lit hall)", "(clean kitchen)", "(not (lit yard))"])
    assert out.kept == ["(clean kitchen)"]


def test_rejects_drop_and_may_leave_none(tmp_path: Path) -> None:
    f = goal_rules(tmp_path, "(clean ?r) :reject (lit ?r)", "(clean ?r) :reject true")
    out = check_rules(f, TOY, "goal", state=STATE, candidates=["(clean hall)", "(clean kitchen)"])
    assert out.kept == [] and out.fired == ["r1", "r2"]


def test_prefer_keys_primary_secondary_then_given_order(tmp_path: Path) -> None:
    f = goal_rules(tmp_path, "(clean ?r) :prefer (not (lit ?r))",
                   "(clean ?r) :prefer (min (size ?r))")
    out = check_rules(f, TOY, "goal", state=STATE, functions=SIZES,
                      candidates=["(clean yard)", "(clean kitchen)", "(clean hall)"])
    # r1: hall and yard (unlit) first; r2 orders hall (20) before yard (no size: last).
    assert out.order == ["(clean hall)", "(clean yard)", "(clean kitchen)"]
    assert out.kept == ["(clean yard)", "(clean kitchen)", "(clean hall)"]
    ties = goal_rules(tmp_path, "(clean ?r) :prefer (lit ?r)")
    out = check_rules(ties, TOY, "goal", state="(lit yard)",
                      candidates=["(clean hall)", "(clean kitchen)", "(clean yard)"])
    assert out.order == ["(clean yard)", "(clean hall)", "(clean kitchen)"]  # stable


def test_prefer_max_and_select_min_keep_every_best(tmp_path: Path) -> None:
    f = goal_rules(tmp_path, "(clean ?r) :prefer (max (size ?r))")
    out = check_rules(f, TOY, "goal", state=STATE, functions=SIZES,
                      candidates=["(clean kitchen)", "(clean yard)", "(clean hall)"])
    assert out.order == ["(clean hall)", "(clean kitchen)", "(clean yard)"]
    f = goal_rules(tmp_path, "(clean ?r) :select (min (size ?r))")
    out = check_rules(f, TOY, "goal", state=STATE,
                      functions={"(size kitchen)": 10, "(size hall)": 10, "(size yard)": 30},
                      candidates=["(clean kitchen)", "(clean yard)", "(clean hall)"])
    assert out.kept == ["(clean kitchen)", "(clean hall)"]


def test_min_keys_are_lexicographic(tmp_path: Path) -> None:
    f = goal_rules(tmp_path, "(clean ?r) :prefer (min (if (lit ?r) 0 1) (- (size ?r)))")
    out = check_rules(f, TOY, "goal", state="(lit hall) (lit yard)",
                      functions={"(size kitchen)": 10, "(size hall)": 20, "(size yard)": 30},
                      candidates=["(clean kitchen)", "(clean hall)", "(clean yard)"])
    assert out.order == ["(clean yard)", "(clean hall)", "(clean kitchen)"]


def test_if_is_existential_and_a_key_is_the_best_over_its_bindings(tmp_path: Path) -> None:
    # A room's key: the smallest room it has a door to.
    f = goal_rules(tmp_path, "(clean ?r) :if (door ?r ?x) :prefer (min (size ?x))")
    out = check_rules(f, TOY, "goal", state=STATE + " (door hall kitchen)",
                      functions={"(size kitchen)": 10, "(size hall)": 20, "(size yard)": 5},
                      candidates=["(clean kitchen)", "(clean hall)", "(clean yard)"])
    assert out.order == ["(clean hall)", "(clean kitchen)", "(clean yard)"]
    f = goal_rules(tmp_path, "(clean ?r) :if (door ?r ?x) :select (lit ?x)")
    out = check_rules(f, TOY, "goal", state="(door hall kitchen) (door hall yard) (lit yard)",
                      candidates=["(clean kitchen)", "(clean hall)"])
    assert out.kept == ["(clean hall)"]


# ---------------------------------------------------------------- formulas


FORMULAS = [
    ("(lit ?r)", True),
    ("(not (lit ?r))", False),
    ("(and (lit ?r) (door ?r hall))", True),
    ("(or (lit hall) (door ?r hall))", True),
    ("(imply (lit ?r) (exists (?i - item) (and (at ?i hall) (heavy ?i))))", False),
    ("(exists (?i - item) (at ?i ?r))", True),
    ("(forall (?i - item) (imply (at ?i ?r) (heavy ?i)))", True),
    ("(forall (?i - item) (heavy ?i))", False),
    ("(exists (?x - room) (not (lit ?x)))", True),
    ("(exists (?x - room) (and (door ?r ?x) (not (lit ?x))))", True),
    ("(forall (?x - room) (exists (?y - room) (or (door ?x ?y) (door ?y ?x))))", True),
    ("(= (count (?x - room) (door ?r ?x)) 1)", True),
    ("(= (count (?x - room) (not (lit ?x))) 2)", True),
    ("(= (sum (?x - room) (lit ?x) (size ?x)) 10)", True),
    ("(= (minimum (?x - room) (or (= ?x ?r) (door ?r ?x)) (size ?x)) 10)", True),
    ("(= (maximum (?x - room) (exists (?y - room) (door ?x ?y)) (size ?x)) 20)", True),
    ("(< (size yard) 100)", False),  # undefined: comparisons are false
    ("(not (< (size yard) 100))", True),
    ("(= (minimum (?x - room) (and (lit ?x) (door ?x yard)) (size ?x)) 0)", False),  # of nothing
    ("(= (abs (- (size ?r) (size hall))) 10)", True),
    ("(= (/ (size ?r) 0) 1)", False),  # division by zero: undefined
    ("(= (/ (size hall) (size ?r)) 2)", True),
    ("(= (if (lit hall) 1 2) 2)", True),
    ("(= (scale) 3)", True),  # a function of no argument
    ("(> (if (lit ?r) 1e999 0) 5)", True),  # an infinite constant
    ("(< (if (lit hall) 0 (if (= ?r hall) (size yard) (size ?r))) 11)", True),
    ("(and (= (+ 1 2 3) (* 2 3)) (= (- 5) -5) (>= 2 2) (<= 1 2) (> 3 2) (!= 1 2))", True),
    ("(exists (?i - item) (goal (at ?i yard)))", True),
    ("(exists (?i - item) (goal (at ?i hall)))", False),
    ("(exists (?i - item) (pending (at ?i yard)))", True),
    ("(exists (?x - room) (pending (clean ?x)))", True),
    ("(pending (clean ?r))", False),
    ("(goal (not (lit yard)))", True),
    ("(pending (not (lit yard)))", False),  # yard is not lit: that goal holds
    ("(current-goal (clean ?r))", True),
    ("(current-goal (lit ?r))", False),
    ("(on-stack (lit hall))", True),
    ("(on-stack (lit ?r))", False),
    # joins: constants, repeated variables, statics, goal references as generators
    ("(exists (?x - room) (door ?x ?x))", False),
    ("(exists (?x - room) (and (door hall ?x) (lit ?x)))", False),
    ("(exists (?x - room) (and (door ?x hall) (lit ?x)))", True),
    ("(exists (?i - item ?x - room) (and (door ?r ?x) (at ?i ?x)))", True),
    ("(exists (?i - item) (and (at ?i ?r) (not (heavy ?i))))", False),
    ("(exists (?x - room) (on-stack (lit ?x)))", True),
    ("(exists (?x - room) (current-goal (clean ?x)))", True),
    ("(exists (?x - room) (and (pending (clean ?x)) (door ?x yard)))", True),
    ("(exists (?i - item) (and (pending (at ?i yard)) (heavy ?i)))", True),
    ("(exists (?x - room) (and (lit ?x) (exists (?y - room) (door ?x ?y)) (= ?x ?r)))", True),
    ("(exists (?x - room) (and (= ?x ?r) (lit ?x)))", True),  # bound by the equality
    ("(exists (?x - room) (and (= ?r ?x) (not (lit ?x))))", False),
    ("(exists (?x - room ?y - room) (and (door ?r ?x) (= ?y ?x) (lit ?y)))", False),
    ("(!= ?r hall)", True),
    ("(= hall hall)", True),
    ("true", True),
    ("(and)", True),
    ("(or)", False),
    ("(not (and (lit ?r) (or)))", True),
    ("false", False),
]


@pytest.mark.parametrize("joins", ["source", "closures"])
@pytest.mark.parametrize(("formula", "expected"), FORMULAS, ids=[f for f, _ in FORMULAS])
def test_formula(tmp_path: Path, formula: str, expected: bool, joins: str,
                 monkeypatch: pytest.MonkeyPatch) -> None:
    """Each formula, with conjunctions as generated source and as closures alone."""
    monkeypatch.setattr(evaluate, "SOURCE_JOINS", joins == "source")
    f = goal_rules(tmp_path, f"(clean ?r) :select {formula}")
    out = check_rules(f, TOY, "goal", state=STATE, goals=GOALS, functions=SIZES,
                      goal="(clean kitchen)", stack="(lit hall)",
                      candidates=["(clean kitchen)", "(lit yard)"])
    assert bool(out.fired) is expected


def test_derived_definitions_expand_without_capture(tmp_path: Path) -> None:
    f = rule_file(tmp_path, """
  (:derived (has-item ?r - room) (exists (?i - item) (at ?i ?r)))
  (:derived (neighbours ?r - room) (count (?i - room) (door ?r ?i)))
  (:rule r :choice goal :candidate (clean ?i)
    :select (and (has-item ?i) (= (neighbours ?i) 1)))""")
    out = check_rules(f, TOY, "goal", state=STATE, candidates=["(clean hall)", "(clean yard)"])
    assert out.kept == ["(clean hall)"]


# ---------------------------------------------------------------- the other choice points


def test_operator_choice_with_a_goal_pattern(tmp_path: Path) -> None:
    f = rule_file(tmp_path, "(:rule no-throwing-heavy :choice operator :candidate throw "
                            ":goal (at ?i ?r) :reject (heavy ?i))")
    heavy = check_rules(f, TOY, "operator", state=STATE, goal="(at box hall)",
                        candidates=["throw", "carry"])
    light = check_rules(f, TOY, "operator", state=STATE, goal="(at ball yard)",
                        candidates=["throw", "carry"])
    assert heavy.kept == ["carry"] and light.kept == ["throw", "carry"]


def test_bindings_choice_over_operator_parameters(tmp_path: Path) -> None:
    f = rule_file(tmp_path, "(:rule from-lit :choice bindings :candidate (carry ?i ?a ?b) "
                            ":goal (at ?i ?b) :prefer (lit ?a))")
    out = check_rules(f, TOY, "bindings", state="(lit hall)", goal="(at box yard)",
                      candidates=["(carry box kitchen yard)", "(carry box hall yard)"])
    assert out.order == ["(carry box hall yard)", "(carry box kitchen yard)"]


def test_apply_choice_select_applies_and_reject_defers(tmp_path: Path) -> None:
    f = rule_file(tmp_path, """
  (:rule apply-sweeps :choice apply :candidate (sweep ?r) :select true)
  (:rule defer-dark :choice apply :candidate (sweep ?r) :reject (not (lit hall)))""")
    dark = check_rules(f, TOY, "apply", state=STATE, candidates=["(sweep kitchen)"])
    lit = check_rules(f, TOY, "apply", state="(lit hall)", candidates=["(sweep kitchen)"])
    assert dark.apply is False and dark.fired == ["apply-sweeps", "defer-dark"]  # reject wins
    assert lit.apply is True and lit.fired == ["apply-sweeps"]
    other = check_rules(f, TOY, "apply", state=STATE, candidates=["(light yard)"])
    assert other.apply is True and other.fired == []  # no rule: the fallback applies


def test_check_rule_runs_one_rule_alone(tmp_path: Path) -> None:
    f = goal_rules(tmp_path, "(clean ?r) :select (lit ?r)", "(clean ?r) :reject true")
    out = check_rule(f, TOY, "r1", state=STATE, candidates=["(clean hall)", "(clean kitchen)"])
    assert out.kept == ["(clean kitchen)"] and out.fired == ["r1"]
    with pytest.raises(InputError, match="no rule 'r3'"):
        check_rule(f, TOY, "r3", state=STATE, candidates=[])


def test_unknown_names_in_a_hand_built_state_are_reported(tmp_path: Path) -> None:
    f = goal_rules(tmp_path, "(clean ?r) :select (lit ?r)")
    with pytest.raises(InputError, match="unknown predicate 'litt'"):
        check_rules(f, TOY, "goal", state="(litt hall)", candidates=["(clean hall)"])
    with pytest.raises(InputError, match="'at' takes 2 arguments"):
        check_rules(f, TOY, "goal", state="(at hall)", candidates=["(clean hall)"])


def test_constants_make_effects_unmatchable(tmp_path: Path) -> None:
    f = rule_file(tmp_path, "(:rule r :choice bindings :candidate (fetch ?i) :goal (at ?i yard) "
                            ":select true)")
    with pytest.raises(InputError, match="no effect of 'fetch' matches this :goal") as e:
        load_rules(f, TOY)
    assert (e.value.line, e.value.col) == (2, 55)


# ---------------------------------------------------------------- in the engine


PROBLEM = """(define (problem p) (:domain toy)
  (:objects kitchen - room box ball - item)
  (:init (at ball kitchen) (door kitchen hall) (door hall yard) (lit kitchen) (= (total-cost) 0))
  (:goal (and (at ball yard) (clean kitchen)))
  (:metric minimize (total-cost)))"""


def toy_task(tmp_path: Path) -> Task:
    p = tmp_path / "p.pddl"
    p.write_text(PROBLEM, encoding="utf-8")
    return task_from_up(parse_problem(TOY, p))


@pytest.mark.parametrize("strategy", ["dfs", "gbfs"])
def test_rules_steer_the_engine_and_count_firings(tmp_path: Path, strategy: str) -> None:
    task = toy_task(tmp_path)
    f = rule_file(tmp_path, """
  (:rule prefer-throwing :choice operator :candidate throw :goal (at ?i ?r) :select true)
  (:rule sweep-first :choice goal :candidate (clean ?r) :prefer true)""")
    policy = RulePolicy(load_rules(f, TOY), trace=True)
    res = plan(task, strategy, policy=policy, improve=False)
    assert res.status is Status.SOLVED
    assert [a.name for a in res.plan] == ["sweep", "throw"]
    assert policy.firings["prefer-throwing"] >= 1 and policy.firings["sweep-first"] >= 1
    assert policy.trace and any(d.choice is Choice.OPERATOR and d.after == ("throw",)
                                for d in policy.trace)
    text = format_trace(policy.trace, only_fired=True)
    assert "operator for (at ball yard): carry throw -> throw  [prefer-throwing: kept 1 of 2]" \
        in text


def test_rules_that_reject_everything_leave_the_engine_complete(tmp_path: Path) -> None:
    task = toy_task(tmp_path)
    f = rule_file(tmp_path, """
  (:rule no-goals :choice goal :candidate (at ?i ?r) :reject true)
  (:rule no-goals2 :choice goal :candidate (clean ?r) :reject true)""")
    res = plan(task, "dfs", policy=RulePolicy(load_rules(f, TOY)), improve=False)
    assert res.status is Status.SOLVED  # the search falls back to every applicable action


def test_the_trace_is_capped(tmp_path: Path) -> None:
    f = goal_rules(tmp_path, "(clean ?r) :prefer true")
    policy = RulePolicy(load_rules(f, TOY), trace=True, trace_limit=2)
    plan(toy_task(tmp_path), "dfs", policy=policy, improve=False)
    assert policy.trace is not None and len(policy.trace) == 2


# ---------------------------------------------------------------- evaluation cost


class _Dist(Mapping[tuple[str, tuple[str, ...]], float]):
    lookups = 0

    def __getitem__(self, key: tuple[str, tuple[str, ...]]) -> float:
        self.lookups += 1
        (_, ra, ca), (_, rb, cb) = (k.split("-") for k in key[1])
        if key[1][0] == key[1][1]:
            raise KeyError(key)
        return float(abs(int(ra) - int(rb)) + abs(int(ca) - int(cb)))

    def __iter__(self) -> Iterator[tuple[str, tuple[str, ...]]]:
        return iter(())

    def __len__(self) -> int:
        return 0


def test_joins_follow_facts_not_objects_on_a_200x200_board(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The nearest-block rule over 100 goals on 40,000 cells and 10,000 blocks: joining on
    (on ?l ?b) touches a letter's blocks; enumerating cells would take minutes."""
    n, letters = 200, "abcdefghijkl"
    cells = [f"c-{r}-{c}" for r in range(n) for c in range(n)]
    facts: list[tuple[str, ...]] = [("arm-at", cells[0]), ("hand-empty",)]
    facts += [("on", letters[i % 12], cells[i * 4]) for i in range(10_000)]
    facts += [("empty", c) for i, c in enumerate(cells) if i % 4]
    goal = [("on", letters[i % 12], cells[i * 4 + 1]) for i in range(10_000)]
    objects: dict[str, str | None] = {c: "cell" for c in cells}
    objects.update({x: "letter" for x in letters})
    domain = task_from_up(__import__("vgp.pddl", fromlist=["x"]).parse_domain(MIXED))
    dist = _Dist()
    task = Task("big", "mixed_pieces", domain.operators, objects, domain.type_parents,
                frozenset(facts), tuple(goal), (), dist, True)
    all_facts = facts + goal
    gt = GroundTask(task, all_facts, {a: i for i, a in enumerate(all_facts)}, [],
                    frozenset(range(len(facts))), frozenset(range(len(facts), len(all_facts))),
                    frozenset())
    rules = load_rules(HERE.parent.parent / "domains/mixed_pieces.rules", MIXED)
    policy = RulePolicy(rules)
    candidates = list(range(len(facts), len(facts) + 100))
    enumerated: list[str | None] = []  # the types whose objects the decision runs through
    objects_of = Task.objects_of
    monkeypatch.setattr(Task, "objects_of",
                        lambda self, t: enumerated.append(t) or objects_of(self, t))
    kept = policy.decide(Choice.GOAL, Context(gt, gt.init, None), None, candidates)
    assert kept == [len(facts)]  # (on a c-0-1): block a at c-0-0 under the arm, one cell off
    # the work, not its time (1.3 s at load 8 on 2 cores): no cell enumerated, and fewer
    # distances looked up than there are cells (10,008 here)
    assert "cell" not in enumerated and dist.lookups < len(cells), (enumerated, dist.lookups)


def test_a_shared_key_prefix_does_not_hide_defined_keys(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Keys shared by a candidate group are evaluated once, but where every binding with the
    group's best prefix leaves a later key undefined, the other bindings still count: the
    outcome is the per-candidate evaluation's."""
    from vgp.rules import policy as policy_mod

    f = goal_rules(tmp_path, "(at ?i ?r) :if (door ?r ?x) :select (min (size ?x) (if (and "
                             "(= ?x hall) (heavy ?i)) (size yard) (if (heavy ?i) 1 2)))")
    state = ("(door kitchen hall) (door kitchen kitchen) (door hall kitchen) (heavy box) "
             "(at box yard) (at ball yard)")

    def kept() -> list[str]:
        return check_rules(f, TOY, "goal", state=state,
                           functions={"(size kitchen)": 20, "(size hall)": 10},
                           candidates=["(at box kitchen)", "(at ball hall)"]).kept

    shared = kept()
    init = policy_mod.Program.__init__

    def per_candidate(self: policy_mod.Program, *args: object) -> None:
        init(self, *args)  # type: ignore[arg-type]
        self.shared = 0

    monkeypatch.setattr(policy_mod.Program, "__init__", per_candidate)
    assert shared == kept() == ["(at box kitchen)"]


@pytest.mark.parametrize("joins", ["source", "closures"])
def test_empty_conjunction_and_disjunction(joins: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """The loader folds (and)/(or) into true/false; the engines build empty ones themselves
    (the lifted planner's conjunction of no constraints)."""
    from vgp.gps import ground
    from vgp.model.mixed_pieces import generate
    from vgp.planning import task_from_data
    from vgp.rules.ast import And, Or
    from vgp.rules.evaluate import Evaluator, View

    monkeypatch.setattr(evaluate, "SOURCE_JOINS", joins == "source")
    gt = ground(task_from_data(MIXED, generate(2, 2, 2, 2, 0).problem()))
    ev = Evaluator(gt, {})
    view = View(gt.init)
    assert ev.test(And((), frozenset()), frozenset())({}, view) is True
    assert ev.test(Or((), frozenset()), frozenset())({}, view) is False
    assert list(ev.gen(And((), frozenset()), frozenset())({}, view)) == [{}]


def test_a_group_shortcut_still_matches_the_goal(tmp_path: Path) -> None:
    """A candidate whose pattern disagrees with the goal's bindings gets no key, even when
    its :if group (which does not mention the shared variable) was worked out for another."""
    f = goal_rules(tmp_path, "(lit ?r) :goal (clean ?r) :if (door ?y ?x) "
                             ":select (min (size ?x))")
    out = check_rules(f, TOY, "goal", state=STATE, functions=SIZES, goal="(clean kitchen)",
                      candidates=["(lit kitchen)", "(lit hall)"])
    assert out.kept == ["(lit kitchen)"]
