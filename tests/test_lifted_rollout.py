"""The rule-guided pilot and beam (vgp.rules.lifted.rollout) and the bound every plan carries
(vgp.planning.plan): budgets in expansions, never clocks."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from vgp.errors import InputError
from vgp.gps.task import Task
from vgp.model.brp import brp_scenario, parse_caserta
from vgp.model.plan import format_plan
from vgp.model.port import PortScenario
from vgp.planning import PlanOptions, Problem, domain_file, plan, task_from_data
from vgp.planning.plan import set_bound
from vgp.rules import load_rules
from vgp.rules.lifted import LiftedPlanner, plan_lifted
from vgp.rules.lifted.rollout import beam, pilot, plan_lifted_wide

ROOT = Path(__file__).resolve().parent.parent
CASERTA = ROOT / "benchmarks" / "caserta"
DOMAIN = domain_file("port")
RULES = load_rules(ROOT / "domains" / "port.rules", DOMAIN)


def name(cls: str, k: int) -> str:
    return f"data{cls.replace('x', '-')}-{k}.dat"


def port(cls: str, k: int) -> tuple[PortScenario, Task]:
    path = CASERTA / cls / name(cls, k)
    sc = brp_scenario(parse_caserta(path.read_text(encoding="utf-8"), path), name(cls, k))
    return sc, task_from_data(DOMAIN, sc.problem())


def optima() -> dict[str, int]:
    with open(CASERTA / "optima.tsv", encoding="utf-8") as f:
        return {n: int(v) for n, v in list(csv.reader(f, delimiter="\t"))[1:]}


def relocations(sc: PortScenario, plan: list) -> int:  # type: ignore[type-arg]
    """By the port model's own replay, which shares no code with the PDDL."""
    states, cost = sc.replay([(a.name, tuple(a.args)) for a in plan])
    assert sc.goal_reached(states[-1])
    return cost


def actions(steps: list) -> list[tuple[str, tuple[str, ...]]]:  # type: ignore[type-arg]
    return [(op.name, tuple(b[v] for v in op.variables)) for op, b in steps]


@pytest.mark.parametrize("search", [beam, pilot])
def test_width_one_is_the_descent(search) -> None:  # type: ignore[no-untyped-def]
    _, task = port("4x4", 3)
    descent = plan_lifted(task, RULES)
    lp = LiftedPlanner(task, RULES)
    steps, cost, stats = search(lp, 1, None)
    assert [(a.name, tuple(a.args)) for a in descent.plan] == actions(steps)
    assert cost == descent.cost and stats.complete
    assert not lp.state.atoms ^ set(task.init)  # the planner is left at the start


@pytest.mark.parametrize("strategy", ["rollout", "beam"])
@pytest.mark.parametrize("k", [1, 2, 3])
def test_valid_plans_within_a_node_budget(strategy: str, k: int) -> None:
    sc, task = port("3x5", k)
    descent = plan_lifted(task, RULES)
    res = plan_lifted_wide(task, RULES, strategy, 2, None, max_nodes=400, anytime=True)
    assert res.status == "solved" and res.valid
    assert relocations(sc, res.plan) == res.cost
    assert 0 < int(res.search["nodes"]) <= 400
    if strategy == "rollout":  # the pilot keeps the best plan seen, the descent's first
        assert res.cost is not None and descent.cost is not None and res.cost <= descent.cost
    again = plan_lifted_wide(task, RULES, strategy, 2, None, max_nodes=400, anytime=True)
    assert again.plan == res.plan  # the budget, not the clock, decides


def test_the_pilot_improves_on_the_descent_somewhere() -> None:
    """On the first 3x5 instances the descent is above the optimum on some; the pilot with
    k = 3 is strictly cheaper on one at least (it can fail: a pilot that never looked
    beyond the first child would not pass)."""
    better = 0
    for k in range(1, 11):
        _, task = port("3x5", k)
        d = plan_lifted(task, RULES).cost
        p = plan_lifted_wide(task, RULES, "rollout", 3, None, max_nodes=3000).cost
        assert p is not None and d is not None and p <= d
        better += p < d
    assert better >= 1


def test_a_budget_too_small_for_a_plan_is_a_timeout_not_an_error() -> None:
    _, task = port("4x4", 3)
    res = plan_lifted_wide(task, RULES, "beam", 3, None, max_nodes=2)
    assert res.status == "timeout" and res.plan == []


@pytest.mark.parametrize("strategy", ["rollout", "beam"])
def test_the_planning_path_runs_them_and_reports_the_bound(strategy: str) -> None:
    best = optima()
    for k in range(1, 6):
        sc, task = port("3x3", k)
        data = sc.problem()
        out = plan(Problem(DOMAIN, task, data, sc),
                   PlanOptions(strategy=strategy, rules=RULES, time_limit=None,
                               anytime_budget=300))
        assert out.solved and out.extra["strategy"] == strategy
        assert out.extra["lower_bound"] <= best[name("3x3", k)] <= out.cost
        assert out.extra["gap"] == round((out.cost - out.extra["lower_bound"]) / out.cost, 4)


def test_the_rules_bound_never_exceeds_the_optimum() -> None:
    best = optima()
    seen = 0
    for cls in ("3x3", "3x5", "4x4", "4x6", "5x4"):
        for k in range(1, 41, 8):
            if name(cls, k) not in best:
                continue
            _, task = port(cls, k)
            lp = LiftedPlanner(task, RULES)
            assert lp.lower_bound is not None
            lb = lp.estimate(lp.lower_bound)
            assert lb is not None and lb <= best[name(cls, k)]
            seen += 1
    assert seen >= 20


def test_ground_plans_carry_h_max() -> None:
    from vgp.planning import load

    prob = load([str(ROOT / "problems" / "mixed_pieces" / "tiny.yaml")], None)
    out = plan(prob, PlanOptions(strategy="dfs", time_limit=None))
    assert out.solved and 0 < out.extra["lower_bound"] <= out.cost
    quiet = plan(prob, PlanOptions(strategy="dfs", time_limit=None, bound=False))
    assert quiet.plan == out.plan and "lower_bound" not in quiet.extra  # the replanner's


def test_they_need_rules_and_the_gps_planner() -> None:
    sc, task = port("3x3", 1)
    with pytest.raises(InputError, match="needs a rule file"):
        plan(Problem(DOMAIN, task, sc.problem(), sc), PlanOptions(strategy="beam", rules=None))
    with pytest.raises(InputError, match="gps search"):
        PlanOptions(planner="fd", strategy="rollout")
    with pytest.raises(InputError, match="at least 1"):
        PlanOptions(beam_width=0)


def test_the_footer_comment_and_the_gap() -> None:
    from vgp.cli.solve import bound_note
    from vgp.planning.outcome import Outcome, Status

    out = Outcome(Status.SOLVED, "gps", [], 12, True, 0.0, 0)
    set_bound(out, 9.2)  # integral costs: a bound rounds up
    assert out.extra == {"lower_bound": 10, "gap": round(2 / 12, 4)}
    text = format_plan([], 12, bound_note(out.extra))
    assert text == "; cost = 12 (lower bound 10, gap 16.7%)\n"
    zero = Outcome(Status.SOLVED, "gps", [], 0, True, 0.0, 0)
    set_bound(zero, 0)
    assert zero.extra["gap"] == 0.0
