"""The arm collides in simulation and the executor reports its unintended contacts (issue 19)."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from vgp.exec.executor import execute_port_plan
from vgp.exec.motion import Waypoint
from vgp.exec.physics import Failure
from vgp.exec.port_sim import PortSimulation
from vgp.model.plan import Action
from vgp.model.port import Cell, PortScenario, Size


def test_arm_geoms_collide_with_the_scene_not_with_each_other(port: PortScenario) -> None:
    sim = PortSimulation(port)
    m = sim.model
    arm = [g for g in range(m.ngeom) if sim._arm_body[m.geom_bodyid[g]]]
    box = m.geom(sim.containers[0].name).id
    moving = [g for g in arm if m.geom_bodyid[g] != m.body("base").id]
    assert moving, "the arm has geoms"
    for g in moving:  # MuJoCo's filter: (contype_a & conaffinity_b) | (contype_b & conaffinity_a)
        assert (m.geom_contype[g] & m.geom_conaffinity[box]) | (
            m.geom_contype[box] & m.geom_conaffinity[g])
        for h in moving:
            assert not (m.geom_contype[g] & m.geom_conaffinity[h])
    sim.close()


def test_pressing_the_tool_into_a_container_that_is_not_the_target_is_a_contact(
    port: PortScenario,
) -> None:
    sim = PortSimulation(port)
    info = next(c for c in sim.containers if c.container == "L")
    top = sim.container_position("L") + np.array([0.0, 0.0, info.half_m[2]])
    x, y, z = (float(v) for v in top)
    sim.begin_step(None)  # no target: the arm may touch nothing
    travel: list[float] = []
    for path in sim.plan_paths([Waypoint("above L", (x, y, z + 0.05)),
                                Waypoint("into L", (x, y, z - 0.01))], "test"):
        sim._move(path, travel)
    contacts = sim.step_contacts()
    assert [(c.body, c.other) for c in contacts][:1] == [("gripper", info.name)]
    assert contacts[0].depth_mm > 1.0 and contacts[0].force_n > 0.0
    res = sim.step_result(0, "(test)", [], travel, 0.0, 0.0, None)
    assert not res.ok and Failure.CONTACT in res.failures and info.name in res.message
    sim.close()


def test_the_tiny_port_plan_runs_without_contacts(
    port: PortScenario, port_plan: list[Action]
) -> None:
    rep = execute_port_plan(port, port_plan)
    assert rep.goal_reached and rep.contact_count == 0
    assert rep.as_dict()["contacts"] == 0
    assert all(s["contacts"] == [] for s in rep.as_dict()["steps"])


def test_support_is_what_the_body_stands_on(port: PortScenario) -> None:
    sim = PortSimulation(port)
    by = {c.container: c for c in sim.containers}
    assert sim._support_of(by["L"]) == {sim._body_id[by["A"].name], sim._body_id[by["B"].name]}
    assert sim._support_of(by["A"]) == {0}  # the floor, a world geom
    assert port.container("L").size is Size.LARGE and Cell(1, 2, 1) == port.initial.positions["L"]
    sim.close()


def test_a_path_through_a_neighbour_is_refused_before_the_arm_moves(port: PortScenario) -> None:
    sim = PortSimulation(port)
    info = next(c for c in sim.containers if c.container == "L")
    x, y, z = (float(v) for v in sim.container_position("L"))
    sim.begin_step(None)
    wps = [Waypoint("above L", (x, y, z + 0.1)), Waypoint("into L", (x, y, z))]
    paths = sim.plan_paths(wps, "test")
    q0 = sim.measured_q()
    clash = sim.path_clash(wps, paths)
    assert clash.startswith("into L: ") and info.name in clash and "would pass" in clash
    assert np.array_equal(sim.measured_q(), q0)  # the probe moved nothing
    assert sim.path_clash(wps[:1], paths[:1]) == ""  # above L: clear
    sim.begin_step(info.name)  # L is the step's target: the arm may touch it
    assert info.name not in sim.path_clash(wps, paths)
    sim.close()
