"""domains/port.rules at work: the rules' first plan is the min-max heuristic of the block
relocation literature, played move for move by a plain-Python reference; plans on general
ports (inserts, returns, large containers, travel cost) replay by the port model's rules.

The rule-level cases (one small state per rule) are in port_rules.yaml, run by
test_rule_cases.py.
"""

from __future__ import annotations

import random
from pathlib import Path

import pytest

from vgp.errors import InputError
from vgp.gps.engine import plan
from vgp.gps.status import Status
from vgp.model.brp import brp_scenario, min_max_relocations, parse_caserta
from vgp.model.port import PortScenario, load_port
from vgp.model.yamlio import load_yaml
from vgp.planning import domain_file, load, task_from_data
from vgp.rules import RulePolicy, load_rules
from vgp.rules.lifted import LiftedPlanner, plan_lifted

ROOT = Path(__file__).resolve().parent.parent.parent
CASERTA = ROOT / "benchmarks" / "caserta"
DOMAIN = domain_file("port")
RULES = load_rules(ROOT / "domains" / "port.rules", DOMAIN)


def solve_with_rules(sc: PortScenario) -> tuple[int, int, list[tuple[str, tuple[str, ...]]]]:
    """(first plan's cost, final cost, plan) of the rule-guided engine."""
    task = task_from_data(DOMAIN, sc.problem())
    res = plan(task, "dfs", None, policy=RulePolicy(RULES))
    assert res.status is Status.SOLVED, sc.name
    assert res.first_cost is not None and res.cost is not None
    return res.first_cost, res.cost, [(a.name, tuple(a.args)) for a in res.plan]


def caserta(cls: str, k: int) -> list[list[int]]:
    path = CASERTA / cls / f"data{cls.replace('x', '-')}-{k}.dat"
    return parse_caserta(path.read_text(encoding="utf-8"), path)


CASES = [("3x3", k) for k in range(1, 41, 3)] + [("4x4", k) for k in (1, 5, 9)] + [("3x5", 2)]


@pytest.mark.parametrize(("cls", "k"), CASES, ids=[f"{c}-{k}" for c, k in CASES])
def test_first_plan_is_min_max_relocations(cls: str, k: int) -> None:
    stacks = caserta(cls, k)
    sc = brp_scenario(stacks, f"{cls}-{k}")
    first, cost, steps = solve_with_rules(sc)
    assert first == min_max_relocations(stacks, sc.max_height)
    states, replayed = sc.replay(steps)
    assert sc.goal_reached(states[-1]) and replayed == cost <= first


LIFTED = [("3x3", 2), ("4x6", 1), ("5x6", 3), ("6x6", 1), ("10x10", 1)]


@pytest.mark.parametrize(("cls", "k"), LIFTED, ids=[f"{c}-{k}" for c, k in LIFTED])
def test_lifted_first_plan_is_min_max_relocations(cls: str, k: int) -> None:
    """The lifted engine plays the same rules without grounding (10x10: 100 containers)."""
    stacks = caserta(cls, k)
    sc = brp_scenario(stacks, f"{cls}-{k}")
    res = plan_lifted(task_from_data(DOMAIN, sc.problem()), RULES)
    assert res.status == "solved" and res.valid, res.message
    states, cost = sc.replay([(a.name, tuple(a.args)) for a in res.plan])
    assert sc.goal_reached(states[-1])
    assert cost == res.cost == min_max_relocations(stacks, sc.max_height)


def reference_bound(stacks: list[list[int]], max_height: int) -> int:
    """Blockers (above a smaller priority in their stack) plus the blockers of container 1
    that every other stack with room would make block again: in plain Python."""
    n = sum(any(d < c for d in s[:i]) for s in stacks for i, c in enumerate(s))
    here = next(j for j, s in enumerate(stacks) if 1 in s)
    for c in stacks[here][stacks[here].index(1) + 1:]:
        others = [min(s, default=10**6) for j, s in enumerate(stacks)
                  if j != here and len(s) < max_height]
        n += all(e < c for e in others)
    return n


def test_lower_bound_equals_a_plain_python_reference() -> None:
    rng = random.Random(7)
    assert RULES.lower_bound is not None
    for _ in range(120):
        width, tiers = rng.randint(2, 5), rng.randint(2, 4)
        n = width * tiers - rng.randint(0, width)
        order = rng.sample(range(1, n + 1), n)
        stacks: list[list[int]] = [[] for _ in range(width)]
        for c in order:
            stacks[rng.choice([j for j in range(width) if len(stacks[j]) < tiers])].append(c)
        sc = brp_scenario(stacks, "random")
        lp = LiftedPlanner(task_from_data(DOMAIN, sc.problem()), RULES)
        assert lp.lower_bound is not None and lp.lower_bound != RULES.lower_bound
        value = lp.estimate(lp.lower_bound)  # specialised: no large containers here
        assert value == lp.estimate(RULES.lower_bound)
        assert value == reference_bound(stacks, sc.max_height), stacks


def test_min_max_reference_on_a_hand_case() -> None:
    # 3 above 1 goes onto 4 (it leaves before 4), not onto 2: then 1, 2, 3, 4 leave in turn
    assert min_max_relocations([[1, 3], [2], [4]], 4) == 1
    # the only other stack holds 2: 3 covers it and moves again, to the emptied stack
    assert min_max_relocations([[1, 3], [2]], 3) == 2
    # a full stack is no destination: 4 covers 2 and moves again; 6 covers 3: three moves
    assert min_max_relocations([[1, 4], [2], [5, 3, 6]], 3) == 3


def test_rules_beat_no_rules_on_relocations() -> None:
    """Class 3x3, a third of it: the rules' plans relocate less in total than the
    domain-independent engine's (which does not know that a blocker should not cover a
    container retrieved soon)."""
    with_rules = without = 0
    for k in range(1, 41, 3):
        sc = brp_scenario(caserta("3x3", k), f"3x3-{k}")
        with_rules += solve_with_rules(sc)[1]
        res = plan(task_from_data(DOMAIN, sc.problem()), "gbfs", 60)
        assert res.cost is not None
        without += res.cost
    assert with_rules < without


PORT_YAML = """
domain: port
cost: {cost}
cell_size: 0.1
depth: 2
width: 4
max_height: 3
relocations: free
containers: {{A: small, B: small, C: small, D: small, E: small, L: large, M: large, N: small}}
ship: [M, N]
bays: |
  .  .  .  .
  B  .  .  .
  A  C  L  L

  .  .  .  .
  .  E  .  .
  .  D  .  .
insert: [M, N]
return: [C]
retrieve: [D, A]
"""


@pytest.mark.parametrize("cost", ["travel", "relocations"])
def test_general_port_with_rules(tmp_path: Path, cost: str) -> None:
    """Inserts (a large one among them), a return and ordered retrievals, both cost models:
    the plan replays by the port model's rules, D and A each need one relocation of what
    stands on them (E, B), and nothing else is relocated."""
    f = tmp_path / "port.yaml"
    f.write_text(PORT_YAML.format(cost=cost), encoding="utf-8")
    sc = load_port(load_yaml(f))
    _, cost_value, steps = solve_with_rules(sc)
    states, replayed = sc.replay(steps)
    assert sc.goal_reached(states[-1]) and replayed == cost_value
    moved = [args[0] for name, args in steps if name.startswith("relocate")]
    assert sorted(moved) == ["b", "e"]
    kinds = [name.split("-")[0] for name, _ in steps]
    # arrivals come last: nothing that arrives is in anybody's way
    assert kinds[-2:] == ["insert", "insert"]


def test_or_branches_are_typed_each_on_its_own() -> None:
    """``(or (small-at ?c ?p) (large-at ?c ?p))`` is a container in either size (the port
    rules' ``in-stack``); a branch that contradicts the candidate's type is dropped, and only
    a rule whose every branch is impossible is refused."""
    from vgp.errors import InputError
    from vgp.rules.load import domain_signature, load_rules_text

    sig = domain_signature(DOMAIN)
    head = "(define (control-rules port) (:rule r :choice goal :candidate (on-ship ?c) :select "
    rules = load_rules_text(head + "(exists (?p - slot) (or (small-at ?c ?p) (large-at ?c ?p)))))",
                            sig)
    assert rules.names == ["r"]
    ok = "(:rule r :choice operator :candidate return-large :goal (free ?p) :prefer "
    load_rules_text("(define (control-rules port) " + ok
                    + "(exists (?c - large) (or (small-at ?c ?p) (large-at ?c ?p)))))", sig)
    with pytest.raises(InputError, match="can never fire"):
        load_rules_text("(define (control-rules port) " + ok
                        + "(exists (?c - large) (or (small-at ?c ?p) (to-return ?p)))))", sig)


def test_the_testing_helper_reads_the_bound_of_a_hand_built_bay() -> None:
    """vgp.rules.testing.lower_bound on a small bay written out as atoms: the ground
    evaluator gives the value the lifted engine uses."""
    from vgp.rules.testing import lower_bound

    sc = brp_scenario([[1, 3], [2]], "hand")
    data = sc.problem()
    state = " ".join(f"({' '.join(a)})" for a in data.init)
    goals = " ".join(f"({' '.join(a)})" for a in data.goal)
    value = lower_bound(RULES, DOMAIN, state=state, goals=goals,
                        functions={(k[0], k[1]): v for k, v in data.functions.items()})
    # 3 covers 1 (a move), and the only other stack holds 2: it blocks there again (another)
    assert value == 2
    lp = LiftedPlanner(task_from_data(DOMAIN, data), RULES)
    assert RULES.lower_bound is not None and lp.estimate(RULES.lower_bound) == value
    with pytest.raises(InputError, match="no \\(:lower-bound"):
        lower_bound(ROOT / "domains" / "mixed_pieces.rules", domain_file("mixed_pieces"),
                    state="(hand-empty)")


PORT_CASES = ROOT / "tests" / "data" / "port"


@pytest.mark.parametrize(("name", "best"), [("return_below_retrieval", 0),
                                            ("return_makes_room", 1),
                                            ("returns_under_retrievals", 6),
                                            ("large_leaving_makes_room", 2),
                                            ("large_leaving_under_retrievals", 8)])
def test_lower_bound_stays_at_or_below_the_optimum(name: str, best: int) -> None:
    # a return may wait below a retrieval (no move), and a return or a large container
    # leaving makes room: the bound used to count 1, 2, 8, 3 and too much here, and the
    # search cut the optimum away (optima: Fast Downward, A* with LM-cut)
    from vgp.rules.lifted import plan_lifted_anytime

    task = load([str(PORT_CASES / f"{name}.yaml")]).task
    lp = LiftedPlanner(task, RULES)
    assert lp.lower_bound is not None and (lp.estimate(lp.lower_bound) or 0) <= best
    res = plan_lifted_anytime(task, RULES, float("inf"), max_nodes=5_000)  # exhausted at 68
    assert res.status == "solved" and res.cost == best and res.search["exhausted"]


def test_lower_bound_never_exceeds_fd_optimum_on_tiny_ports() -> None:
    """Random ports with a return, an insert and a large container, both relocation rules:
    the bound at the start against Fast Downward's optimum (A* with LM-cut)."""
    from vgp.model.port import CostModel, generate_port
    from vgp.planning import PlanOptions, Problem, plan

    checked = 0
    for restricted in (True, False):
        for seed in (1, 2, 3, 7, 13, 14, 15):
            try:
                sc = generate_port(seed, depth=1, width=3, max_height=3, in_port=5, on_ship=1,
                                   large=1, returns=1, retrievals=2,
                                   cost=CostModel.RELOCATIONS, restricted=restricted)
            except InputError:
                continue
            data = sc.problem()
            task = task_from_data(DOMAIN, data)
            out = plan(Problem(DOMAIN, task, data, sc),
                       PlanOptions(planner="fd-opt", time_limit=600, validate=False))
            if out.status == "unsolvable":
                continue
            assert out.status == "solved", (restricted, seed, out.message)  # not out of time
            _, optimum = sc.replay([(a.name, tuple(a.args)) for a in out.plan])
            lp = LiftedPlanner(task, RULES)
            assert lp.lower_bound is not None
            assert (lp.estimate(lp.lower_bound) or 0) <= optimum, (restricted, seed)
            checked += 1
    assert checked >= 8


GENERAL = [(13, 1, 3, 5, 1, 1, 1, 2, "relocations", True),
           (7, 2, 4, 10, 2, 2, 2, 4, "relocations", True),
           (1, 2, 4, 10, 2, 2, 2, 4, "travel", True),
           (2, 1, 3, 5, 1, 1, 1, 2, "relocations", False),
           (15, 1, 3, 5, 1, 1, 1, 2, "relocations", False)]


@pytest.mark.parametrize("case", GENERAL, ids=[f"seed{c[0]}-{c[8]}-{'r' if c[9] else 'f'}"
                                              for c in GENERAL])
def test_lifted_plans_general_ports(case: tuple[int, ...]) -> None:
    """Returns, arrivals and large containers: the lifted descent used to stop at a small
    container's move for a large occupant, an aim at a small container for a large target,
    a large blocker's move named from its other stack, and a restricted relocation in a bay
    with free relocations (a subgoal no operator can reach)."""
    from vgp.model.port import CostModel, generate_port

    seed, depth, width, in_port, on_ship, large, returns, retrievals, cost, restricted = case
    sc = generate_port(int(seed), depth=int(depth), width=int(width), max_height=3,
                       in_port=int(in_port), on_ship=int(on_ship), large=int(large),
                       returns=int(returns), retrievals=int(retrievals),
                       cost=CostModel(str(cost)), restricted=bool(restricted))
    res = plan_lifted(task_from_data(DOMAIN, sc.problem()), RULES)
    assert res.status == "solved" and res.valid, res.message
    states, _ = sc.replay([(a.name, tuple(a.args)) for a in res.plan])
    assert sc.goal_reached(states[-1])
