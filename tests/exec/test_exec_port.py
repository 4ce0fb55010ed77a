"""Port scenes and execution: geometry, action mapping, read-back, end to end, events."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from pathlib import Path

import mujoco
import numpy as np
import pytest

from vgp.exec.events import EventKind, PortEventConfig, PortEvents
from vgp.exec.executor import check_actions, execute_port_plan
from vgp.exec.ik import IKError
from vgp.exec.physics import Failure
from vgp.exec.port_moves import parse_port_cell, port_move
from vgp.exec.port_scene import PERSPECTIVE_CAMERA, TOP_CAMERA, build_port_scene
from vgp.exec.port_sim import PortSimulation
from vgp.exec.reach import UnreachableScenario
from vgp.model.plan import Action, parse_plan_lines
from vgp.model.port import Cell, PortScenario, Size, load_port
from vgp.model.yamlio import load_yaml
from vgp.world.port_layout import PortLayout


def test_plan_is_valid_by_the_oracle(port: PortScenario, port_plan: list[Action]) -> None:
    plan = port_plan
    states, _ = port.replay([(a.name, a.args) for a in plan])
    assert port.goal_reached(states[-1])
    assert check_actions(port, plan) == []


def test_layout_geometry(port: PortScenario) -> None:
    lay = PortLayout.for_scenario(port)
    # bays run away from the arm, the ship nearest; column 1 at +y; tiers one cell apart
    assert lay.x_of(lay.ship_at.bay) < lay.x_of(1)
    assert lay.y_of(1) > lay.y_of(4)
    a = lay.centre(Size.SMALL, Cell(1, 1, 1))
    b = lay.centre(Size.SMALL, Cell(1, 2, 1))
    assert b[2] - a[2] == pytest.approx(port.cell_size)
    # a large container's centre lies between its two columns
    large = lay.centre(Size.LARGE, Cell(1, 2, 1))
    assert large[1] == pytest.approx((lay.y_of(1) + lay.y_of(2)) / 2)
    for size, cell in [(Size.SMALL, Cell(1, 2, 4)), (Size.LARGE, Cell(1, 1, 3))]:
        anchor, off = lay.nearest_anchor(size, lay.centre(size, cell))
        assert anchor == cell and off == pytest.approx(0.0)
        assert lay.in_port(size, cell)
    assert not lay.in_port(Size.LARGE, Cell(1, 1, 4))  # its right half is outside
    assert lay.slot_at(lay.slot_centre(0)) == 0 and lay.slot_at(a) is None
    # the carried container's bottom clears the tallest stack
    top = lay.z_bottom(port.max_height + 1)
    assert lay.safe_height_m(0.05) - lay.box_height_m > top


def test_actions_map_to_moves(port: PortScenario, port_plan: list[Action]) -> None:
    relocate, retrieve, insert = (port_move(port, a.name, a.args) for a in port_plan)
    assert (relocate.container.name, relocate.source, relocate.destination) == (
        "L", Cell(1, 2, 1), Cell(1, 1, 3))
    assert (retrieve.source, retrieve.destination) == (Cell(1, 1, 1), None)
    assert (insert.source, insert.destination) == (None, Cell(1, 2, 3))
    assert not port_move(port, "aim-small", ("a", "b1t1c1", "b1c1", "r1")).moves
    assert parse_port_cell("B2T3C4") == Cell(2, 3, 4)
    for name, args, message in [
        ("fly-small", ("a",), "unknown port action"),
        ("retrieve-small", ("a", "b1t1c1"), "takes 6 arguments"),
        ("retrieve-small", ("z", "b1t1c1", "b1t2c1", "b1c1", "r1", "r2"), "unknown container"),
        ("retrieve-large", ("a", "b1t1c1", "b1t1c2", "x", "y", "s", "t", "r1", "r2"), "is small"),
        ("insert-small", ("s", "b1t9c1", "b1t8c1"), "outside the port"),
    ]:
        with pytest.raises(ValueError, match=message):
            port_move(port, name, args)


def test_scene_puts_containers_in_their_cells(port: PortScenario) -> None:
    scene = build_port_scene(port)
    m = scene.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert {c.container for c in scene.containers} == {"A", "B", "L", "S"}
    for c in scene.containers:
        pos = d.xpos[m.body(c.name).id]
        if c.container == "S":
            assert scene.layout.slot_at(pos) == scene.ship_slots["S"]
            continue
        anchor, off = scene.layout.nearest_anchor(c.size, pos)
        assert anchor == port.initial.positions[c.container] and off < 1e-9
    assert m.camera(TOP_CAMERA).id >= 0 and m.camera(PERSPECTIVE_CAMERA).id >= 0


def test_world_state_reads_the_initial_stacks(port: PortScenario) -> None:
    sim = PortSimulation(port)
    ws = sim.world_state()
    assert ws.state == port.initial
    assert ws.text == port.state_text(port.initial)
    assert ws.misplaced == () and ws.lost == () and ws.held is None
    img = sim.render(TOP_CAMERA, 96, 96, show_arm=False)
    assert img.shape == (96, 96, 3) and img.std() > 10
    sim.close()


def test_port_plan_reaches_the_goal_read_back(port: PortScenario, port_plan: list[Action]) -> None:
    report = execute_port_plan(port, port_plan)
    assert report.completed and report.goal_reached, report.steps
    assert report.ship_arrivals == ("A",)
    d = report.as_dict()
    assert d["final_state"] == (
        "# bay 1\n. . S .\n. B L L\n\n# ship: A\n"
    )
    assert all(s["tcp_error_mm"] < 3 for s in d["steps"])
    assert report.measured_travel_mm > 1000


def _final_poses(port: PortScenario, plan: list[Action], seed: int) -> np.ndarray:
    sim = PortSimulation.for_plan(port, plan)
    events = PortEvents(PortEventConfig(p_knock=0.5, drift_rad_s=2e-4), seed)
    events.start(sim)
    for i, action in enumerate(plan):
        events.before_step(sim, i, action)
        sim.execute(i, action)
    qpos = np.array(sim.data.qpos)
    sim.close()
    return qpos


def test_same_seed_same_final_poses(port: PortScenario, port_plan: list[Action]) -> None:
    a = _final_poses(port, port_plan, 5)
    assert np.array_equal(a, _final_poses(port, port_plan, 5))
    assert not np.array_equal(a, _final_poses(port, port_plan, 6))


def test_knock_options_need_an_uncovered_container_and_flat_support(
    port: PortScenario, port_plan: list[Action]
) -> None:
    plan = port_plan
    sim = PortSimulation.for_plan(port, plan)
    # only L is uncovered, and a one-cell push would leave it half supported
    assert PortEvents.knock_options(sim) == []
    assert sim.execute(0, plan[0]).ok  # L now stands on the floor at c3-c4
    assert PortEvents.knock_options(sim) == [
        ("A", Cell(1, 1, 1), Cell(1, 2, 2)),
        ("B", Cell(1, 1, 2), Cell(1, 2, 1)),
        ("B", Cell(1, 1, 2), Cell(1, 2, 3)),
    ]
    log = PortEvents(PortEventConfig(p_knock=1.0), seed=0).before_step(sim, 1, plan[1])
    assert [e.kind for e in log] == [EventKind.KNOCK]
    name, *_, dst = log[0].description.split()  # "B knocked from b1t1c2 to b1t2c3"
    ws = sim.world_state()
    assert ws.state.positions[name] == parse_port_cell(dst) and ws.misplaced == ()
    sim.close()


def test_a_knocked_container_blocks_the_next_pick(
    port: PortScenario, port_plan: list[Action]
) -> None:
    plan = port_plan
    sim = PortSimulation.for_plan(port, plan)
    assert sim.execute(0, plan[0]).ok
    sim.knock("B", Cell(1, 2, 1))  # onto A, which the plan retrieves next
    sim.settle(0.2)
    assert sim.world_state().text.splitlines()[1:3] == ["B . . .", "A . L L"]
    res = sim.execute(1, plan[1])
    assert not res.ok and res.failures == (Failure.BLOCKED,)
    assert res.message == "B is on top of A"
    assert sim.held is None and sim.world_state().state.positions["A"] == Cell(1, 1, 1)
    sim.close()


def test_drift_accumulates_and_is_drawn_per_seed(port: PortScenario) -> None:
    sim = PortSimulation(port)
    log = PortEvents(PortEventConfig(drift_rad_s=1e-3), seed=1).start(sim)
    assert [e.kind for e in log] == [EventKind.DRIFT]
    sim.settle(0.5)
    assert np.allclose(sim.joint_offset(), sim.drift_rate_rad_s * sim.data.time)
    assert np.abs(sim.joint_offset()).max() > 0
    sim.close()


def test_unreachable_port_is_refused_before_motion(
    tmp_path: Path, port_text: str, port_plan: list[Action]
) -> None:
    far = port_text.replace("depth: 1", "depth: 9").replace(
        "bays: |\n  L L . .\n  A B . .\n",
        "bays: |\n" + "  . . . .\n  . . . .\n\n" * 8 + "  L L . .\n  A B . .\n")
    far = far.replace("at: [1, 2, 3]", "at: [9, 2, 3]")
    path = tmp_path / "far.yaml"
    path.write_text(far, encoding="utf-8")
    scenario = load_port(load_yaml(path))
    plan = parse_plan_lines([str(a).replace("b1", "b9") for a in port_plan])
    # The scenario's check names the far bays first (b7..b9 lie beyond 0.8 m) ...
    with pytest.raises(UnreachableScenario, match=r"cannot reach \d+ place\(s\): b7c1 "):
        execute_port_plan(scenario, plan)
    # ... and the plan's own check the first step that goes there.
    sim = PortSimulation.for_plan(scenario, plan)
    with pytest.raises(IKError, match=r"^step 0 \(relocate-large l b9t2c1"):
        sim.check_plan_reachable(plan)
    sim.close()


def test_vacuum_loss_drops_the_container_mid_transfer(
    port: PortScenario, port_plan: list[Action]
) -> None:
    sim = PortSimulation.for_plan(port, port_plan)
    log = PortEvents(PortEventConfig(p_vacuum_loss=1.0), seed=2).before_step(
        sim, 0, port_plan[0])
    assert [e.kind for e in log] == [EventKind.VACUUM_LOSS]
    res = sim.execute(0, port_plan[0])
    assert not res.ok and Failure.DROPPED in res.failures
    assert res.message.startswith("dropped L during the transfer")
    ws = sim.world_state()  # wherever L fell, the read-back accounts for it, nothing is held
    assert ws.held is None and sim.held is None
    assert "L" in ws.state.positions or "L" in {o.container for o in ws.lost}
    sim.close()


def test_port_scene_draws_table_floor_ship_and_labelled_containers(port: PortScenario) -> None:
    """Small and large containers carry one of the paper's 12 letters on the top face
    (``container_labels``: black containers with white letters and white with black, as the
    paper's blocks); the ship's deck is drawn beside the stacks; both cameras exist."""
    from vgp.exec.port_scene import label_face
    from vgp.model.mixed_pieces import letter_colour
    from vgp.world.port_layout import container_labels

    scene = build_port_scene(port)
    m = scene.model
    for geom in ("table", "port_floor", "ship_deck"):
        assert m.geom(geom).id >= 0
    sizes = {c.container: c.size for c in scene.containers}
    assert sizes["L"] is Size.LARGE and sizes["A"] is Size.SMALL
    for c in scene.containers:
        hx, hy, _ = c.half_m
        assert (hy > 1.5 * hx) == (c.size is Size.LARGE)  # a large one spans two columns
        t = m.texture(f"label_{c.container}")
        w = int(t.width[0])
        adr = int(m.tex_adr[t.id])
        faces = m.tex_data[adr : adr + 6 * w * w * 3].reshape(6, w, w, 3).astype(int)
        assert c.letter == container_labels(x.name for x in port.containers)[c.container]
        assert np.array_equal(faces[4], label_face(c.letter, hy / hx).astype(int))
        dark = letter_colour(c.letter) == "black"
        assert (faces[4][0, 0].mean() < 60) == dark  # background at the face's corner
        strokes = (np.abs(faces[4] - (235 if dark else 25)) < 30).all(axis=2).sum()
        assert strokes > 300
    sim = PortSimulation(port)
    img = sim.render(PERSPECTIVE_CAMERA, 96, 72)
    assert img.shape == (72, 96, 3) and img.std() > 10
    sim.close()


def test_deck_slots_are_one_cell_wide_without_large_containers(port: PortScenario) -> None:
    from vgp.model.brp import brp_scenario

    brp = brp_scenario([[3, 7, 1], [2, 6, 5], [8, 9, 4]], "data3-3-1")
    lay = PortLayout.for_scenario(brp)
    assert lay.slot_cells == 1 and lay.ship_slots == 9
    # Nothing starts on the ship, so slots stack max_height (5) high: two deck positions.
    assert lay.deck_tiers == brp.max_height == 5 and lay.deck_positions == 2
    ys = [lay.slot_xy(k)[1] for k in range(0, lay.ship_slots, lay.deck_tiers)]
    assert np.diff(ys) == pytest.approx([-brp.cell_size])  # neighbours, one cell apart
    zs = [lay.slot_centre(k)[2] for k in range(lay.deck_tiers)]
    assert np.diff(zs) == pytest.approx([brp.cell_size] * 4)  # one tier apart
    for k in range(lay.ship_slots):
        assert lay.slot_at(lay.slot_centre(k)) == k
    assert PortLayout.for_scenario(port).slot_cells == 2  # port has the large L
    assert PortLayout.for_scenario(port).deck_tiers == 1  # S is taken from the ship


def test_brp_instance_executes_to_the_goal(tmp_path: Path) -> None:
    """A Caserta 3x3 instance (nine retrievals in order, restricted relocations) planned by
    gps: every container reaches the ship in priority order, read back from the simulator."""
    from vgp.model.brp import brp_scenario
    from vgp.model.port import port_scenario_to_yaml
    from vgp.planning import PlanOptions, load, plan

    brp = brp_scenario([[3, 7, 1], [2, 6, 5], [8, 9, 4]], "data3-3-1")
    path = tmp_path / "brp.yaml"
    path.write_text(port_scenario_to_yaml(brp), encoding="utf-8")
    outcome = plan(load([str(path)]), PlanOptions(time_limit=600))
    assert outcome.status == "solved"
    report = execute_port_plan(brp, outcome.plan)
    assert report.completed and report.goal_reached, [s.message for s in report.steps]
    assert report.ship_arrivals == brp.retrievals


def test_container_labels_are_the_twelve_letters() -> None:
    """Names that are one of the 12 letters keep it; the others take the free letters in
    natural name order, black and white by turns; past 12 containers letters repeat and
    (letter, size) pairs worn twice name no container."""
    from vgp.model.mixed_pieces import LETTERS
    from vgp.model.port import Container
    from vgp.world.port_layout import LABEL_ORDER, container_labels, containers_by_label

    assert sorted(LABEL_ORDER) == sorted(LETTERS) and LABEL_ORDER[:4] == ("A", "X", "V", "Y")
    assert container_labels("AXKTVZ") == {x: x for x in "AXKTVZ"}
    assert container_labels(["B", "A", "C", "M"]) == {"A": "A", "B": "X", "C": "V", "M": "Y"}
    brp = container_labels([f"c{k}" for k in range(1, 15)])
    assert list(brp)[:3] == ["c1", "c2", "c3"] and brp["c10"] == "U"
    assert set(list(brp.values())[:12]) == set(LETTERS)  # the first 12 all differ
    assert brp["c13"] == "A" and brp["c14"] == "X"  # then they repeat
    cs = [Container(f"c{k}", Size.SMALL) for k in range(1, 14)] + [Container("L", Size.LARGE)]
    named = containers_by_label(cs)
    assert ("A", Size.SMALL) not in named  # c1 and c13
    assert named[("V", Size.SMALL)] == "c3"
    assert named[(container_labels(c.name for c in cs)["L"], Size.LARGE)] == "L"


@pytest.mark.parametrize("name", ["small.yaml", "brp_3x3.yaml"])
def test_port_top_camera_frames_the_tallest_stacks_under_camera_error(name: str) -> None:
    """The port and the ship at the height of the tallest stack possible stay in view of the
    top camera moved by +-2 cm and turned by +-2 deg on every axis at once."""
    from test_exec_scene import _in_view_under_error

    from vgp.exec.port_scene import PORT_TOP_FOVY_DEG, port_top_camera_height

    sc = load_port(load_yaml(Path(__file__).resolve().parents[2] / "problems" / "port" / name))
    scene = build_port_scene(sc)
    lay = scene.layout
    m = scene.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    eye = np.array(d.cam_xpos[m.camera(TOP_CAMERA).id])
    assert eye[2] == pytest.approx(port_top_camera_height(lay))
    x0, x1, y0, y1 = lay.extent_xy()
    top = lay.z_bottom(lay.max_height + 1)
    pts = np.array([[x, y, z] for x in (x0, x1) for y in (y0, y1) for z in (lay.floor_z_m, top)])
    assert _in_view_under_error(eye, pts, PORT_TOP_FOVY_DEG, 0.02, 2.0) > 0.05
