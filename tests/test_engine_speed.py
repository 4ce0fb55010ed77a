"""Planner speed machinery: the compiled grounder, grounding reuse for replanning (a
:class:`~vgp.planning.PlanningSession` that caches groundings) and the lazily computed
estimate under control rules."""

from __future__ import annotations

import itertools
import random
from pathlib import Path
from typing import Any

import pytest

from tests.conftest import write
from vgp.gps import Context, EstimatePolicy, dfs, ground, heuristics
from vgp.gps import search as search_mod
from vgp.gps.from_up import task_from_up
from vgp.gps.ground import rebase
from vgp.gps.task import Task, is_var, substitute
from vgp.model.mixed_pieces import MixedPiecesScenario, generate
from vgp.model.problem import ProblemData
from vgp.pddl import parse_problem
from vgp.planning import (
    Outcome,
    PlanningSession,
    PlanOptions,
    Problem,
    domain_file,
    plan,
    task_from_data,
)
from vgp.planning.validate import validate
from vgp.replan.disturb import mixed_grid
from vgp.rules import RulePolicy, load_rules, rules_for_domain

MIXED = domain_file("mixed_pieces")

TOY = """
(define (domain toy)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types place thing - object robot - thing)
  (:constants home - place)
  (:predicates (at ?t - thing ?p - place) (link ?a ?b - place) (blocked ?p - place)
               (marked ?p - place) (free))
  (:action go :parameters (?r - robot ?a ?b - place)
    :precondition (and (at ?r ?a) (link ?a ?b) (not (blocked ?b)) (not (= ?a ?b)))
    :effect (and (not (at ?r ?a)) (at ?r ?b)))
  (:action mark :parameters (?r - robot ?p - place ?q - place)
    :precondition (and (at ?r ?p) (free) (not (= ?q home)) (= ?p ?p))
    :effect (marked ?q))
  (:action home-run :parameters (?r - robot)
    :precondition (at ?r home) :effect (and (free) (not (at ?r home)))))
"""


def _brute_force(task: Task) -> set[tuple[str, tuple[str, ...]]]:
    """Relaxed reachability by enumerating every typed binding: slow, obviously right."""
    statics = task.static_predicates()
    reached = set(task.init)
    out: set[tuple[str, tuple[str, ...]]] = set()
    changed = True
    while changed:
        changed = False
        for op in task.operators:
            domains = [task.objects_of(t) for _, t in op.params]
            for values in itertools.product(*domains):
                b = dict(zip(op.variables, values, strict=True))
                def val(t: str, b: dict[str, str] = b) -> str:
                    return b[t] if is_var(t) else t
                if any(val(x) == val(y) for x, y in op.neq):
                    continue
                if any(val(x) != val(y) for x, y in op.eq):
                    continue
                if not all(substitute(p, b) in reached for p in op.pre):
                    continue
                if any(substitute(n, b) in task.init for n in op.neg if n[0] in statics):
                    continue
                key = (op.name, tuple(values))
                if key not in out:
                    out.add(key)
                    for a in op.add:
                        if substitute(a, b) not in reached:
                            reached.add(substitute(a, b))
                            changed = True
    return out


def test_grounding_equals_brute_force_reachability(tmp_path: Path) -> None:
    d = write(tmp_path / "d.pddl", TOY)
    p = write(tmp_path / "p.pddl", """
(define (problem p) (:domain toy)
  (:objects r1 r2 - robot box - thing a b c d - place)
  (:init (at r1 a) (at box b) (link a b) (link b a) (link b c) (link c home) (link home d)
         (link a a) (blocked d))
  (:goal (and (marked c))))""")
    task = task_from_up(parse_problem(d, p))
    gt = ground(task)
    got = {(a.name, a.args) for a in gt.actions}
    assert got == _brute_force(task)
    assert ("go", ("r1", "home", "d")) not in got  # a static negative precondition
    assert ("go", ("r1", "a", "a")) not in got  # inequality
    assert not any(a.name == "mark" and a.args[2] == "home" for a in gt.actions)
    assert any(a.name == "mark" and a.args[0] == "r1" for a in gt.actions)
    assert not any(a.args[0] == "r2" for a in gt.actions)  # r2 is nowhere: never moves
    for a in gt.actions:  # every precondition of a ground action is reachable
        assert a.pre <= {gt.fact_id[f] for f in gt.facts if f in task.init} | {
            f for x in gt.actions for f in x.add}


def _plan(session: PlanningSession, data: ProblemData) -> Outcome:
    """A replanner's call: the one planning path with a grounding cache, unvalidated."""
    return plan(Problem.from_data(MIXED, data), PlanOptions(time_limit=None, validate=False),
                session)


def _valid(data: ProblemData, plan_out: Outcome) -> bool:
    problem = Problem(MIXED, task_from_data(MIXED, data), data)
    return validate(problem.validation_problem(plan_out.plan), plan_out.plan).valid


def test_planner_reuses_its_grounding_for_a_replan() -> None:
    sc = generate(5, 5, 8, 4, seed=2)
    planner = PlanningSession(cache_groundings=True)
    first = _plan(planner, sc.problem())
    assert first.status == "solved" and _valid(sc.problem(), first)
    assert (planner.grounded, planner.reused) == (1, 0)
    mixed = sc.problem(mixed_grid(sc, sc.goal, 3, seed=1), arm=(4, 4))
    again = _plan(planner, mixed)
    assert again.status == "solved" and _valid(mixed, again)
    assert (planner.grounded, planner.reused) == (1, 1)
    assert "validated_by" not in again.extra and again.time_s > 0


def test_planner_grounds_again_outside_the_reachable_facts() -> None:
    sc = MixedPiecesScenario(3, 3, 0.05, (0, 0), (("A", None, None), (None,) * 3, (None,) * 3),
                             ((None, None, "A"), (None,) * 3, (None,) * 3))
    data = sc.problem()
    data.objects["letter"] = ["a", "z"]  # a letter no block carries: nothing of it reachable
    planner = PlanningSession(cache_groundings=True)
    assert _plan(planner, data).status == "solved"
    with_z = sc.problem((("A", None, None), (None, "Z", None), (None,) * 3))
    assert with_z.objects["letter"] == ["a", "z"]
    out = _plan(planner, with_z)
    assert out.status == "solved" and _valid(with_z, out)
    assert (planner.grounded, planner.reused) == (2, 0)
    # Another board: other objects, never reused.
    assert _plan(planner, generate(4, 4, 5, 3, seed=1).problem()).status == "solved"
    assert planner.grounded == 3


def test_rebase_refuses_other_costs() -> None:
    sc = generate(4, 4, 5, 3, seed=4)
    task = task_from_data(MIXED, sc.problem())
    gt = ground(task)
    same = task_from_data(MIXED, sc.problem())
    assert rebase(gt, same) is not None
    other = MixedPiecesScenario(sc.rows, sc.cols, 0.07, sc.arm, sc.initial, sc.goal)
    assert rebase(gt, task_from_data(MIXED, other.problem())) is None


def _rules_policy(lazy: bool) -> RulePolicy:
    path = rules_for_domain(MIXED)
    assert path is not None
    return RulePolicy(load_rules(path, MIXED), lazy_estimate=lazy)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_lazy_estimate_keeps_the_rules_plan(seed: int, monkeypatch: pytest.MonkeyPatch) -> None:
    gt = ground(task_from_data(MIXED, generate(6, 6, 14, 5, seed).problem()))
    calls = [0]

    def counting(real: Any) -> Any:
        def wrapped(*args: Any, **kw: Any) -> Any:
            calls[0] += 1
            return real(*args, **kw)
        return wrapped

    monkeypatch.setattr(search_mod, "h_add", counting(heuristics.h_add))
    monkeypatch.setattr(search_mod, "h_add_costs", counting(heuristics.h_add_costs))
    eager = dfs(gt, _rules_policy(False))
    eager_calls, calls[0] = calls[0], 0
    lazy = dfs(gt, _rules_policy(True))
    assert lazy.steps == eager.steps and lazy.cost == eager.cost
    assert eager_calls >= eager.nodes  # eager: at every expanded state
    assert calls[0] < eager_calls / 4  # lazy: only where the rules leave a tie


def test_vectorised_h_add_costs_equal_h_add() -> None:
    gt = ground(task_from_data(MIXED, generate(5, 5, 9, 4, seed=5).problem()))
    rng = random.Random(0)
    state = gt.init
    for _ in range(25):
        assert heuristics.h_add_costs(gt, state).cost == heuristics.h_add(gt, state).cost
        app = [i for i in range(len(gt.actions)) if gt.applicable(state, i)]
        state = gt.apply(state, rng.choice(app))


def test_replan_near_the_goal_reuses_the_grounding_on_8x8() -> None:
    sc = generate(8, 8, 30, 8, seed=3)
    planner = PlanningSession(cache_groundings=True)
    assert _plan(planner, sc.problem()).status == "solved"
    for seed in range(3):
        data = sc.problem(mixed_grid(sc, sc.goal, 3, seed), arm=(seed, 7 - seed))
        out = _plan(planner, data)
        assert out.status == "solved" and out.nodes is not None
        assert out.nodes < 60, out.nodes  # a few blocks back: a short search, not a fresh one
    # Its time (issue 6: within 50 ms) is measured by bench/speed_mixed_pieces.py, not here.
    assert planner.reused == 3


@pytest.mark.parametrize("seed", [4, 5])
def test_set_at_a_time_selects_keep_the_rules_plan(
    seed: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    from vgp.rules.policy import Program

    gt = ground(task_from_data(MIXED, generate(6, 6, 16, 6, seed).problem()))
    policy = _rules_policy(True)
    fast = dfs(gt, policy)
    fast_selects = sum(1 for p in policy._programs(gt).values() if p.fast is not None)
    assert fast_selects >= 3  # move-from-arm, pick-the-occupant, pick-misplaced, ...
    monkeypatch.setattr(Program, "select_many", lambda self, env0, live, view, index=None: None)
    slow = dfs(gt, _rules_policy(True))
    assert fast.steps == slow.steps and fast.decisions == slow.decisions


def test_applicable_actions_in_their_historical_order() -> None:
    """Trigger-indexed successor generation yields what the scan over every precondition
    yielded, in the same order (search fallbacks and shortcut tie-breaks depend on it)."""
    gt = ground(task_from_data(MIXED, generate(5, 5, 10, 4, seed=6).problem()))

    def scan(state: frozenset[int]) -> list[int]:
        out = [i for i in gt.no_pre if not (gt.actions[i].neg & state)]
        seen: set[int] = set()
        for f in state:
            for i in gt.by_pre.get(f, ()):
                if i not in seen:
                    seen.add(i)
                    if gt.applicable(state, i):
                        out.append(i)
        return out

    rng = random.Random(3)
    state = gt.init
    for _ in range(40):
        expected = scan(state)
        assert list(search_mod.applicable(gt, state)) == expected
        state = gt.apply(state, rng.choice(expected))


TRAP = """
(define (domain trap)
  (:requirements :strips :typing :negative-preconditions)
  (:types light)
  (:constants l1 - light)
  (:predicates (key) (ready) (done) (on ?l - light))
  (:action finish :parameters () :precondition (and (key) (ready) (on l1)) :effect (done))
  (:action prep-bad :parameters () :effect (and (ready) (not (key))))
  (:action prep-good :parameters () :precondition (key) :effect (ready))
  (:action flip-on :parameters (?l - light) :precondition (not (on ?l)) :effect (on ?l))
  (:action flip-off :parameters (?l - light) :precondition (on ?l) :effect (not (on ?l))))
"""


class _TrapPolicy(EstimatePolicy):
    """Walks into the trap first: the operator that spoils the key before the good one."""

    lazy_estimate = True

    def operators(self, ctx: Context, goal: int, candidates: list[str]) -> list[str]:
        return sorted(candidates, key=lambda n: n != "prep-bad")


def test_lazy_estimate_still_leaves_dead_ends(tmp_path: Path) -> None:
    d = write(tmp_path / "d.pddl", TRAP)
    p = write(tmp_path / "p.pddl", """
(define (problem p) (:domain trap) (:objects l2 l3 l4 l5 l6 l7 - light)
  (:init (key)) (:goal (and (done))))""")
    gt = ground(task_from_up(parse_problem(d, p)))
    res = dfs(gt, _TrapPolicy())
    assert res.status.value == "solved" and [a.name for a in res.plan][-1] == "finish"
    assert "prep-good" in [a.name for a in res.plan]
    # Without the check the dead region (2^7 light settings without the key) is searched.
    assert res.nodes < 20, res.nodes


def _traced_plan(domain: Path, data: ProblemData) -> tuple[list[int], list[Any]]:
    path = rules_for_domain(domain)
    assert path is not None
    policy = RulePolicy(load_rules(path, domain), trace=True)
    res = dfs(ground(task_from_data(domain, data)), policy)
    assert res.status is search_mod.Status.SOLVED
    return res.steps, policy.trace or []


def _cases() -> list[tuple[Path, ProblemData]]:
    from vgp.model.port import generate_port

    return ([(MIXED, generate(6, 6, 16, 5, seed).problem()) for seed in (7, 8)]
            + [(domain_file("port"), generate_port(seed, large=2).problem()) for seed in (3, 4)])


@pytest.mark.parametrize("case", range(4))
def test_generated_joins_decide_as_the_closures_do(
    case: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Conjunctions compiled to source (vgp.rules.joins) against the closure form: the same
    plan, and at every decision the same candidates kept and rules fired."""
    from vgp.rules import evaluate

    domain, data = _cases()[case]
    fast = _traced_plan(domain, data)
    monkeypatch.setattr(evaluate, "SOURCE_JOINS", False)
    slow = _traced_plan(domain, data)
    assert fast == slow and len(fast[1]) > 20


@pytest.mark.parametrize("case", range(4))
def test_shared_keys_decide_as_per_candidate_keys(
    case: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Leading keys evaluated once per candidate group give every decision the per-candidate
    evaluation's outcome."""
    from vgp.rules.policy import Program

    domain, data = _cases()[case]
    fast = _traced_plan(domain, data)
    init = Program.__init__

    def no_sharing(self: Program, *args: Any) -> None:
        init(self, *args)
        self.shared = 0

    monkeypatch.setattr(Program, "__init__", no_sharing)
    slow = _traced_plan(domain, data)
    assert fast == slow


def test_grounding_in_chunks_is_the_same_grounding(monkeypatch: pytest.MonkeyPatch) -> None:
    """Actions are built a column per pattern, in chunks: any chunk size numbers the facts
    and lists the actions alike (ties in the search follow those numbers)."""
    import importlib

    ground_mod = importlib.import_module("vgp.gps.ground")  # the module, not the function
    task = task_from_data(MIXED, generate(4, 4, 6, 3, 2).problem())
    whole = ground(task)
    monkeypatch.setattr(ground_mod, "_CHUNK", 7)
    chunked = ground(task)
    assert chunked.facts == whole.facts and chunked.actions == whole.actions
    assert len(whole.actions) > 7 * 3
