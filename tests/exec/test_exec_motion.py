"""Waypoints, straight tool paths and limited trajectories."""

from __future__ import annotations

import numpy as np
import pytest

from vgp.exec.ik import IKError, solve_ik, tool_down_pose
from vgp.exec.motion import (
    Gripper,
    MotionOptions,
    Segment,
    action_waypoints,
    check_plan_reachable,
    joint_path,
    safe_height_m,
)
from vgp.exec.robot import ArmModel
from vgp.model.plan import Action, parse_action
from vgp.world.layout import BoardLayout

LAYOUT = BoardLayout.for_board(3, 3, 0.05)


def test_pick_and_place_waypoints_follow_the_issue_sequence() -> None:
    steps = ["(move-arm c-0-0 c-1-2)", "(pick a c-1-2)", "(move-arm c-1-2 c-2-0)",
             "(place a c-2-0)"]
    wps = [w for s in steps for w in action_waypoints(parse_action(s), LAYOUT)]
    labels = [w.label for w in wps]
    assert labels == ["above c-1-2", "descend to c-1-2", "lift from c-1-2", "above c-2-0",
                      "descend to c-2-0", "lift from c-2-0"]
    assert [w.gripper for w in wps] == [Gripper.KEEP, Gripper.GRASP, Gripper.KEEP, Gripper.KEEP,
                                         Gripper.RELEASE, Gripper.KEEP]
    safe = safe_height_m(LAYOUT, MotionOptions())
    assert wps[0].position_m[2] == pytest.approx(safe)
    top = LAYOUT.top_z_m + LAYOUT.block_size_m
    assert wps[1].position_m[2] < top < wps[4].position_m[2]  # press to grasp, gap to place
    assert wps[1].position_m[:2] == pytest.approx(LAYOUT.cell_xy((1, 2)))


def test_unknown_action_and_bad_cell() -> None:
    with pytest.raises(ValueError, match="unknown mixed-pieces action"):
        action_waypoints(Action("stack", ("a", "b")), LAYOUT)
    with pytest.raises(ValueError, match="cell c-R-C"):
        action_waypoints(Action("pick", ("a", "nowhere")), LAYOUT)


def test_segment_respects_velocity_and_acceleration_limits(arm: ArmModel) -> None:
    lim = arm.limits(velocity_rad_s=1.0, acceleration_rad_s2=3.0)
    q0 = np.zeros(6)
    q1 = np.array([1.2, -0.4, 0.8, 0.0, 0.3, -2.0])
    seg = Segment.between(q0, q1, lim)
    dt = 1e-3
    t = np.arange(0.0, seg.duration_s + dt, dt)
    q, qd = seg.sample(t)
    assert q[0] == pytest.approx(q0)
    assert q[-1] == pytest.approx(q1)
    assert np.abs(qd).max() <= 1.0 + 1e-6
    acc = np.diff(qd, axis=0) / dt
    assert np.abs(acc).max() <= 3.0 * 1.01
    assert np.abs(qd[0]).max() < 1e-9 and np.abs(qd[-1]).max() < 1e-9  # rest to rest


def test_descent_path_is_straight(arm: ArmModel) -> None:
    """Joint interpolation swings the cup 7.6 mm sideways; the knotted path must not."""
    x, y = LAYOUT.cell_xy((0, 0))
    start = (x, y, 0.13)
    wp = action_waypoints(parse_action("(pick a c-0-0)"), LAYOUT)[0]
    q0 = solve_ik(arm, tool_down_pose(start)).q
    knots = joint_path(arm, start, wp, q0, "0 (pick a c-0-0)")
    seg = Segment.plan(knots, arm.limits())
    q, _ = seg.sample(np.linspace(0.0, seg.duration_s, 200))
    lateral = [np.hypot(*(arm.fk(qq).translation[:2] - np.array([x, y]))) for qq in q]
    assert max(lateral) < 5e-4


def test_unreachable_plan_is_caught_before_motion_and_names_the_step(arm: ArmModel) -> None:
    far = BoardLayout(3, 3, 0.05, 1.2, 0.0, 0.001, 0.04)
    q0 = np.array([-0.3, -1.31, 2.28, -2.54, -np.pi / 2, 0.0])
    plan = [parse_action("(move-arm c-2-2 c-2-2)"), parse_action("(move-arm c-2-2 c-0-0)")]
    with pytest.raises(IKError) as info:
        check_plan_reachable(arm, far, plan, q0)
    msg = str(info.value)
    assert msg.startswith("step 0 (move-arm c-2-2 c-2-2)")
    assert "mm" in msg and "residual" in msg


@pytest.mark.parametrize(("src", "dst"), [((0, 0), (2, 2)), ((0, 2), (2, 0)), ((1, 1), (1, 2))])
def test_knotted_transfer_stays_within_limits(
    arm: ArmModel, src: tuple[int, int], dst: tuple[int, int]
) -> None:
    """A straight tool line bends the joint path at every knot; the spline through the knots
    keeps velocity and acceleration continuous and within the limits all along."""
    lay = BoardLayout.for_board(8, 8, 0.05)
    lim = arm.limits()
    h = safe_height_m(lay, MotionOptions())
    a, b = lay.cell_xy((3 * src[0], 3 * src[1])), lay.cell_xy((3 * dst[0] + 1, 3 * dst[1] + 1))
    q0 = solve_ik(arm, tool_down_pose((*a, h))).q
    wp = action_waypoints(Action("move-arm", ("c-0-0", f"c-{3 * dst[0] + 1}-{3 * dst[1] + 1}")),
                          lay)[0]
    knots = joint_path(arm, (*a, h), wp, q0, "0 (move-arm)")
    assert knots.shape[0] > 3
    seg = Segment.plan(knots, lim)
    dt = 1e-4
    t = np.arange(0.0, seg.duration_s + dt, dt)
    q, qd, qdd = seg.sample_all(t)
    assert q[0] == pytest.approx(knots[0]) and q[-1] == pytest.approx(knots[-1])
    v, acc = np.asarray(lim.velocity_rad_s), np.asarray(lim.acceleration_rad_s2)
    assert (np.abs(qd) <= v * (1 + 1e-6)).all()
    assert (np.abs(qdd) <= acc * (1 + 1e-6)).all()
    fd = np.diff(qd, axis=0) / dt  # no velocity jumps at the knots
    assert (np.abs(fd) <= acc * 1.01).all()
    assert np.abs(qd[0]).max() < 1e-9 and np.abs(qd[-1]).max() < 1e-9
    # and the tool stays on the straight line between the two points
    p0, p1 = np.array([*a, h]), np.array(wp.position_m)
    d = (p1 - p0) / np.linalg.norm(p1 - p0)
    for qq in q[::100]:
        off = arm.fk(qq).translation - p0
        assert np.linalg.norm(off - np.dot(off, d) * d) < 1e-4
    assert b == pytest.approx(wp.position_m[:2])
