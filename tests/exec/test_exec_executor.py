"""A whole plan: report, goal check, unreachable plans refused before motion."""

from __future__ import annotations

import json
from typing import Any

import pytest

from vgp.exec.events import EventConfig, EventKind
from vgp.exec.executor import execute_plan
from vgp.exec.ik import IKError, tool_down_pose
from vgp.exec.sim import Failure
from vgp.model.mixed_pieces import MixedPiecesScenario
from vgp.model.plan import parse_plan_lines

SCENARIO = MixedPiecesScenario(
    rows=2, cols=3, cell_size=0.05, arm=(0, 0),
    initial=(("A", None, "X"), (None, None, None)),
    goal=((None, "X", "A"), (None, None, None)),
)
PLAN = parse_plan_lines([
    "(move-arm c-0-0 c-0-2)", "(pick x c-0-2)", "(move-arm c-0-2 c-0-1)", "(place x c-0-1)",
    "(move-arm c-0-1 c-0-0)", "(pick a c-0-0)", "(move-arm c-0-0 c-0-2)", "(place a c-0-2)",
])


def test_plan_reaches_the_goal() -> None:
    report = execute_plan(SCENARIO, PLAN, seed=0)
    assert report.completed and report.goal_reached
    assert len(report.steps) == 8
    assert report.final_state.grid == SCENARIO.goal
    assert report.measured_travel_mm == pytest.approx(sum(s.travel_mm for s in report.steps))
    d = report.as_dict()
    json.dumps(d, allow_nan=False)
    for key in ("goal_reached", "steps", "measured_travel_mm", "final_state", "wall_s"):
        assert key in d
    assert d["final_state"] == ". X A\n. . .\n"


def test_exogenous_removal_stops_at_the_failed_step() -> None:
    report = execute_plan(SCENARIO, PLAN, seed=3, events=EventConfig(p_remove=1.0))
    assert not report.completed and not report.goal_reached
    assert report.events and report.events[0].kind is EventKind.REMOVE
    last = report.steps[-1]
    assert not last.ok and Failure.NOTHING_TO_PICK in last.failures


def test_unreachable_plan_raises_before_motion() -> None:
    """A long board whose far rows are out of reach: the preflight names the first step."""
    long_board = MixedPiecesScenario(
        rows=12, cols=1, cell_size=0.08, arm=(11, 0),
        initial=((None,),) * 11 + (("A",),), goal=(("A",),) + ((None,),) * 11,
    )
    plan = parse_plan_lines(["(pick a c-11-0)", "(move-arm c-11-0 c-0-0)", "(place a c-0-0)"])
    with pytest.raises(IKError, match=r"^step 1 \(move-arm c-11-0 c-0-0\) \(above c-0-0\)"):
        execute_plan(long_board, plan)


def test_ik_failure_during_the_run_is_a_step_result(monkeypatch: pytest.MonkeyPatch) -> None:
    """After events or drift a step may become unreachable at run time (the preflight saw the
    plan as planned): the executor reports it as that step's UNREACHABLE result."""
    from vgp.exec.physics import ArmSimulation

    original = ArmSimulation.plan_paths

    def plan_paths(self: ArmSimulation, waypoints: Any, label: str) -> Any:
        if label.startswith("2 "):
            raise IKError(tool_down_pose(waypoints[0].position_m), 0.0123, 0.2, "drifted")\
                .with_step(f"{label} ({waypoints[0].label})")
        return original(self, waypoints, label)

    monkeypatch.setattr(ArmSimulation, "plan_paths", plan_paths)
    report = execute_plan(SCENARIO, PLAN)
    assert [s.ok for s in report.steps] == [True, True, False]  # stopped at the failed step
    last = report.steps[-1]
    assert last.failures == (Failure.UNREACHABLE,)
    assert last.message.startswith("step 2 (move-arm c-0-2 c-0-1) (above c-0-1): IK failed")
    assert "12.30 mm" in last.message
    assert report.final_state.held == "X" and not report.goal_reached
    json.dumps(report.as_dict(), allow_nan=False)


def test_no_step_starts_that_would_end_past_the_deadline(monkeypatch: pytest.MonkeyPatch) -> None:
    """Steps of 0.3 s against a deadline at 1.0 s: the fourth would start at 0.9 and end at
    1.2, so it is not started (the first step's length is known only after it)."""
    from types import SimpleNamespace

    from vgp.exec import executor
    from vgp.exec.physics import SimOptions, StepResult

    now = [0.0]
    monkeypatch.setattr(executor.time, "monotonic", lambda: now[0])

    def step(i: int, action: Any) -> StepResult:
        now[0] += 0.3
        return StepResult(i, str(action), True, "", 0.0, 0.3, 0.3, 0.0)

    sim = SimpleNamespace(options=SimOptions(deadline=1.0))
    results = executor._run(sim, step, PLAN, None, [], True, None)  # type: ignore[arg-type]
    assert [r.index for r in results] == [0, 1, 2]
