"""The mixed-pieces rules in the engine: valid plans, step by step the paper's greedy choices,
no worse than the paper's algorithm, and far fewer nodes than without rules."""

from __future__ import annotations

from pathlib import Path
from statistics import mean

import pytest

from tests.rules.greedy_reference import greedy_moves, paper_greedy, state_greedy
from vgp.gps import ground
from vgp.gps.engine import plan
from vgp.gps.search import dfs
from vgp.gps.status import Status
from vgp.model.mixed_pieces import MixedPiecesScenario, generate
from vgp.model.plan import Action
from vgp.planning import Problem, load, task_from_data
from vgp.planning.validate import validate
from vgp.rules import RulePolicy, RuleSet, load_rules

ROOT = Path(__file__).resolve().parent.parent.parent
DOMAIN = ROOT / "domains/mixed_pieces.pddl"
SEEDS = range(8)


@pytest.fixture(scope="module")
def rules() -> RuleSet:
    return load_rules(ROOT / "domains/mixed_pieces.rules", DOMAIN)


def problem(sc: MixedPiecesScenario) -> Problem:
    data = sc.problem()
    return Problem(DOMAIN, task_from_data(DOMAIN, data), data, sc)


def valid_cost(p: Problem, steps: list[Action]) -> int:
    verdict = validate(p.validation_problem(steps), steps)
    assert verdict.valid, verdict.describe()
    assert verdict.cost is not None
    return verdict.cost


@pytest.fixture(scope="module")
def first_plans(rules: RuleSet) -> dict[int, tuple[int, int, int]]:
    """Seed -> (cost, nodes, steps) of the rules' first plan on 8x8 boards, 30 blocks, 6 letters;
    each step checked against the reference greedy on the way."""
    out: dict[int, tuple[int, int, int]] = {}
    for seed in SEEDS:
        sc = generate(8, 8, 30, 6, seed)
        gt = ground(task_from_data(DOMAIN, sc.problem()))
        res = dfs(gt, RulePolicy(rules), use_estimate=False)
        assert res.status is Status.SOLVED and res.cost is not None
        state = gt.init
        for k, i in enumerate(res.steps):
            a = gt.actions[i]
            allowed = greedy_moves(sc, [gt.facts[f] for f in state])
            assert (a.name, a.args) in allowed, f"seed {seed} step {k}: {a.name}{a.args}"
            state = gt.apply(state, i)
        out[seed] = (res.cost, res.nodes, len(res.steps))
    return out


def test_every_step_is_a_greedy_choice_and_no_search_is_needed(
    first_plans: dict[int, tuple[int, int, int]],
) -> None:
    for seed, (_, nodes, steps) in first_plans.items():
        # One expanded state per action: the rules' first choice is never backtracked.
        assert nodes == steps, seed


def test_first_plans_cost_no_more_than_the_papers_algorithm(
    first_plans: dict[int, tuple[int, int, int]],
) -> None:
    ours = mean(c for c, _, _ in first_plans.values())
    paper = mean(paper_greedy(generate(8, 8, 30, 6, s))[1] for s in SEEDS)
    reference = mean(state_greedy(generate(8, 8, 30, 6, s))[1] for s in SEEDS)
    assert ours <= paper
    assert abs(ours - reference) <= 0.03 * reference  # the same greedy, other tie-breaks


@pytest.mark.parametrize("strategy", ["dfs", "gbfs"])
def test_plans_through_the_engine_entry_point_are_valid(rules: RuleSet, strategy: str) -> None:
    sc = generate(8, 8, 30, 6, 1) if strategy == "dfs" else generate(5, 5, 10, 3, 1)
    p = problem(sc)
    res = plan(p.task, strategy, time_limit=None, policy=RulePolicy(rules))
    assert res.status is Status.SOLVED
    assert valid_cost(p, res.plan) == res.cost


def test_the_reference_plans_are_valid() -> None:
    sc = generate(8, 8, 30, 6, 0)
    p = problem(sc)
    for algorithm in (paper_greedy, state_greedy):
        steps, cost = algorithm(sc)
        assert valid_cost(p, [Action(n, a) for n, a in steps]) == cost


def test_rules_cut_the_search_against_the_bare_engine(rules: RuleSet) -> None:
    sc = generate(5, 5, 10, 4, 2)
    gt = ground(task_from_data(DOMAIN, sc.problem()))
    bare = dfs(gt)
    ruled = dfs(gt, RulePolicy(rules))
    assert bare.status is ruled.status is Status.SOLVED
    assert bare.cost is not None and ruled.cost is not None
    assert ruled.nodes == len(ruled.steps)
    assert ruled.nodes * 3 < bare.nodes and ruled.cost < bare.cost


def test_demo_scenario_with_rules(rules: RuleSet) -> None:
    p = load([str(ROOT / "problems/mixed_pieces/demo.yaml")])
    res = plan(p.task, "dfs", policy=RulePolicy(rules))
    assert res.status is Status.SOLVED
    assert valid_cost(p, res.plan) == res.cost
