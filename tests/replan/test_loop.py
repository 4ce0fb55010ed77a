"""The monitoring loop on the symbolic world: scheduled and random disturbances, the report,
the plan base filled with executed paths."""

from __future__ import annotations

from pathlib import Path

import pytest

from vgp.model.mixed_pieces import MixedPiecesScenario
from vgp.model.port import generate_port
from vgp.planning import load_scenario
from vgp.replan.disturb import Disturbance, Schedule, load_events
from vgp.replan.domain import MixedAdapter, PortAdapter
from vgp.replan.learning import Learner
from vgp.replan.loop import StepLine, edit_distance, run_episode
from vgp.replan.planbase import PlanBase
from vgp.replan.replanner import POLICIES, Replanner
from vgp.replan.symbolic import SymbolicWorld

ROOT = Path(__file__).resolve().parents[2]


def _demo() -> MixedAdapter:
    sc = load_scenario(ROOT / "problems/mixed_pieces/demo.yaml")
    assert isinstance(sc, MixedPiecesScenario)
    return MixedAdapter(sc)


def test_undisturbed_episode_executes_the_plan() -> None:
    ad = _demo()
    lines: list[StepLine] = []
    r = run_episode(ad, SymbolicWorld(ad), Replanner(ad, "learned"), monitor=lines.append)
    assert r.success and r.final_state_matches_goal
    assert r.executed == r.original_plan and r.plan_changes == 0 and r.plan_stability == 1.0
    assert r.travel_mm == r.initial_travel_mm > 0
    assert sum(r.replans.values()) == 0 and len(lines) == r.steps
    assert all(line.dm == 0 for line in lines)


@pytest.mark.parametrize("policy", POLICIES)
def test_goal_reached_after_a_scheduled_mix(policy: str, tmp_path: Path) -> None:
    ad = _demo()
    world = SymbolicWorld(ad, Schedule(ad.domain, [Disturbance(3, "mix", count=4)], seed=2))
    with PlanBase(tmp_path / "p.sqlite") as base:
        rp = Replanner(ad, policy, base, Learner.fresh(ad.domain, 0), namespace=f"{policy}/")
        lines: list[StepLine] = []
        r = run_episode(ad, world, rp, monitor=lines.append)
        assert r.success and r.final_state_matches_goal, r.reason
        assert ad.goal_reached(world.state)
        assert world.events and world.events[0].moves  # the mix happened
        hit = next(line for line in lines if line.events)
        assert hit.step == 4 and hit.dm > 0 and hit.decision is not None
        assert "mixed" in hit.text() and "->" in hit.text()
        assert sum(r.replans.values()) >= 1 and r.plan_changes > 0
        assert r.travel_mm == pytest.approx(sum(line.travel_mm for line in lines))
        assert r.planning_time_s > 0
        stored = base.stats()["states"]
        outcomes = base.outcomes()
    if policy in ("paper", "learned", "oracle"):
        assert stored > 0  # planned and executed paths filed
    assert len(outcomes) == sum(r.replans.values())
    assert {o["policy"] for o in outcomes} == {policy}


def test_port_episode_recovers_from_misplacements() -> None:
    ad = PortAdapter(generate_port(2))
    schedule = Schedule(ad.domain, [Disturbance(1, "misplace"), Disturbance(3, "misplace")],
                        seed=1)
    world = SymbolicWorld(ad, schedule)
    # no clock on the planner: its first plan grounds the port (2.7 s at load 8 on 2 cores)
    r = run_episode(ad, world, Replanner(ad, "oracle", time_limit=None))
    assert r.success and r.final_state_matches_goal, r.reason
    assert len(world.events) == 2 and sum(r.replans.values()) >= 1


def test_scenario_events_drive_the_loop(tmp_path: Path) -> None:
    text = (ROOT / "problems/mixed_pieces/demo.yaml").read_text(encoding="utf-8")
    p = tmp_path / "s.yaml"
    p.write_text(text + "events:\n  - {at_step: 2, swap: [1, 1], to: [3, 2]}\n"
                 "  - {at_step: 0, drift: 0.001}\n", encoding="utf-8")
    sc = load_scenario(p)
    ad = MixedAdapter(sc)  # type: ignore[arg-type]
    world = SymbolicWorld(ad, Schedule(ad.domain, load_events(p, sc)))
    r = run_episode(ad, world, Replanner(ad, "repair"))
    assert r.success and r.replans["repair"] == 1
    assert "simulation only" in r.lines[0].events[0]
    assert "swapped" in r.lines[2].events[0]


def test_random_disturbances_are_survived() -> None:
    ad = _demo()
    for seed in range(3):
        world = SymbolicWorld(ad, Schedule(ad.domain, rate=0.2, seed=seed))
        r = run_episode(ad, world, Replanner(ad, "learned", None, Learner.fresh(ad.domain, 0)))
        assert r.success, r.reason
        assert sum(r.replans.values()) >= 1


def test_step_limit_ends_an_episode() -> None:
    ad = _demo()
    world = SymbolicWorld(ad, Schedule(ad.domain, rate=1.0, seed=0))
    r = run_episode(ad, world, Replanner(ad, "repair"), max_steps=5)
    assert not r.success and "step limit" in r.reason and r.steps == 5


def test_edit_distance() -> None:
    assert edit_distance("kitten", "sitting") == 3
    assert edit_distance([], ["a"]) == 1 and edit_distance(["a", "b"], ["a", "b"]) == 0


class _BlindWorld(SymbolicWorld):
    """A world whose monitor sees the goal while the true state (say, in the simulator)
    differs: the report must follow the judge, not the observation."""

    def goal_reached(self) -> bool:
        return False


def test_success_is_judged_by_the_worlds_truth_when_it_has_one() -> None:
    ad = _demo()
    r = run_episode(ad, _BlindWorld(ad), Replanner(ad, "replan"), store=False)
    assert r.steps > 0 and not r.final_state_matches_goal and not r.success


def test_contacts_the_world_reports_are_counted_in_the_json() -> None:
    """A simulated world reports its steps' unintended contacts (issue 19); the episode's
    JSON counts them, as ``vgp run --json`` prints it."""
    from vgp.model.plan import Action
    from vgp.replan.world import StepReport

    ad = _demo()

    class Touchy(SymbolicWorld):
        def execute(self, index: int, action: Action) -> StepReport:
            rep = super().execute(index, action)
            return StepReport(rep.ok, rep.travel_mm, rep.message, 2 if index == 1 else 0)

    r = run_episode(ad, Touchy(ad), Replanner(ad, "learned"))
    assert [line.contacts for line in r.lines][:3] == [0, 2, 0]
    assert r.to_json()["contacts"] == 2
    plain = run_episode(ad, SymbolicWorld(ad), Replanner(ad, "learned"))
    assert plain.to_json()["contacts"] == 0


def test_episode_stops_at_the_deadline(monkeypatch: pytest.MonkeyPatch) -> None:
    import time
    import types

    from vgp.replan import loop

    # The loop's clock advances 1 s per reading from its reset: the deadline falls after a
    # known number of steps whatever the machine's speed (planner calls keep the real clock).
    clock = {"base": 0.0, "reads": 0}

    def reset() -> float:
        clock.update(base=time.monotonic(), reads=0)
        return clock["base"]

    def monotonic() -> float:
        clock["reads"] += 1
        return clock["base"] + clock["reads"] - 1

    monkeypatch.setattr(loop, "time", types.SimpleNamespace(monotonic=monotonic))
    ad = _demo()
    reset()
    full = run_episode(ad, SymbolicWorld(ad, Schedule(ad.domain)), Replanner(ad, "replan"))
    assert full.success and full.steps > 4
    start = reset()
    cut = run_episode(ad, SymbolicWorld(ad, Schedule(ad.domain)), Replanner(ad, "replan"),
                      deadline=start + 4.5)
    # readings: the start (0), then one before each step (1, 2, 3, 4 run; 5 stops)
    assert not cut.success and cut.steps == 4, cut.reason
    assert cut.reason == "time limit reached after 4 steps"
