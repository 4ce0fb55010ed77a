"""The replanner's branches (plan base, repair, replan), its policies, and learning."""

from __future__ import annotations

import random
from pathlib import Path
from typing import Any

import pytest

from vgp.model.mixed_pieces import MixedPiecesScenario
from vgp.model.plan import Action
from vgp.model.port import generate_port
from vgp.planning import load_scenario
from vgp.replan.disturb import Disturbance, apply_moves, resolve
from vgp.replan.domain import ActionError, MixedAdapter, PortAdapter
from vgp.replan.learning import MIN_SAMPLES, Learner, Line
from vgp.replan.planbase import PlanBase
from vgp.replan.replanner import Replanner
from vgp.replan.world import MixedState

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def demo() -> MixedAdapter:
    sc = load_scenario(ROOT / "problems/mixed_pieces/demo.yaml")
    assert isinstance(sc, MixedPiecesScenario)
    return MixedAdapter(sc)


@pytest.fixture
def base(tmp_path: Path) -> PlanBase:
    return PlanBase(tmp_path / "p.sqlite")


def _disturbed(ad: MixedAdapter, k: int) -> tuple[MixedState, MixedState, list[Action]]:
    """The expected state after k steps of the plan, the same with one block moved, the rest."""
    plan = ad.plan(ad.initial()).plan
    states, _ = ad.run(ad.initial(), plan)
    expected = states[k]
    assert isinstance(expected, MixedState)
    d = resolve(Disturbance(k, "move"), ad.scenario, expected, random.Random(1))
    observed = apply_moves(expected, d.moves)
    assert isinstance(observed, MixedState) and observed != expected
    return expected, observed, plan[k:]


def test_adapter_apply_checks_steps(demo: MixedAdapter) -> None:
    s = demo.initial()
    with pytest.raises(ActionError, match="arm is at c-0-0"):
        demo.apply(s, Action("move-arm", ("c-1-1", "c-0-0")))
    with pytest.raises(ActionError, match="no X in c-0-0"):
        demo.apply(s, Action("pick", ("x", "c-0-0")))
    held = demo.apply(s, Action("pick", ("a", "c-0-0")))
    assert isinstance(held, MixedState) and held.held == "A"
    with pytest.raises(ActionError, match="holds A"):
        demo.apply(held, Action("pick", ("a", "c-0-0")))
    assert demo.decode(demo.key(held)) == held
    assert demo.dm(s, held) > 0 and demo.dm(held, held) == 0


def test_plans_from_a_held_state_reach_the_goal(demo: MixedAdapter) -> None:
    held = demo.apply(demo.initial(), Action("pick", ("a", "c-0-0")))
    res = demo.plan(held)
    assert res.solved and demo.reaches_goal(held, res.plan) is not None
    target = demo.apply(demo.apply(held, Action("move-arm", ("c-0-0", "c-3-3"))),
                        Action("place", ("a", "c-3-3")))
    back = demo.plan(held, target)
    assert back.solved and demo.run(held, back.plan)[0][-1] == target


def test_replan_branch(demo: MixedAdapter) -> None:
    expected, observed, rest = _disturbed(demo, 4)
    d = Replanner(demo, "replan").decide(observed, expected, rest, demo.dm(expected, observed))
    assert d.alternative == "replan" and d.ok
    assert demo.reaches_goal(observed, d.plan) == d.travel_mm
    assert d.extra_mm == d.travel_mm - demo.run(expected, rest)[1]


def test_repair_branch_returns_to_the_expected_state(demo: MixedAdapter) -> None:
    expected, observed, rest = _disturbed(demo, 4)
    d = Replanner(demo, "repair").decide(observed, expected, rest, demo.dm(expected, observed))
    assert d.alternative == "repair"
    states, travel = demo.run(observed, d.plan)
    assert demo.goal_reached(states[-1]) and travel == d.travel_mm
    # The plan goes back through the expected state, then the old rest (arm moves merged).
    assert any(s.grid == expected.grid and s.held == expected.held
               for s in states)  # type: ignore[union-attr]
    assert [a for a in d.plan if a.name != "move-arm"][-len(rest) // 2:] == \
        [a for a in rest if a.name != "move-arm"][-len(rest) // 2:]


def test_repair_falls_back_to_replan_when_no_repair_exists() -> None:
    ad = PortAdapter(generate_port(1))
    plan = ad.plan(ad.initial(), time_limit=None).plan  # grounds the port: 3 s when loaded
    states, _ = ad.run(ad.initial(), plan)
    k = next(i for i, a in enumerate(plan) if a.name.startswith("retrieve"))
    expected, observed = states[k + 1], states[k]  # the retrieval did not happen
    d = Replanner(ad, "repair", time_limit=None).decide(observed, expected, plan[k + 1:], 1.0)
    assert d.alternative == "replan" and "no repair" in d.why
    assert ad.reaches_goal(observed, d.plan) is not None


def test_planbase_exact_hit(demo: MixedAdapter, base: PlanBase) -> None:
    expected, observed, rest = _disturbed(demo, 4)
    stored = demo.plan(observed).plan
    r = Replanner(demo, "paper", base, Learner.fresh(demo.domain, 0))
    assert r.store(demo.run(observed, stored)[0], stored, "good") == len(stored)
    d = r.decide(observed, expected, rest, demo.dm(expected, observed))
    assert d.alternative == "planbase" and "exactly" in d.why and d.plan == stored
    # The learned policy also works out a new plan; on a tie the plan base wins. (No decision
    # budget: under the 50 ms one, whether the new plan is worked out depends on the clock.)
    d2 = Replanner(demo, "learned", base, Learner.fresh(demo.domain, 0),
                   decision_budget_s=None).decide(observed, expected, rest, 1.0)
    assert d2.alternative == "planbase" and set(d2.considered) >= {"planbase", "replan"}


def test_planbase_similar_state_is_bridged(demo: MixedAdapter, base: PlanBase) -> None:
    expected, observed, rest = _disturbed(demo, 4)
    # Store a path from a state one block move away from the observed one (not the expected).
    other = apply_moves(observed, resolve(Disturbance(0, "move"), demo.scenario, observed,
                                          random.Random(5)).moves)
    assert other not in (observed, expected)
    plan = demo.plan(other).plan
    r = Replanner(demo, "paper", base, Learner.fresh(demo.domain, 0), max_distance=3)
    r.store(demo.run(other, plan)[0], plan, "good")
    d = r.decide(observed, expected, rest, demo.dm(expected, observed))
    assert d.alternative == "planbase" and "bridged" in d.why
    assert demo.reaches_goal(observed, d.plan) is not None
    # A stored plan that does not reach the goal from the state is never taken.
    base.store_path(demo.domain, r.problem_key, [(demo.key(observed), ["(pick a c-3-3)"], 0)])
    d = Replanner(demo, "paper", base, Learner.fresh(demo.domain, 0), max_distance=0).decide(
        observed, expected, rest, 1.0)
    assert d.alternative != "planbase"


def test_oracle_takes_the_cheapest(demo: MixedAdapter) -> None:
    expected, observed, rest = _disturbed(demo, 6)
    d = Replanner(demo, "oracle").decide(observed, expected, rest, 1.0)
    assert set(d.considered) == {"repair", "replan"}
    assert d.considered[d.alternative or ""] == min(d.considered.values())


def test_learned_threshold_gates_the_repair(demo: MixedAdapter) -> None:
    expected, observed, rest = _disturbed(demo, 4)
    dm = demo.dm(expected, observed)
    # No decision budget: under the 50 ms one, a slow new plan leaves the repair unplanned
    # (test_the_learned_policy_keeps_to_its_decision_budget is that case, on any machine).
    low = Learner(demo.domain, thr=dm / 2)
    d = Replanner(demo, "learned", None, low, seed=1, decision_budget_s=None).decide(
        observed, expected, rest, dm)
    assert "repair" not in d.considered or "exploring" in d.why
    high = Learner(demo.domain, thr=dm * 2)
    d = Replanner(demo, "learned", None, high, decision_budget_s=None).decide(
        observed, expected, rest, dm)
    assert {"repair", "replan"} <= set(d.considered)
    # Every alternative worked out is a sample for its cost line.
    assert high.samples("repair") == high.samples("replan") == 1


def test_paper_policy_follows_the_threshold(demo: MixedAdapter) -> None:
    expected, observed, rest = _disturbed(demo, 4)
    learner = Learner(demo.domain, thr=100.0)
    for alt in ("repair", "replan"):
        for _ in range(MIN_SAMPLES):
            learner.observe(alt, 1.0, 100.0, 0.01)
    r = Replanner(demo, "paper", None, learner)
    assert r.decide(observed, expected, rest, 1.0).alternative == "repair"
    learner.thr = 0.5
    assert r.decide(observed, expected, rest, 1.0).alternative == "replan"


def test_line_fits_least_squares() -> None:
    line = Line()
    rng = random.Random(0)
    for _ in range(400):
        x = rng.uniform(0, 10)
        line.add(x, 3.0 + 2.0 * x + rng.gauss(0, 0.5))
    a, b = line.coef()
    assert a == pytest.approx(3.0, abs=0.2) and b == pytest.approx(2.0, abs=0.05)
    assert line.sd() == pytest.approx(0.5, rel=0.15)


def test_threshold_moves_to_the_crossing() -> None:
    learner = Learner("mixed_pieces", thr=5.0)
    for dm in (1.0, 2.0, 3.0, 4.0, 6.0, 8.0):
        learner.observe("repair", dm, 100.0 * dm, 0.0)  # repair grows with dm
        learner.observe("replan", dm, 300.0, 0.0)  # replan does not
    assert learner.crossing() == pytest.approx(3.0, abs=0.3)
    learner.end_episode()
    assert 3.0 < learner.thr < 5.0
    assert learner.worth_planning("repair", 1.0, best=400.0)
    assert not learner.worth_planning("repair", 8.0, best=50.0)


def test_learning_persists_in_the_plan_base(tmp_path: Path) -> None:
    path = tmp_path / "p.sqlite"
    a, b = Learner.fresh("port", 1), Learner.fresh("port", 2)
    assert a.thr != b.thr and Learner.fresh("port", 1).thr == a.thr  # seeded random start
    with PlanBase(path) as base:
        a.observe("repair", 2.0, 50.0, 0.01)
        a.observe("replan", 2.0, 10.0, 0.02)
        a.end_episode()
        assert a.save(base, 0) > 0
        a.thr = 1.25
        assert a.save(base, 1) == 1  # only what changed is written
    with PlanBase(path) as base:
        back = Learner.load(base, "port", seed=99)
        assert back.thr == 1.25 and back.episodes == 1
        assert back.samples("repair") == 1
        assert back.estimate("replan", 2.0) == pytest.approx(a.estimate("replan", 2.0))
        assert [v for _, _, v, _, _ in base.history("port.thr")][-1] == 1.25
        assert Learner.load(base, "port", seed=99, prefix="paper.").thr != 1.25


def test_replanned_plans_pass_the_validator(demo: MixedAdapter, tmp_path: Path) -> None:
    """The plans the loop executes are checked by replaying them on the adapter; here the
    same plans go through unified-planning's validator once, from the observed state: a
    mixed-pieces repair (arm moves merged), and a port repair built without search."""
    from vgp.pddl import parse_problem
    from vgp.planning.validate import validate

    expected, observed, rest = _disturbed(demo, 4)
    d = Replanner(demo, "repair").decide(observed, expected, rest, 1.0)
    ad = PortAdapter(generate_port(3))
    plan = ad.plan(ad.initial(), time_limit=None).plan
    states, _ = ad.run(ad.initial(), plan)
    moved = apply_moves(states[1], resolve(Disturbance(1, "misplace"), ad.scenario, states[1],
                                           random.Random(2)).moves)
    back = ad.direct_repair(moved, states[1])
    assert back is not None and len(back) == 1
    for adapter, start, steps in ((demo, observed, d.plan), (ad, moved, [*back, *plan[1:]])):
        p = tmp_path / f"{adapter.domain}.pddl"
        p.write_text(adapter.problem(start, None).to_pddl(), encoding="utf-8")
        verdict = validate(parse_problem(adapter.domain_path, p), steps)
        assert verdict.valid, verdict.describe()


def test_improved_plan_is_handed_out_at_the_start(
    demo: MixedAdapter, base: PlanBase, monkeypatch: pytest.MonkeyPatch
) -> None:
    import vgp.planning
    from vgp.planning import PlanOptions

    greedy = demo.plan(demo.initial())
    greedy_mm = demo.run(demo.initial(), greedy.plan)[1]
    r = Replanner(demo, "learned", base, Learner.fresh(demo.domain, 0))
    # The improvement asked for S seconds (vgp run --improve S) runs for the rewrite budget
    # standing for them, the time only a safety net (given 0.5 s, the first plan alone took
    # up to 0.7 s on a loaded machine), so the plan filed is the same on any machine.
    made: list[PlanOptions] = []

    def spy(**options: Any) -> PlanOptions:
        made.append(PlanOptions(**options))
        return made[-1]

    monkeypatch.setattr(vgp.planning, "PlanOptions", spy)
    assert r.improve(demo.initial(), 0.05)
    monkeypatch.undo()
    assert [o.anytime_budget for o in made] == [300]  # 0.05 s at 6,000 rewrites a second
    assert made[0].time_limit is not None and made[0].time_limit >= 60
    first = r.initial_plan(demo.initial())
    assert "plan base" in first.message
    travel = demo.reaches_goal(demo.initial(), first.plan)
    assert travel is not None and travel <= greedy_mm
    # A policy without the plan base plans afresh.
    assert "plan base" not in Replanner(demo, "replan", base).initial_plan(demo.initial()).message



def test_the_learned_policy_keeps_to_its_decision_budget(demo: MixedAdapter) -> None:
    """With no time left in the decision, the learned policy takes the new plan it has and
    plans nothing further (said in the monitoring line); with time, it may plan more."""
    from vgp.cli import replan_options
    from vgp.replan import replanner

    assert replan_options.DECISION_BUDGET_S == replanner.DECISION_BUDGET_S
    expected = demo.initial()
    rest = demo.plan(expected).plan
    observed = demo.apply(expected, rest[0])  # one step that was not expected
    dm = demo.dm(expected, observed)
    learner = Learner.fresh(demo.domain, 0)
    tight = Replanner(demo, "learned", None, learner, decision_budget_s=0.0)
    d = tight.decide(observed, expected, rest, dm)
    assert d.alternative == "replan" and "over the decision budget" in d.why
    assert set(d.considered) == {"replan"}
    free = Replanner(demo, "learned", None, learner, decision_budget_s=None)
    assert "over the decision budget" not in free.decide(observed, expected, rest, dm).why
