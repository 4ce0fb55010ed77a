"""The means-ends engine on tiny hand-made domains, against a brute-force optimum."""

from __future__ import annotations

import heapq
from pathlib import Path

import pytest

from tests.conftest import write
from vgp.gps import Context, EstimatePolicy, Status, dfs, gbfs, ground, means_ends
from vgp.gps.engine import plan
from vgp.gps.from_up import task_from_up
from vgp.gps.ground import GroundTask
from vgp.model.mixed_pieces import generate
from vgp.pddl import parse_problem
from vgp.planning import task_from_data

ROOT = Path(__file__).resolve().parent.parent

SWITCHES = """
(define (domain switches)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types light)
  (:predicates (on ?l - light) (power) (broken ?l - light))
  (:action power-up :parameters () :precondition (not (power)) :effect (power))
  (:action switch :parameters (?l - light)
    :precondition (and (power) (not (on ?l)) (not (broken ?l))) :effect (on ?l))
  (:action swap :parameters (?a ?b - light)
    :precondition (and (on ?a) (not (= ?a ?b))) :effect (and (not (on ?a)) (on ?b))))
"""


def switches(tmp_path: Path, init: str, goal: str) -> GroundTask:
    d = write(tmp_path / "d.pddl", SWITCHES)
    p = write(tmp_path / "p.pddl", f"""
(define (problem p) (:domain switches) (:objects l1 l2 l3 - light)
  (:init {init}) (:goal (and {goal})))""")
    return ground(task_from_up(parse_problem(d, p)))


@pytest.mark.parametrize("search", [gbfs, dfs])
def test_subgoals_on_missing_preconditions(tmp_path: Path, search: object) -> None:
    gt = switches(tmp_path, "", "(on l1) (on l2)")
    res = search(gt)  # type: ignore[operator]
    assert res.status is Status.SOLVED
    names = [a.name for a in res.plan]
    assert names[0] == "power-up"  # the missing precondition was subgoaled first
    assert {str(a) for a in res.plan} >= {"(switch l1)", "(switch l2)"}


def test_negative_preconditions_and_equality_respected(tmp_path: Path) -> None:
    gt = switches(tmp_path, "(power) (broken l1)", "(on l1)")
    res = gbfs(gt)
    assert res.status is Status.SOLVED
    # l1 is broken: it can only be lit by swapping from another light (a != b).
    assert [a.name for a in res.plan] == ["switch", "swap"]
    assert res.plan[-1].args[1] == "l1" and res.plan[-1].args[0] != "l1"


@pytest.mark.parametrize("search", [gbfs, dfs])
def test_exhausted_space_is_reported_unsolvable(tmp_path: Path, search: object) -> None:
    d = write(tmp_path / "d.pddl", """
(define (domain trap) (:requirements :strips)
  (:predicates (a) (b) (c))
  (:action ab :parameters () :precondition (a) :effect (and (b) (not (a))))
  (:action ba :parameters () :precondition (b) :effect (and (a) (not (b))))
  (:action bc :parameters () :precondition (and (a) (b)) :effect (c)))""")
    p = write(tmp_path / "p.pddl", "(define (problem p) (:domain trap) (:init (a)) (:goal (c)))")
    gt = ground(task_from_up(parse_problem(d, p)))
    res = search(gt)  # type: ignore[operator]
    assert res.status is Status.UNSOLVABLE
    assert res.nodes == 2  # both reachable states were expanded


def test_limits_give_up_apart_from_unsolvable() -> None:
    sc = generate(4, 4, 8, 3, seed=3)
    task = task_from_data(ROOT / "domains/mixed_pieces.pddl", sc.problem())
    res = plan(task, node_limit=2, improve=False)
    assert res.status is Status.TIMEOUT


def test_goal_loops_are_cut(tmp_path: Path) -> None:
    # p needs q, q needs p: the descent must not recurse forever and still find the way via r.
    d = write(tmp_path / "d.pddl", """
(define (domain loop) (:requirements :strips)
  (:predicates (p) (q) (r))
  (:action make-p :parameters () :precondition (q) :effect (p))
  (:action make-q :parameters () :precondition (p) :effect (q))
  (:action make-q2 :parameters () :precondition (r) :effect (q))
  (:action make-r :parameters () :precondition () :effect (r)))""")
    prob = write(tmp_path / "p.pddl", "(define (problem x) (:domain loop) (:init) (:goal (p)))")
    gt = ground(task_from_up(parse_problem(d, prob)))
    leaves = means_ends(Context(gt, gt.init, None), EstimatePolicy())
    assert [gt.actions[i].name for i in leaves] == ["make-r"]
    res = dfs(gt)
    assert [a.name for a in res.plan] == ["make-r", "make-q2", "make-p"]


class RejectSwap(EstimatePolicy):
    def operators(self, ctx: Context, goal: int, candidates: list[str]) -> list[str]:
        return [c for c in candidates if c != "swap"]


def test_policy_plugs_into_operator_choice(tmp_path: Path) -> None:
    gt = switches(tmp_path, "(power) (on l2)", "(on l1)")
    default = dfs(gt)
    assert [str(a) for a in default.plan] == ["(swap l2 l1)"]  # ties go in name order
    steered = dfs(gt, RejectSwap())
    assert [str(a) for a in steered.plan] == ["(switch l1)"]


def optimum(gt: GroundTask) -> int:
    """Uniform-cost search: the naive reference the engine is checked against."""
    best = {gt.init: 0}
    heap: list[tuple[int, int, frozenset[int]]] = [(0, 0, gt.init)]
    tie = 1
    while heap:
        g, _, s = heapq.heappop(heap)
        if g > best[s]:
            continue
        if gt.is_goal(s):
            return g
        for i, a in enumerate(gt.actions):
            if gt.applicable(s, i):
                t = gt.apply(s, i)
                if g + a.cost < best.get(t, 1 << 60):
                    best[t] = g + a.cost
                    heapq.heappush(heap, (g + a.cost, tie, t))
                    tie += 1
    raise AssertionError("no plan")


@pytest.mark.parametrize("seed", range(6))
def test_mixed_pieces_plans_against_brute_force_optimum(seed: int) -> None:
    sc = generate(2, 3, 3, 2, seed=seed)
    task = task_from_data(ROOT / "domains/mixed_pieces.pddl", sc.problem())
    res = plan(task)
    gt = ground(task)
    opt = optimum(gt)
    assert res.status is Status.SOLVED
    assert res.cost is not None and res.first_cost is not None
    assert opt <= res.cost <= res.first_cost


@pytest.mark.parametrize("seed", range(6))
def test_h_max_never_exceeds_the_optimum(seed: int) -> None:
    from vgp.gps.heuristics import h_max

    sc = generate(2, 3, 3, 2, seed=seed)
    gt = ground(task_from_data(ROOT / "domains/mixed_pieces.pddl", sc.problem()))
    lb = h_max(gt, gt.init)
    assert 0 < lb <= optimum(gt)
    assert h_max(gt, gt.goal | gt.init) == 0  # nothing left to do: no cost


def test_h_max_of_an_unreachable_goal_is_infinite(tmp_path: Path) -> None:
    from vgp.gps.heuristics import h_max

    gt = switches(tmp_path, "(broken l1) (broken l2) (broken l3)", "(on l1)")
    assert h_max(gt, gt.init) == float("inf")


def test_same_seed_same_plan() -> None:
    sc = generate(5, 5, 8, 3, seed=11)
    task = task_from_data(ROOT / "domains/mixed_pieces.pddl", sc.problem())
    assert plan(task).plan == plan(task).plan


def test_anytime_improves_to_the_proven_optimum() -> None:
    # data3-3-1 of the Caserta set: 6 relocations is optimal (benchmarks/caserta/optima.tsv).
    from vgp.model.brp import read_caserta

    sc = read_caserta(ROOT / "benchmarks/caserta/3x3/data3-3-1.dat")
    task = task_from_data(ROOT / "domains/port.pddl", sc.problem())
    # Phases 0-2 end by themselves below the budget (at 2,686 rewrites), then phase 3's
    # weighted A* rounds finish (17 s in all at load 9 on 2 cores): the limit is a safety net.
    first = plan(task, time_limit=600)
    better = plan(task, time_limit=600, anytime=True, anytime_budget=100_000)
    assert better.status is Status.SOLVED and better.cost is not None
    assert better.cost == 6 <= (first.cost or 0)
    assert better.decisions["anytime-rounds"] >= 1
