"""vgp as a unified-planning engine: OneshotPlanner and AnytimePlanner(name="vgp") after
importing vgp; fluents' default values honoured (beside Fast Downward, every plan checked by
unified-planning's validator); one status vocabulary; parameters checked when it is made."""

from __future__ import annotations

import subprocess
import sys
from itertools import pairwise
from pathlib import Path
from typing import Any

import pytest
from unified_planning.engines import AnytimeGuarantee
from unified_planning.engines import PlanGenerationResultStatus as ST

from tests.conftest import ROOT, write
from vgp.errors import InputError
from vgp.pddl import quiet_up
from vgp.planning import Outcome, Status

S = quiet_up()
MIXED = ROOT / "domains/mixed_pieces.pddl"
MIXED_RULES = ROOT / "domains/mixed_pieces.rules"

SCRIPT = f"""
import vgp
import unified_planning.shortcuts as S
from unified_planning.io import PDDLReader
S.get_environment().credits_stream = None
p = PDDLReader().parse_problem("{ROOT}/benchmarks/ipc/gripper/domain.pddl",
                               "{ROOT}/benchmarks/ipc/gripper/prob02.pddl")
with S.OneshotPlanner(name="vgp") as planner:
    assert planner.supports(p.kind)
    res = planner.solve(p, timeout=30)
print(res.status.name, len(res.plan.actions))
with S.PlanValidator(name="sequential_plan_validator") as v:
    print(v.validate(p, res.plan).status.name)
with S.AnytimePlanner(name="vgp") as planner:
    print(planner.name)
"""


def test_planners_by_name_after_import() -> None:
    # A fresh interpreter: registration must not depend on import order in this process.
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                         timeout=600, check=True).stdout.split()
    assert out[0] == "SOLVED_SATISFICING" and out[2:] == ["VALID", "vgp"]


def test_import_vgp_stays_light() -> None:
    code = "import sys, vgp; print('unified_planning' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "False"


def test_supported_kind_is_honest() -> None:
    from unified_planning.model import ProblemKind

    from vgp.up_engine import VgpEngine

    kind = ProblemKind()
    kind.set_problem_class("ACTION_BASED")
    kind.set_effects_kind("CONDITIONAL_EFFECTS")
    assert not VgpEngine.supports(kind)


# --- helpers ---------------------------------------------------------------------------------

def solve(problem: Any, name: str = "vgp", **params: Any) -> Any:
    with S.OneshotPlanner(name=name, params=params) as planner:
        return planner.solve(problem, timeout=60)


def check(problem: Any, plan: Any) -> tuple[str, list[int]]:
    """Unified-planning's verdict and metric values."""
    with S.PlanValidator(name="sequential_plan_validator") as validator:
        res = validator.validate(problem, plan)
    return res.status.name, [int(v.constant_value()) if hasattr(v, "constant_value") else int(v)
                             for v in (res.metric_evaluations or {}).values()]


def side_by_side(problem: Any) -> tuple[Any, Any]:
    """vgp's result and Fast Downward's; each plan must pass the validator."""
    ours, fd = solve(problem), solve(problem, "fast-downward")
    for res in (ours, fd):
        if res.plan is not None:
            assert check(problem, res.plan)[0] == "VALID", res
    return ours, fd


def toggle(f_default: bool, needs_f: bool) -> Any:
    """One action that needs ``f`` (or ``not f``) and achieves the goal ``g``; ``f`` is given
    only as a default value."""
    f, g = S.Fluent("f", S.BoolType()), S.Fluent("g", S.BoolType())
    a = S.InstantaneousAction("a")
    a.add_precondition(f if needs_f else S.Not(f))
    a.add_effect(g, True)
    p = S.Problem("toggle")
    p.add_fluent(f, default_initial_value=f_default)
    p.add_fluent(g, default_initial_value=False)
    p.add_action(a)
    p.add_goal(g)
    return p


def costed(cost_default: Any, f_default: bool = True, explicit_false: tuple[str, ...] = ()
           ) -> Any:
    """``a(?x)`` needs ``f(?x)``, achieves ``g(?x)`` and costs ``c(?x)``, a static function
    given only its default; the goal is ``g(o1)``."""
    t = S.UserType("T")
    f, g = S.Fluent("f", S.BoolType(), x=t), S.Fluent("g", S.BoolType(), x=t)
    c = S.Fluent("c", S.RealType() if isinstance(cost_default, float) else S.IntType(), x=t)
    a = S.InstantaneousAction("a", x=t)
    x = a.parameter("x")
    a.add_precondition(f(x))
    a.add_effect(g(x), True)
    p = S.Problem("costed")
    p.add_fluent(f, default_initial_value=f_default)
    p.add_fluent(g, default_initial_value=False)
    p.add_fluent(c, default_initial_value=cost_default)
    objs = [S.Object(n, t) for n in ("o1", "o2")]
    p.add_objects(objs)
    for o in objs:
        if o.name in explicit_false:
            p.set_initial_value(f(o), False)
    p.add_action(a)
    p.add_goal(g(objs[0]))
    p.add_quality_metric(S.MinimizeActionCosts({a: c(x)}))
    return p


# --- default initial values ------------------------------------------------------------------

def test_true_by_default_blocks_an_action_that_needs_it_false() -> None:
    ours, fd = side_by_side(toggle(f_default=True, needs_f=False))
    assert ours.status is ST.UNSOLVABLE_PROVEN and ours.plan is None
    assert fd.status is ST.UNSOLVABLE_PROVEN


def test_true_by_default_enables_an_action_that_needs_it() -> None:
    p = toggle(f_default=True, needs_f=True)
    ours, fd = side_by_side(p)
    assert ours.status is ST.SOLVED_SATISFICING and fd.status is ST.SOLVED_SATISFICING
    assert [str(a) for a in ours.plan.actions] == ["a"]


def test_static_cost_given_only_as_a_default() -> None:
    p = costed(3)
    ours, fd = side_by_side(p)
    assert ours.status is ST.SOLVED_SATISFICING and fd.status is ST.SOLVED_SATISFICING
    assert check(p, ours.plan) == ("VALID", [3]) and ours.metrics["cost"] == "3"


def test_an_explicit_value_overrides_the_default() -> None:
    ours, fd = side_by_side(costed(3, explicit_false=("o1",)))
    assert ours.status is ST.UNSOLVABLE_PROVEN and fd.status is ST.UNSOLVABLE_PROVEN


def test_real_typed_costs_are_taken_when_integral_refused_when_not() -> None:
    p = costed(2.0)
    assert "REAL_NUMBERS_IN_ACTIONS_COST" in p.kind.features
    ours = solve(p)
    assert ours.status is ST.SOLVED_SATISFICING and check(p, ours.plan) == ("VALID", [2])
    refused = solve(costed(1.5))
    assert refused.status is ST.UNSUPPORTED_PROBLEM
    assert "not an integer" in refused.log_messages[0].message


# --- statuses --------------------------------------------------------------------------------

def test_each_status_has_its_own_up_status() -> None:
    from vgp.up_engine import up_status

    assert {s: up_status(s) for s in Status} == {
        Status.SOLVED: ST.SOLVED_SATISFICING, Status.UNSOLVABLE: ST.UNSOLVABLE_PROVEN,
        Status.GAVE_UP: ST.UNSOLVABLE_INCOMPLETELY, Status.TIMEOUT: ST.TIMEOUT,
        Status.ERROR: ST.INTERNAL_ERROR,
    }


def test_an_incomplete_search_that_ends_without_a_plan_proves_nothing() -> None:
    # The lifted descent is incomplete: where it finds no action, it gives up.
    res = solve(toggle(f_default=True, needs_f=False), strategy="lifted")
    assert res.status is ST.UNSOLVABLE_INCOMPLETELY and res.plan is None


def test_an_unsupported_kind_is_refused_not_planned() -> None:
    from unified_planning.test.examples import get_example_problems

    p = get_example_problems()["basic_conditional"].problem
    with pytest.warns(UserWarning, match="cannot establish whether vgp can solve"):
        res = solve(p)  # by name, unified-planning only warns: the engine refuses
    assert res.status is ST.UNSUPPORTED_PROBLEM and res.plan is None


def test_no_plan_is_returned_that_the_validator_did_not_pass(
        monkeypatch: pytest.MonkeyPatch) -> None:
    import vgp.up_engine as engine

    p = toggle(f_default=True, needs_f=True)
    bad = Outcome(Status.SOLVED, "gps", [], 0, False, 0.0, 0,
                  message="invalid plan: the goals do not hold after the last step",
                  extra={"validated_by": "unified-planning"})
    monkeypatch.setattr(engine, "plan", lambda problem, options: bad)
    res = solve(p)
    assert res.status is ST.INTERNAL_ERROR and res.plan is None
    assert "goals do not hold" in res.log_messages[0].message


def test_a_lifted_plan_is_checked_by_unified_planning_too(board: Any) -> None:
    p = board
    res = solve(p, domain=str(MIXED), strategy="lifted")
    assert res.status is ST.SOLVED_SATISFICING and res.metrics["strategy"] == "lifted"
    assert check(p, res.plan) == ("VALID", [int(res.metrics["cost"])])


# --- parameters ------------------------------------------------------------------------------

def test_unknown_parameters_are_refused_naming_the_known_ones() -> None:
    with pytest.raises(InputError, match=r"unknown parameter 'heuristic'.*known: anytime, "
                                         r"anytime_budget, domain, rules, seed, strategy"):
        S.OneshotPlanner(name="vgp", params={"heuristic": "hff"})
    with pytest.raises(InputError, match="unknown strategy 'bfs'"):
        S.OneshotPlanner(name="vgp", params={"strategy": "bfs"})
    with pytest.raises(InputError, match="anytime_budget must be an integer of at least 1"):
        S.AnytimePlanner(name="vgp", params={"anytime_budget": 0})
    with pytest.raises(InputError, match="no such file"):
        S.OneshotPlanner(name="vgp", params={"domain": str(MIXED), "rules": "/none.rules"})
    with pytest.raises(InputError, match="rules need domain"):
        S.OneshotPlanner(name="vgp", params={"rules": str(MIXED_RULES)})


def test_parameters_reach_the_planning_path_strings_too(monkeypatch: pytest.MonkeyPatch
                                                         ) -> None:
    import vgp.up_engine as engine

    seen: list[Any] = []
    real = engine.plan

    def spy(problem: Any, options: Any) -> Outcome:
        seen.append(options)
        return real(problem, options)

    monkeypatch.setattr(engine, "plan", spy)
    p = toggle(f_default=True, needs_f=True)
    res = solve(p, strategy="dfs", anytime="true", anytime_budget="50", seed="3")
    assert res.status is ST.SOLVED_SATISFICING and res.metrics["strategy"] == "dfs"
    (options,) = seen
    assert (options.strategy, options.anytime, options.anytime_budget, options.seed) == (
        "dfs", True, 50, 3)


@pytest.fixture(scope="module")
def board(tmp_path_factory: pytest.TempPathFactory) -> Any:
    """A 4x4 mixed-pieces board read by unified-planning, as a user would have it."""
    from vgp.model.mixed_pieces import generate
    from vgp.pddl import parse_problem

    pfile = write(tmp_path_factory.mktemp("board") / "board.pddl",
                  generate(4, 4, 4, 2, 1).problem().to_pddl())
    return parse_problem(MIXED, pfile)


def test_rules_steer_the_engine(board: Any) -> None:
    p = board
    res = solve(p, domain=str(MIXED), rules=str(MIXED_RULES))
    assert res.status is ST.SOLVED_SATISFICING and check(p, res.plan)[0] == "VALID"
    assert res.metrics["strategy"] == "dfs" and int(res.metrics["rule_firings"]) > 0
    # as in vgp solve, the domain's own rule file by default
    assert solve(p, domain=str(MIXED)).metrics["rules"] == str(MIXED_RULES)
    assert "rules" not in solve(p).metrics


def test_rules_that_do_not_fit_their_domain_are_said_to_be_wrong(tmp_path: Path, board: Any
                                                                 ) -> None:
    rules = write(tmp_path / "other.rules",
                  "(define (control-rules mixed_pieces)\n"
                  "  (:rule r :choice operator :candidate no-such-op :select true))\n")
    with pytest.raises(InputError, match=r"other\.rules:2"):
        solve(board, domain=str(MIXED), rules=str(rules))


def test_oneshot_anytime_is_never_above_the_plain_plan(board: Any) -> None:
    p = board
    plain = solve(p, domain=str(MIXED))
    better = solve(p, domain=str(MIXED), anytime_budget=2000)
    assert check(p, better.plan)[0] == "VALID"
    assert int(better.metrics["cost"]) <= int(plain.metrics["cost"])


# --- anytime ---------------------------------------------------------------------------------

def test_anytime_planner_yields_strictly_cheaper_valid_plans(board: Any) -> None:
    p = board
    with S.AnytimePlanner(name="vgp", params={"domain": str(MIXED),
                                                "anytime_budget": 4000}) as planner:
        assert planner.ensures(AnytimeGuarantee.INCREASING_QUALITY)
        results = list(planner.get_solutions(p))  # the budget ends it, not a clock
    costs = []
    for res in results:
        assert res.status is ST.SOLVED_SATISFICING
        verdict, metric = check(p, res.plan)
        assert verdict == "VALID" and [int(res.metrics["cost"])] == metric
        costs.extend(metric)
    assert len(costs) >= 2 and all(a > b for a, b in pairwise(costs))


def test_anytime_planner_without_a_plan_says_why() -> None:
    with S.AnytimePlanner(name="vgp") as planner:
        results = list(planner.get_solutions(toggle(f_default=True, needs_f=False)))
    assert [r.status for r in results] == [ST.UNSOLVABLE_PROVEN]
