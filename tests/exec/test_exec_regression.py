"""Simulation regression: whole scenarios run end to end and reach the goal as read back from
the simulator; the same seed gives the same final poses.

The plans are fixed here (they were gps's for these scenarios), so a planner change cannot
change what these tests simulate; one more mixed-pieces case is planned by gps on the fly.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from pathlib import Path

import pytest

from vgp.exec.events import EventConfig, EventKind, PortEventConfig
from vgp.exec.executor import execute_plan, execute_port_plan
from vgp.model.mixed_pieces import (
    MixedPiecesScenario,
    generate,
    grid_cells,
    grid_text,
    scenario_yaml,
)
from vgp.model.plan import Action, parse_plan_lines
from vgp.model.port import PortScenario, Size, load_port
from vgp.model.yamlio import load_yaml
from vgp.planning import load_scenario

ROOT = Path(__file__).resolve().parents[2]

# Six blocks, duplicate letters (two A, two X), occupied goal cells: problems/mixed_pieces/demo.
SIX_BLOCKS = MixedPiecesScenario(
    rows=4, cols=4, cell_size=0.05, arm=(0, 0),
    initial=(("A", None, "X", None), (None, "V", None, "A"), ("X", None, None, None),
             (None, None, "Y", None)),
    goal=((None, "X", None, "A"), (None, None, "V", None), ("A", None, None, "X"),
          (None, "Y", None, None)),
)
SIX_BLOCKS_PLAN = parse_plan_lines([
    "(move-arm c-0-0 c-2-0)", "(pick x c-2-0)", "(move-arm c-2-0 c-0-1)", "(place x c-0-1)",
    "(move-arm c-0-1 c-0-2)", "(pick x c-0-2)", "(move-arm c-0-2 c-2-3)", "(place x c-2-3)",
    "(move-arm c-2-3 c-1-3)", "(pick a c-1-3)", "(move-arm c-1-3 c-0-3)", "(place a c-0-3)",
    "(move-arm c-0-3 c-1-1)", "(pick v c-1-1)", "(move-arm c-1-1 c-1-2)", "(place v c-1-2)",
    "(move-arm c-1-2 c-3-2)", "(pick y c-3-2)", "(move-arm c-3-2 c-3-1)", "(place y c-3-1)",
    "(move-arm c-3-1 c-0-0)", "(pick a c-0-0)", "(move-arm c-0-0 c-2-0)", "(place a c-2-0)",
])  # cost 1044 (gps)

# problems/port/small.yaml (paper Fig. 1): two bays, seven containers, two of them large (L in
# the port, M on the ship to insert), a return and two ordered retrievals.
SMALL_PORT_PLAN = parse_plan_lines([
    "(return-small c b1t1c2 b1t2c2)",
    "(relocate-small e b2t2c2 b2t3c2 b1t1c2 b1t0c2)",
    "(relocate-small b b1t2c1 b1t3c1 b1t2c2 b1t1c2)",
    "(insert-large m b1t2c3 b1t2c4 b1t1c3 b1t1c4)",
    "(retrieve-small d b2t1c2 b2t2c2 b2c2 r1 r2)",
    "(retrieve-small a b1t1c1 b1t2c1 b1c1 r2 r3)",
])  # cost 951 (gps)


@pytest.fixture(scope="module")
def small_port() -> PortScenario:
    return load_port(load_yaml(ROOT / "problems" / "port" / "small.yaml"))


def test_demo_file_is_the_six_block_scenario() -> None:
    sc = load_scenario(str(ROOT / "problems" / "mixed_pieces" / "demo.yaml"))
    assert isinstance(sc, MixedPiecesScenario)
    assert (sc.initial, sc.goal, sc.arm, sc.cell_size) == (
        SIX_BLOCKS.initial, SIX_BLOCKS.goal, SIX_BLOCKS.arm, SIX_BLOCKS.cell_size)


def test_six_blocks_reach_the_goal_read_back_from_the_simulator() -> None:
    assert len(list(grid_cells(SIX_BLOCKS.initial))) >= 6
    report = execute_plan(SIX_BLOCKS, SIX_BLOCKS_PLAN)
    assert report.completed and report.goal_reached, [s.message for s in report.steps]
    ws = report.final_state
    assert ws.grid == SIX_BLOCKS.goal
    assert ws.misplaced == () and ws.off_board == () and ws.held is None
    assert report.final_text == grid_text(SIX_BLOCKS.goal)
    assert all(s.tcp_error_mm < 3 for s in report.steps)
    # measured travel beside the planned cost (mm of Manhattan moves between cells at the
    # safe height): the tool also goes up and down at every pick and place
    assert report.measured_travel_mm > 1044
    assert len(report.final_poses) == 6


def test_eight_blocks_planned_by_gps_reach_the_goal(tmp_path: Path) -> None:
    from vgp.planning import PlanOptions, load, plan

    sc = generate(4, 5, 8, 4, seed=5)
    assert len(list(grid_cells(sc.initial))) == 8
    path = tmp_path / "eight.yaml"
    path.write_text(scenario_yaml(sc), encoding="utf-8")
    outcome = plan(load([str(path)]), PlanOptions(time_limit=60))
    assert outcome.status == "solved"
    report = execute_plan(sc, outcome.plan)
    assert report.goal_reached, [s.message for s in report.steps if not s.ok]
    assert report.final_state.grid == sc.goal


def _mixed_events_run(seed: int) -> tuple[dict[str, tuple[float, ...]], list[str]]:
    events = EventConfig(p_move=0.3, p_swap=0.2, drift_rad_s=1e-4, move_offset_m=0.005)
    report = execute_plan(SIX_BLOCKS, SIX_BLOCKS_PLAN, seed=seed, events=events,
                          stop_on_failure=False)
    assert len(report.steps) == len(SIX_BLOCKS_PLAN)  # every step ran, failures as results
    return dict(report.final_poses), [f"{e.kind.value}: {e.description}" for e in report.events]


def test_six_blocks_same_seed_same_final_poses() -> None:
    poses, events = _mixed_events_run(4)
    assert any(e.startswith(EventKind.DRIFT.value) for e in events) and len(events) > 2
    again, events_again = _mixed_events_run(4)
    assert events_again == events
    assert again == poses  # bit for bit
    other, other_events = _mixed_events_run(5)
    assert other_events != events and other != poses


def test_small_port_with_large_containers_reaches_the_goal(small_port: PortScenario) -> None:
    assert any(c.size is Size.LARGE for c in small_port.containers)
    states, _ = small_port.replay([(a.name, a.args) for a in SMALL_PORT_PLAN])
    assert small_port.goal_reached(states[-1])  # the plan is valid by the model's oracle
    report = execute_port_plan(small_port, SMALL_PORT_PLAN)
    assert report.completed and report.goal_reached, [s.message for s in report.steps]
    ws = report.final_state
    assert ws.state == states[-1]  # read back from the simulator: the planned final state
    assert ws.misplaced == () and ws.lost == () and ws.held is None
    assert report.ship_arrivals == ("C", "D", "A")  # the return, then D before A
    assert ws.text == small_port.state_text(states[-1])
    assert all(s.tcp_error_mm < 3 for s in report.steps)


def _port_events_run(
    port: PortScenario, plan: list[Action], seed: int
) -> tuple[dict[str, tuple[float, ...]], list[str], str]:
    events = PortEventConfig(p_knock=0.5, drift_rad_s=1e-4)
    report = execute_port_plan(port, plan, seed=seed, events=events, stop_on_failure=False)
    return (dict(report.final_poses), [e.description for e in report.events],
            report.final_text)


def test_small_port_same_seed_same_final_poses(small_port: PortScenario) -> None:
    plan = list(SMALL_PORT_PLAN)
    poses, events, text = _port_events_run(small_port, plan, 1)
    assert len(events) >= 2  # the drift and at least one knock
    assert _port_events_run(small_port, plan, 1) == (poses, events, text)
    assert _port_events_run(small_port, plan, 2)[0] != poses


# A Caserta-like bay (50 mm cells, 40 mm containers): c1 alone at tier 1 between a five-high
# stack and a single container; its retrieval reaches 200 mm below the next stack's top.
DEEP_BAY = [[1], [6, 5, 4, 3, 2], [7]]
DEEP_BAY_PLAN = parse_plan_lines([
    "(retrieve-small c1 b1t1c1 b1t2c1 b1c1 r1 r2)",
    "(retrieve-small c2 b1t5c2 b1t6c2 b1c2 r2 r3)",
])


def _deep_bay_run() -> list[tuple[bool, tuple[str, ...], str]]:
    from vgp.model.brp import brp_scenario

    rep = execute_port_plan(brp_scenario(DEEP_BAY, "deep-bay"), DEEP_BAY_PLAN)
    return [(s.ok, tuple(f"{c.body}/{c.other}" for c in s.contacts), s.message)
            for s in rep.steps]


def test_no_arm_link_passes_through_a_neighbouring_container_on_a_caserta_bay() -> None:
    """Issue 19: the wrist flange passed through the next stack in 46 of 149 Caserta
    pick-and-places, unseen while arm geoms did not collide. Now they do, and every contact
    of a link with another container fails the step."""
    assert _deep_bay_run() == [(True, (), "ok"), (True, (), "ok")]


def test_the_deep_bay_run_sees_a_link_in_the_next_stack_with_the_short_tool(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The control of the test above: with the tool's old length (no pedestal) the path
    probe refuses the retrieval before moving; without the probe the run moves and reports
    the wrist in the five-high stack."""
    from vgp.exec.physics import ArmSimulation
    from vgp.world.port_layout import PortLayout

    monkeypatch.setattr(PortLayout, "tool_extension_m", lambda self: 0.0)
    ok, contacts, message = _deep_bay_run()[0]
    assert not ok and not contacts and message.startswith("refused before moving")
    assert "container_c" in message
    monkeypatch.setattr(ArmSimulation, "path_clash", lambda self, wps, paths: "")
    ok, contacts, message = _deep_bay_run()[0]
    assert not ok
    assert any(pair.split("/")[0].startswith(("wrist", "gripper")) and "/container_c" in pair
               for pair in contacts), contacts
