"""The lifted engine's anytime search (vgp.rules.lifted.search) and what it stands on: undoing
an action, the descent's alternatives, the rule file's lower bound."""

from __future__ import annotations

import csv
import dataclasses
import time
from pathlib import Path

import pytest

from vgp.gps.replay import replay
from vgp.gps.task import Task
from vgp.model.brp import brp_scenario, min_max_relocations, parse_caserta
from vgp.model.port import PortScenario
from vgp.planning import domain_file, task_from_data
from vgp.rules import load_rules
from vgp.rules.lifted import LiftedPlanner, LiftedState, plan_lifted
from vgp.rules.lifted.search import discrepancy_search, plan_lifted_anytime

ROOT = Path(__file__).resolve().parent.parent
CASERTA = ROOT / "benchmarks" / "caserta"
DOMAIN = domain_file("port")
RULES = load_rules(ROOT / "domains" / "port.rules", DOMAIN)


def caserta(cls: str, k: int) -> list[list[int]]:
    path = CASERTA / cls / f"data{cls.replace('x', '-')}-{k}.dat"
    return parse_caserta(path.read_text(encoding="utf-8"), path)


def optimum(cls: str, k: int) -> int:
    with open(CASERTA / "optima.tsv", encoding="utf-8") as f:
        rows = dict(list(csv.reader(f, delimiter="\t"))[1:])
    return int(rows[f"data{cls.replace('x', '-')}-{k}.dat"])


def port_task(stacks: list[list[int]], name: str = "t") -> tuple[PortScenario, Task]:
    sc = brp_scenario(stacks, name)
    return sc, task_from_data(DOMAIN, sc.problem())


def snapshot(s: LiftedState) -> tuple[object, ...]:
    by_pos = {k: {v: set(at) for v, at in idx.items()} for k, idx in s._by_pos.items()}
    by_pos = {k: v for k, v in by_pos.items() if v}
    off = s.off_goal.atoms if s.off_goal is not None else None
    return (set(s.atoms), {p: set(a) for p, a in s.by_pred.items() if a}, by_pos, set(off or ()))


def test_undo_restores_the_state_its_indexes_and_the_pending_goals() -> None:
    _, task = port_task(caserta("4x4", 3))
    lp = LiftedPlanner(task, RULES)
    before = snapshot(lp.state), {k: set(v.atoms) for k, v in lp.ev.pending.items()}
    changes = []
    for _ in range(12):
        op, b = lp.leaves(1)[0]
        changes.append(lp.apply(op, b))
    assert snapshot(lp.state) != before[0]
    for ch in reversed(changes):
        lp.undo(ch)
    assert (snapshot(lp.state), {k: set(v.atoms) for k, v in lp.ev.pending.items()}) == before


def test_the_first_leaf_is_the_step_the_descent_applies() -> None:
    _, task = port_task(caserta("5x4", 2))
    first = plan_lifted(task, RULES)
    lp = LiftedPlanner(task, RULES)
    for a in first.plan:
        kids = lp.leaves(3)
        op, b = kids[0]
        assert (op.name, tuple(b[v] for v in op.variables)) == (a.name, a.args)
        assert len({(o.name, tuple(x[v] for v in o.variables)) for o, x in kids}) == len(kids)
        lp.apply(op, b)
    assert lp.goals_hold() and lp.leaves(3) == []


def test_alternatives_of_a_relocation_are_its_other_destinations_in_min_max_order() -> None:
    # 3 covers 1; the stacks it may go to: onto 4 (blocks nobody), onto 2 (blocks 2), empty
    _, task = port_task([[1, 3], [2], [4], []])
    lp = LiftedPlanner(task, RULES)
    lp.apply(*lp.leaves(1)[0])  # aim at 1
    kids = lp.leaves(5)
    assert all(op.name == "relocate-small-restricted" for op, _ in kids)
    onto = [b["?sto"] for _, b in kids]
    assert onto == ["b1c3", "b1c4", "b1c2"]  # 4 (its earliest 4 > 3), empty, then 2


def test_lower_bound_counts_blockers_and_never_exceeds_the_optimum() -> None:
    # stacks bottom to top: 3 covers 1, 4 is above 5 and leaves first
    _, task = port_task([[1, 3], [2], [5, 4]])
    assert RULES.lower_bound is not None
    assert LiftedPlanner(task, RULES).estimate(RULES.lower_bound) == 1  # only 3 blocks
    # 4 above 1 and 3 above 2 block; 4 is stuck too: the only other stack holds 2
    _, task = port_task([[5, 1, 4], [2, 3]])
    assert LiftedPlanner(task, RULES).estimate(RULES.lower_bound) == 3
    _, task = port_task([[5, 1, 4], [2, 3], [6]])  # ... but not with 6 to go onto
    assert LiftedPlanner(task, RULES).estimate(RULES.lower_bound) == 2
    for cls in ("3x3", "4x4", "5x4"):
        for k in range(1, 41, 3):
            _, task = port_task(caserta(cls, k))
            assert LiftedPlanner(task, RULES).estimate(RULES.lower_bound) <= optimum(cls, k)


def test_the_bound_follows_the_state_through_apply_and_undo() -> None:
    # values computed from the state are memoized per state version: a change must show
    _, task = port_task([[1, 3], [2], [5, 4]])
    lp = LiftedPlanner(task, RULES)
    assert RULES.lower_bound is not None
    assert lp.estimate(RULES.lower_bound) == 1
    aim = lp.apply(*lp.leaves(1)[0])
    (op, b), = lp.leaves(1)
    assert op.name == "relocate-small-restricted" and b["?sto"] == "b1c3"  # onto 4: blocks none
    move = lp.apply(op, b)
    assert lp.estimate(RULES.lower_bound) == 0
    lp.undo(move)
    assert lp.estimate(RULES.lower_bound) == 1
    lp.undo(aim)


@pytest.mark.parametrize(("cls", "k"), [("3x3", 1), ("4x4", 2), ("4x4", 5), ("3x5", 3)])
def test_search_reaches_the_optimum_and_says_it_is_exhaustive(cls: str, k: int) -> None:
    sc, task = port_task(caserta(cls, k))
    res = plan_lifted_anytime(task, RULES, float("inf"), max_nodes=5_000)  # exhausted by 444
    assert res.status == "solved" and res.valid, res.message
    states, cost = sc.replay([(a.name, tuple(a.args)) for a in res.plan])
    assert sc.goal_reached(states[-1]) and cost == res.cost == optimum(cls, k)
    assert res.first_cost == min_max_relocations(caserta(cls, k), sc.max_height)
    assert res.search["exhausted"] is True


def test_the_bound_cuts_the_search_to_the_same_cost() -> None:
    _, task = port_task(caserta("4x4", 5))
    out = {}
    for bound in (RULES.lower_bound, None):
        first = plan_lifted(task, RULES)
        lp = LiftedPlanner(task, RULES)
        steps = [(next(o for o in task.operators if o.name == a.name),
                  dict(zip(next(o for o in task.operators if o.name == a.name).variables,
                           a.args, strict=True))) for a in first.plan]
        _, cost, stats = discrepancy_search(lp, steps, first.cost or 0, bound, float("inf"),
                                            max_nodes=100_000)  # exhausted by 24,542
        assert stats.exhausted
        out[bound is None] = cost, stats.nodes
        assert lp.state.atoms == set(task.init)  # left at the initial state
    assert out[False][0] == out[True][0] == optimum("4x4", 5)
    assert out[False][1] < out[True][1] / 2


def test_a_node_budget_gives_the_same_plan_whatever_the_clock() -> None:
    _, task = port_task(caserta("5x4", 7))
    a = plan_lifted_anytime(task, RULES, float("inf"), max_nodes=60)
    b = plan_lifted_anytime(task, RULES, float("inf"), max_nodes=60)
    assert a.plan == b.plan and a.search == b.search and a.search["nodes"] == 60
    assert a.cost is not None and a.first_cost is not None and a.cost <= a.first_cost


def test_search_without_rules_or_bound_improves_or_keeps_the_plan() -> None:
    from vgp.model.mixed_pieces import generate

    sc = generate(3, 3, 4, 2, seed=3)
    task = task_from_data(domain_file("mixed_pieces"), sc.problem())
    rules = load_rules(ROOT / "domains" / "mixed_pieces.rules", domain_file("mixed_pieces"))
    res = plan_lifted_anytime(task, rules, float("inf"), max_nodes=200)
    assert res.status == "solved" and res.cost is not None and res.first_cost is not None
    assert res.cost <= res.first_cost
    ok, cost, why = replay(task, res.plan)
    assert ok and cost == res.cost, why


def test_operators_that_no_instance_of_can_apply_are_never_candidates() -> None:
    # a restricted bay: (not (restricted)) fails, nothing is to return or to insert, and
    # there is no large container
    _, task = port_task([[1, 3], [2]])
    names = {op.name for op, _, _ in LiftedPlanner(task, RULES).achievers[("free", True)]}
    assert names == {"relocate-small-restricted", "retrieve-small"}


def test_a_deadline_inside_the_first_expansion_ends_the_search_cleanly() -> None:
    _, task = port_task(caserta("5x6", 1))
    first = plan_lifted(task, RULES)
    lp = LiftedPlanner(task, RULES)
    ops = {o.name: o for o in task.operators}
    steps = [(ops[a.name], dict(zip(ops[a.name].variables, a.args, strict=True)))
             for a in first.plan]
    # the deadline has passed: the root's children are cut short inside the descent
    plan, cost, stats = discrepancy_search(lp, steps, first.cost or 0, lp.lower_bound,
                                           time.monotonic() - 1)
    assert (cost, stats.nodes, stats.levels) == (first.cost, 0, 0) and plan == steps
    assert lp.state.atoms == set(task.init)


def test_an_incumbent_is_kept_unless_the_search_beats_it() -> None:
    _, task = port_task(caserta("4x4", 3))  # min-max 11, the optimum 10
    best = plan_lifted_anytime(task, RULES, float("inf"), max_nodes=3000)
    assert best.search["exhausted"] and best.cost == optimum("4x4", 3)
    # from the optimum: nothing cheaper exists, the incumbent itself comes back
    again = plan_lifted_anytime(task, RULES, float("inf"), max_nodes=3000, incumbent=best.plan)
    assert again.status == "solved" and again.plan == best.plan and again.cost == best.cost
    assert again.search["improved"] == 0 and again.first_cost == best.cost
    # from a worse plan (min-max's): the search improves on it
    first = plan_lifted(task, RULES)
    assert first.cost is not None and first.cost > best.cost
    up = plan_lifted_anytime(task, RULES, float("inf"), max_nodes=3000, incumbent=first.plan)
    assert up.cost == best.cost and up.search["improved"] > 0 and up.first_cost == first.cost


def test_a_goal_that_holds_already_needs_the_empty_plan() -> None:
    _, task = port_task([[1], [2]])
    done = dataclasses.replace(task, goal=(), goal_neg=())
    res = plan_lifted_anytime(done, RULES, float("inf"))
    assert (res.status, res.plan, res.cost, res.search["exhausted"]) == ("solved", [], 0, True)
