"""Reachability before execution: can the arm serve every place a port plan may use?

A plan check (``PortSimulation.check_plan_reachable``) solves IK along one plan; this module
checks the scenario itself, before any plan: for every stack position of the port (each cell,
and each pair of cells a large container may stand on) and every deck position of the ship,
the tool's vertical line from the transfer height for max-height stacks down to the grasp on
a tier-1 container (every tier's grasp and release lie on it), solved by IK with 3 cm knots
and the posture rules of :meth:`vgp.exec.robot.ArmModel.posture_problem`. The arm is the port
scene's: the lengthened tool on its pedestal (:mod:`vgp.world.port_layout`). Pinocchio only,
no MuJoCo, so ``vgp generate port`` can afford it.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from vgp.errors import VgpError
from vgp.exec.ik import IKError, IKOptions, solve_ik, tool_down_pose
from vgp.exec.motion import MotionOptions, Waypoint, joint_path
from vgp.exec.robot import ArmModel
from vgp.model.port import Cell, PortScenario, Size
from vgp.world.port_layout import PortLayout

LINE_SPACING_M = 0.03  # knots down a line: reach changes slowly along it, and it is cheaper


class UnreachableScenario(VgpError):
    """A scenario with places the arm cannot serve; the message names every one."""


def port_arm(layout: PortLayout) -> ArmModel:
    """The arm of the port scene for ``layout``: lengthened tool, base on its pedestal."""
    base = pin.SE3(np.eye(3), np.array([0.0, 0.0, layout.base_height_m()]))
    return ArmModel(world_to_base=base, tool_extension_m=layout.tool_extension_m())


Line = tuple[str, float, float, float]


def _lines(layout: PortLayout, large: bool, press_m: float) -> list[Line]:
    """(name, x, y, lowest tool z) of every vertical tool line a plan may use."""
    lay = layout
    out = []
    for bay in range(1, lay.depth + 1):
        sizes = [Size.SMALL] + ([Size.LARGE] if large else [])
        for size in sizes:
            for column in range(1, lay.width + (0 if size is Size.LARGE else 1)):
                x, y, z = lay.centre(size, Cell(bay, 1, column))
                where = f"b{bay}c{column}" + ("-" + str(column + 1) if size is Size.LARGE else "")
                out.append((where, x, y, z + lay.half_extents(size)[2] - press_m))
    for pos in range(lay.deck_positions):
        x, y, z = lay.slot_centre(pos * lay.deck_tiers)
        out.append((f"ship slot {pos * lay.deck_tiers}", x, y, z + lay.box_height_m / 2 - press_m))
    return out


def port_reach_problems(
    scenario: PortScenario,
    layout: PortLayout | None = None,
    motion: MotionOptions | None = None,
    ik: IKOptions | None = None,
) -> list[str]:
    """What the arm cannot reach in ``scenario`` (one message per stack or deck position,
    the highest unreachable height named), empty when everything is reachable."""
    lay = layout or PortLayout.for_scenario(scenario)
    mo = motion or MotionOptions()
    arm = port_arm(lay)
    safe = lay.safe_height_m(mo.clearance_m)
    large = any(c.size is Size.LARGE for c in scenario.containers)
    problems = []
    for where, x, y, low in _lines(lay, large, mo.grasp_press_m):
        top = (x, y, safe)
        try:
            q = solve_ik(arm, tool_down_pose(top, mo.yaw_rad), None, ik).q
            joint_path(arm, top, Waypoint(f"down to tier 1 at {where}", (x, y, low), mo.yaw_rad),
                       q, where, ik, spacing_m=LINE_SPACING_M)
        except IKError as e:
            z = 1000 * float(e.target.translation[2])
            problems.append(f"{where} ({1000 * x:.0f}, {1000 * y:.0f} mm): tool at "
                            f"{z:.0f} mm not reachable ({e.reason})")
    return problems


def check_port_reachable(scenario: PortScenario, layout: PortLayout | None = None,
                         motion: MotionOptions | None = None) -> None:
    """Raise :class:`UnreachableScenario` naming every place the arm cannot serve."""
    problems = port_reach_problems(scenario, layout, motion)
    if problems:
        more = f" (and {len(problems) - 3} more)" if len(problems) > 3 else ""
        raise UnreachableScenario(
            f"scenario '{scenario.name}': the arm cannot reach {len(problems)} place(s): "
            + "; ".join(problems[:3]) + more)
