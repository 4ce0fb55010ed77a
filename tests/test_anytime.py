"""The anytime machinery: repaired replay, local search on plans, discrepancy probes over the
policy's choices; every improved plan valid (engine replay and unified-planning), never
costlier, deterministic under an evaluation budget, and usable without rules and on ports."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from vgp.gps import Context, ground
from vgp.gps.anytime import descend_probes, improve
from vgp.gps.engine import plan
from vgp.gps.ground import GroundTask
from vgp.gps.improve import (
    SKIP,
    Repairer,
    SearchStats,
    iterated_local_search,
    local_search,
    plan_cost,
    replays,
    shortcut,
)
from vgp.gps.lds import Cache, alternatives, choice_alternatives, complete, probes, ranked_goals
from vgp.gps.search import applicable, dfs
from vgp.gps.status import Status
from vgp.model.mixed_pieces import generate
from vgp.model.plan import Action
from vgp.planning import Problem, task_from_data
from vgp.planning.validate import validate
from vgp.rules import RulePolicy, RuleSet, load_rules

ROOT = Path(__file__).resolve().parent.parent
DOMAIN = ROOT / "domains/mixed_pieces.pddl"
# The time limit of a budgeted run: a safety net, never what ends it (the budget does, so the
# plan is the same on any machine under any load).
SAFETY_NET_S = 600.0


@pytest.fixture(scope="module")
def rules() -> RuleSet:
    return load_rules(ROOT / "domains/mixed_pieces.rules", DOMAIN)


def board(rows: int, blocks: int, letters: int, seed: int) -> tuple[Problem, GroundTask]:
    sc = generate(rows, rows, blocks, letters, seed)
    data = sc.problem()
    p = Problem(DOMAIN, task_from_data(DOMAIN, data), data, sc)
    return p, ground(p.task)


def first_plan(gt: GroundTask, rules: RuleSet) -> list[int]:
    res = dfs(gt, RulePolicy(rules, needs_estimate=False), use_estimate=False)
    assert res.status is Status.SOLVED
    return res.steps


def up_cost(p: Problem, gt: GroundTask, steps: list[int]) -> int:
    acts = [Action(gt.actions[i].name, gt.actions[i].args) for i in steps]
    verdict = validate(p.validation_problem(acts), acts)
    assert verdict.valid, verdict.describe()
    assert verdict.cost is not None
    return verdict.cost


def act(gt: GroundTask, name: str, *args: str) -> int:
    return next(i for i, a in enumerate(gt.actions) if a.name == name and a.args == args)


def test_repair_substitutes_drops_and_refuses() -> None:
    _, gt = board(3, 2, 2, seed=1)
    rp = Repairer(gt)
    arm = next(f[1] for f in (gt.facts[i] for i in gt.init) if f[0] == "arm-at")
    other = next(c for c in ("c-0-0", "c-2-2") if c != arm)
    third = next(c for c in ("c-1-1", "c-0-1") if c not in (arm, other))
    s = rp.state(gt.init)
    wrong_origin = act(gt, "move-arm", other, third)
    fixed = rp.fix(s, wrong_origin)
    assert fixed is not None and fixed != SKIP
    assert gt.actions[fixed].args == (arm, third)  # same effect, from where the arm is
    assert rp.fix(s, act(gt, "move-arm", other, arm)) == SKIP  # the arm is there already
    letter = next(f[1] for f in (gt.facts[i] for i in gt.init) if f[0] == "on")
    empty = next(f[1] for f in (gt.facts[i] for i in gt.init) if f[0] == "empty")
    assert rp.fix(s, act(gt, "place", letter, empty)) is None  # nothing held: no repair


def test_local_search_gives_valid_cheaper_plans(rules: RuleSet) -> None:
    improved = 0
    for seed in range(3):
        p, gt = board(5, 10, 3, seed)
        first = first_plan(gt, rules)
        stats = SearchStats()
        better = local_search(gt, first, budget=20_000, stats=stats)
        assert replays(gt, better)
        assert plan_cost(gt, better) <= plan_cost(gt, first)
        assert up_cost(p, gt, better) == plan_cost(gt, better)
        improved += plan_cost(gt, better) < plan_cost(gt, first)
        assert stats.evaluations <= 20_000
    assert improved >= 2  # the greedy first plan is rarely a local optimum


def test_same_budget_same_plan(rules: RuleSet) -> None:
    _, gt = board(5, 10, 3, seed=4)
    first = first_plan(gt, rules)
    runs = [iterated_local_search(gt, first, budget=6_000, seed=7, patience=50)
            for _ in range(2)]
    assert runs[0] == runs[1]
    assert replays(gt, runs[0])


def test_anytime_reaches_the_optimum_on_a_small_board(rules: RuleSet) -> None:
    # generate(3, 3, 4, 3, seed=100): FD-opt (A* + LM-cut) proves 554
    # (bench/data/mixed_small_optima.tsv); the paper's greedy and the rules' first plan pay 828.
    sc = generate(3, 3, 4, 3, 100)
    task = task_from_data(DOMAIN, sc.problem())
    res = plan(task, "dfs", SAFETY_NET_S, policy=RulePolicy(rules), anytime=True,
               anytime_budget=30_000)
    assert res.status is Status.SOLVED and res.first_cost is not None
    assert res.first_cost > 554
    assert res.cost == 554


def test_probes_depart_from_the_policy_and_are_valid(rules: RuleSet) -> None:
    _, gt = board(4, 6, 3, seed=2)
    policy = RulePolicy(rules, needs_estimate=False)
    first = first_plan(gt, rules)
    ranked = ranked_goals(gt, gt.init, policy, 3)
    assert len(ranked) == 3 and len(set(ranked)) == 3
    pending = [g for g in gt.goal if g not in gt.init]
    assert ranked[0] == policy.goals(Context(gt, gt.init, None), pending)[0]
    alts = alternatives(gt, gt.init, policy)
    assert alts and first[0] not in alts
    plans = []
    for got in probes(gt, first, policy, deadline=float("inf")):
        assert replays(gt, got)
        assert got != first
        plans.append(got)
        if len(plans) == 5:
            break
    assert len(plans) == 5


def test_improve_without_rules_never_worse() -> None:
    p, gt = board(4, 5, 2, seed=3)
    res = dfs(gt)  # the bare engine's first plan, no policy
    assert res.status is Status.SOLVED
    better = improve(gt, res.steps, deadline=float("inf"), budget=10_000, policy=None)
    assert replays(gt, better.steps)
    assert better.cost <= plan_cost(gt, res.steps)
    assert up_cost(p, gt, better.steps) == better.cost


def test_anytime_on_a_port() -> None:
    from vgp.model.port import generate_port

    domain = ROOT / "domains/port.pddl"
    sc = generate_port(2)
    data = sc.problem()
    p = Problem(domain, task_from_data(domain, data), data, sc)
    gt = ground(p.task)
    res = dfs(gt)
    assert res.status is Status.SOLVED
    better = improve(gt, res.steps, deadline=time.monotonic() + 2, budget=5_000)
    assert replays(gt, better.steps)
    assert better.cost <= plan_cost(gt, res.steps)
    assert up_cost(p, gt, better.steps) == better.cost


def test_nothing_to_improve_on_an_empty_or_one_move_plan() -> None:
    from vgp.model.mixed_pieces import MixedPiecesScenario

    done = (("A", None), (None, "X"))
    for goal in (done, (("A", None), ("X", None))):  # already solved; one block to carry
        sc = MixedPiecesScenario(2, 2, 0.05, (0, 0), done, goal)
        gt = ground(task_from_data(DOMAIN, sc.problem()))
        res = dfs(gt)
        assert res.status is Status.SOLVED
        better = improve(gt, res.steps, deadline=float("inf"), budget=2_000)
        assert replays(gt, better.steps)
        assert better.cost <= plan_cost(gt, res.steps)


def test_engine_anytime_same_budget_same_plan(rules: RuleSet) -> None:
    task = task_from_data(DOMAIN, generate(5, 5, 10, 4, 9).problem())
    runs = [plan(task, "dfs", SAFETY_NET_S, policy=RulePolicy(rules), anytime=True,
                 anytime_budget=8_000) for _ in range(2)]
    assert runs[0].plan == runs[1].plan
    assert runs[0].decisions["anytime-rewrites"] >= 8_000  # the budget, not the clock, ended it
    assert runs[0].cost is not None and runs[0].first_cost is not None
    assert runs[0].cost <= runs[0].first_cost


def scan_shortcut(gt: GroundTask, steps: list[int]) -> list[int]:
    """The reference: try every applicable action from every state of the plan."""
    plan_ = list(steps)
    while True:
        states = [gt.init]
        for i in plan_:
            states.append(gt.apply(states[-1], i))
        last = {s: k for k, s in enumerate(states)}
        prefix = [0]
        for i in plan_:
            prefix.append(prefix[-1] + gt.actions[i].cost)
        for k, s in enumerate(states):
            if last[s] > k:
                plan_ = plan_[:k] + plan_[last[s]:]
                break
            best: tuple[int, int, int] | None = None
            for a in applicable(gt, s):
                j = last.get(gt.apply(s, a), -1)
                saving = prefix[j] - prefix[k] - gt.actions[a].cost
                if j > k + 1 and saving > 0 and (best is None or saving > best[0]):
                    best = (saving, j, a)
            if best is not None:
                plan_ = [*plan_[:k], best[2], *plan_[best[1]:]]
                break
        else:
            return plan_


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_hashed_shortcut_finds_what_a_full_scan_finds(rules: RuleSet, seed: int) -> None:
    _, gt = board(5, 8, 3, seed)
    steps = first_plan(gt, rules)
    # Detours for it to cut: every other arm move split in two through a third cell (only a
    # spanning action undoes that), and a there-and-back move (a loop).
    detoured: list[int] = []
    s = gt.init
    moves = 0
    for i in steps:
        a = gt.actions[i]
        if a.name == "move-arm":
            moves += 1
            here, there = a.args
            away = next(x for x in applicable(gt, s) if gt.actions[x].name == "move-arm"
                        and gt.actions[x].args[1] != there)
            via = gt.actions[away].args[1]
            if moves % 2:
                legs = [away, act(gt, "move-arm", via, there)]
            else:
                legs = [away, act(gt, "move-arm", via, here), i]
            for x in legs:
                s = gt.apply(s, x)
            detoured += legs
            continue
        detoured.append(i)
        s = gt.apply(s, i)
    assert replays(gt, detoured)
    got = shortcut(gt, detoured)
    assert got == scan_shortcut(gt, detoured)
    assert replays(gt, got) and plan_cost(gt, got) <= plan_cost(gt, steps)


def caserta_task(name: str) -> tuple[Problem, GroundTask, RulePolicy]:
    """A Caserta block relocation instance with the port rules."""
    from vgp.model.brp import brp_scenario, parse_caserta

    cls, k = name.split("-")
    path = ROOT / "benchmarks/caserta" / cls / f"data{cls.replace('x', '-')}-{k}.dat"
    domain = ROOT / "domains/port.pddl"
    sc = brp_scenario(parse_caserta(path.read_text(encoding="utf-8"), path), name)
    data = sc.problem()
    p = Problem(domain, task_from_data(domain, data), data, sc)
    return p, ground(p.task), RulePolicy(load_rules(ROOT / "domains/port.rules", domain))


def test_bindings_departures_where_no_goal_alternative_exists() -> None:
    # In block relocation only the next retrieval is a valid goal: no goal departure; the
    # alternatives are the relocations of the same container to other destinations.
    _, gt, policy = caserta_task("3x3-9")
    first = dfs(gt, policy).steps
    states = [gt.init]
    for i in first:
        states.append(gt.apply(states[-1], i))
    k = next(k for k, i in enumerate(first) if gt.actions[i].name.startswith("relocate"))
    assert alternatives(gt, states[k], policy) == []
    alts = choice_alternatives(gt, states[k], policy)
    moved = gt.actions[first[k]].args[0]
    assert alts and first[k] not in alts
    for a in alts:
        assert a in set(applicable(gt, states[k]))
        assert gt.actions[a].name.startswith("relocate") and gt.actions[a].args[0] == moved
    assert len({gt.actions[a].args for a in alts}) == len(alts)
    # depth 2 keeps only each decision's 2nd candidate: a subset of depth 3's
    assert set(choice_alternatives(gt, states[k], policy, depth=2)) <= set(alts)


def test_complete_follows_the_policy_and_respects_the_bound() -> None:
    _, gt, policy = caserta_task("3x3-9")
    first = dfs(gt, policy).steps
    cache = Cache()
    assert complete(gt, gt.init, policy, float("inf"), cache=cache) == first
    assert gt.init in cache.completions
    cost = plan_cost(gt, first)
    assert complete(gt, gt.init, policy, float("inf"), bound=cost, cache=Cache()) is None
    assert complete(gt, gt.init, policy, float("inf"), bound=cost, cache=cache) is None


@pytest.mark.parametrize(("name", "optimum"), [("3x3-9", 7), ("3x3-24", 6), ("3x5-5", 9)])
def test_bindings_probes_reach_the_optimum_where_min_max_misses_it(name: str, optimum: int
                                                                     ) -> None:
    p, gt, policy = caserta_task(name)
    first = dfs(gt, policy).steps
    assert plan_cost(gt, first) > optimum  # the rules' first plan is min-max's
    runs = [descend_probes(gt, first, policy, float("inf")) for _ in range(2)]
    assert runs[0] == runs[1]  # deterministic without a deadline
    got, tried, kept = runs[0]
    assert kept >= 1 and tried >= kept
    assert plan_cost(gt, got) == optimum
    assert replays(gt, got) and up_cost(p, gt, got) == optimum
    # the goal departures alone do not get there
    plain = next(probes(gt, first, policy, float("inf"), choices=False,
                        bound=plan_cost(gt, first)), None)
    assert plain is None


@pytest.mark.parametrize("seed", [41, 5])
def test_anytime_starts_from_the_plain_plan(rules: RuleSet, seed: int) -> None:
    """An anytime run improves the plan the same options give without it (its first_cost),
    so it never ends above it; under a rewrite budget it is the same plan twice."""
    from vgp.planning import PlanOptions
    from vgp.planning import plan as plan_path

    p, _ = board(7, 18, 5, seed)
    plain = plan_path(p, PlanOptions(rules=rules, validate=False))
    runs = [plan_path(p, PlanOptions(rules=rules, anytime_budget=50, validate=False))
            for _ in range(2)]
    assert plain.cost is not None and runs[0].cost is not None
    assert runs[0].extra["first_cost"] == plain.extra["first_cost"]
    assert runs[0].cost <= plain.cost and runs[0].plan == runs[1].plan


def test_engine_anytime_starts_from_the_plain_plan(
    rules: RuleSet, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The engine's anytime improves the plan the same call without it gives (its lifted first
    plan against the clock, before grounding, went with the one planning path, f83bfc7; there,
    where grounding runs out, the lifted descent's plan is the answer:
    tests/test_cli.py::test_rules_plan_where_grounding_runs_out_of_time)."""
    from vgp.gps import engine

    task = board(7, 18, 5, 41)[0].task
    plain = plan(task, "dfs", SAFETY_NET_S, policy=RulePolicy(rules))
    out = plan(task, "dfs", SAFETY_NET_S, policy=RulePolicy(rules), anytime=True,
               anytime_budget=2_000)
    assert plain.status is out.status is Status.SOLVED
    assert out.first_cost == plain.first_cost
    assert out.cost is not None and plain.cost is not None and out.cost <= plain.cost

    def no_time(*args: object, **kwargs: object) -> GroundTask:
        raise TimeoutError("grounding")

    monkeypatch.setattr(engine, "ground", no_time)
    out = plan(task, "dfs", SAFETY_NET_S, policy=RulePolicy(rules), anytime=True,
               anytime_budget=2_000)
    assert out.status is Status.TIMEOUT and not out.plan
