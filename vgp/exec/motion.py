"""From plan steps to motion: Cartesian waypoints, IK joint goals, limited joint trajectories.

A pick-and-place is ``move-arm, pick, move-arm, place``; the waypoints follow the issue's
sequence: above the source (move-arm), descend, grasp, lift to the safe height (pick), transfer
(move-arm), descend, release, lift (place). Every waypoint's IK is solved before the step moves,
so an unreachable target is an :class:`IKError` naming the step, not a motion that stops halfway.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Protocol

import numpy as np

from vgp.exec.ik import IKError, IKOptions, solve_ik, tool_down_pose
from vgp.exec.robot import (
    DEFAULT_ACCELERATION_RAD_S2,
    DEFAULT_VELOCITY_RAD_S,
    ArmModel,
    FloatArray,
    JointLimits,
)
from vgp.model.mixed_pieces import Cell, parse_cell_name
from vgp.world.layout import BoardLayout

MIN_SEGMENT_S = 0.05
PATH_SPACING_M = 0.01  # IK knots along a straight tool path


class ActionLike(Protocol):
    """What a plan step must offer (``vgp.model.plan.Action`` does)."""

    @property
    def name(self) -> str: ...

    @property
    def args(self) -> tuple[str, ...]: ...


class Gripper(Enum):
    KEEP = "keep"
    GRASP = "grasp"
    RELEASE = "release"


@dataclass(frozen=True)
class Waypoint:
    """A tool-down pose to reach, and what the vacuum does on arrival."""

    label: str  # e.g. "descend to c-0-1"
    position_m: tuple[float, float, float]
    yaw_rad: float = 0.0
    gripper: Gripper = Gripper.KEEP


@dataclass(frozen=True)
class MotionOptions:
    clearance_m: float = 0.05  # carried block's bottom above the other blocks' tops
    place_gap_m: float = 0.002  # released block's bottom above the board
    grasp_press_m: float = 0.001  # cup pressed into the block's top when grasping
    yaw_rad: float = 0.0  # tool yaw, fixed so blocks keep their orientation
    velocity_rad_s: float = DEFAULT_VELOCITY_RAD_S  # every joint
    acceleration_rad_s2: float = DEFAULT_ACCELERATION_RAD_S2


def safe_height_m(layout: BoardLayout, opt: MotionOptions) -> float:
    """Tool height for transfers: a carried block clears every block on the board."""
    return layout.top_z_m + 2 * layout.block_size_m + opt.clearance_m


def step_label(index: int, action: ActionLike) -> str:
    return f"{index} " + "(" + " ".join((action.name, *action.args)) + ")"


def _cell_arg(action: ActionLike, pos: int) -> Cell:
    try:
        return parse_cell_name(action.args[pos])
    except (IndexError, ValueError):
        raise ValueError(f"{action.name}: argument {pos + 1} must be a cell c-R-C") from None


def action_cell(action: ActionLike) -> Cell:
    """The cell an action ends at: move-arm's destination, pick's or place's cell (all are the
    second argument)."""
    if action.name in ("move-arm", "pick", "place"):
        return _cell_arg(action, 1)
    raise ValueError(f"unknown mixed-pieces action '{action.name}' (move-arm, pick, place)")


def action_waypoints(
    action: ActionLike, layout: BoardLayout, opt: MotionOptions | None = None
) -> list[Waypoint]:
    """The Cartesian waypoints of one plan step."""
    o = opt or MotionOptions()
    cell = action_cell(action)
    x, y = layout.cell_xy(cell)
    name = f"c-{cell[0]}-{cell[1]}"
    safe = safe_height_m(layout, o)
    block_top = layout.top_z_m + layout.block_size_m
    if action.name == "move-arm":
        return [Waypoint(f"above {name}", (x, y, safe), o.yaw_rad)]
    if action.name == "pick":
        return [
            Waypoint(f"descend to {name}", (x, y, block_top - o.grasp_press_m), o.yaw_rad,
                     Gripper.GRASP),
            Waypoint(f"lift from {name}", (x, y, safe), o.yaw_rad),
        ]
    # place: the block hangs below the cup, its bottom place_gap_m above the board.
    return [
        Waypoint(f"descend to {name}", (x, y, block_top + o.place_gap_m), o.yaw_rad,
                 Gripper.RELEASE),
        Waypoint(f"lift from {name}", (x, y, safe), o.yaw_rad),
    ]


def joint_path(
    arm: ArmModel,
    start_m: Sequence[float],
    waypoint: Waypoint,
    q_start: FloatArray,
    step: str,
    ik_options: IKOptions | None = None,
    spacing_m: float = PATH_SPACING_M,
) -> FloatArray:
    """Joint knots (n, nq) along the straight tool line from ``start_m`` to the waypoint.

    Joint-space interpolation between the end poses swings the tool up to 7.6 mm sideways on a
    9 cm descent (measured), more than the 1 cm between blocks; IK at every ``spacing_m`` keeps
    the cup on the line. Knots are warm-started one from the next, so each costs ~0.1 ms.
    """
    a = np.asarray(start_m, dtype=float)
    b = np.asarray(waypoint.position_m, dtype=float)
    n = max(1, math.ceil(float(np.linalg.norm(b - a)) / spacing_m))
    knots = [np.asarray(q_start, dtype=float)]
    for k in range(1, n + 1):
        p = a + (b - a) * (k / n)
        try:
            sol = solve_ik(arm, tool_down_pose(p, waypoint.yaw_rad), knots[-1], ik_options)
        except IKError as e:
            raise e.with_step(f"{step} ({waypoint.label})") from None
        knots.append(sol.q)
    return np.array(knots)


def joint_paths(
    arm: ArmModel,
    waypoints: Sequence[Waypoint],
    start_m: Sequence[float],
    q_start: FloatArray,
    step: str,
    ik_options: IKOptions | None = None,
) -> list[FloatArray]:
    """One knot array per waypoint, each starting where the previous one ended."""
    paths: list[FloatArray] = []
    q, p = np.asarray(q_start, dtype=float), start_m
    for wp in waypoints:
        path = joint_path(arm, p, wp, q, step, ik_options)
        paths.append(path)
        q, p = path[-1], wp.position_m
    return paths


def check_plan_reachable(
    arm: ArmModel,
    layout: BoardLayout,
    plan: Iterable[ActionLike],
    q_start: FloatArray,
    opt: MotionOptions | None = None,
    ik_options: IKOptions | None = None,
) -> None:
    """Solve IK along every path of the plan before anything moves; raise the first IKError."""
    q = np.asarray(q_start, dtype=float)
    p: Sequence[float] = arm.fk(q).translation
    for i, action in enumerate(plan):
        wps = action_waypoints(action, layout, opt)
        paths = joint_paths(arm, wps, p, q, step_label(i, action), ik_options)
        q, p = paths[-1][-1], wps[-1].position_m


def _spline_moments(knots: FloatArray) -> FloatArray:
    """Second derivatives d2q/ds2 at the knots of the natural cubic spline through ``knots``
    (n, nq), evenly spaced in s on [0, 1]; zeros for two knots (a straight line)."""
    n = knots.shape[0]
    moments = np.zeros_like(knots)
    if n < 3:
        return moments
    m = n - 1
    # M[i-1] + 4 M[i] + M[i+1] = 6 m^2 (y[i+1] - 2 y[i] + y[i-1]), M[0] = M[m] = 0.
    rhs = 6.0 * m * m * (knots[2:] - 2.0 * knots[1:-1] + knots[:-2])
    k = n - 2
    system = 4.0 * np.eye(k) + np.eye(k, k=1) + np.eye(k, k=-1)
    moments[1:-1] = np.linalg.solve(system, rhs)
    return moments


def _spline_eval(
    knots: FloatArray, moments: FloatArray, s: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """q(s), dq/ds and d2q/ds2, each (len(s), nq), of the spline through ``knots``."""
    m = knots.shape[0] - 1
    h = 1.0 / m
    idx = np.minimum((s * m).astype(int), m - 1)
    u = (s * m - idx)[:, None]
    w = 1.0 - u
    y0, y1 = knots[idx], knots[idx + 1]
    m0, m1 = moments[idx], moments[idx + 1]
    q = w * y0 + u * y1 + (h * h / 6.0) * ((w**3 - w) * m0 + (u**3 - u) * m1)
    dq = (y1 - y0) / h + (h / 6.0) * ((1.0 - 3.0 * w * w) * m0 + (3.0 * u * u - 1.0) * m1)
    ddq = w * m0 + u * m1
    return q, dq, ddq


def _quintic(tau: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """s(tau), ds/dtau, d2s/dtau2 of the rest-to-rest quintic."""
    s = tau**3 * (10 - 15 * tau + 6 * tau**2)
    ds = 30 * tau**2 * (1 - tau) ** 2
    dds = 60 * tau * (1 - tau) * (1 - 2 * tau)
    return s, ds, dds


_LIMIT_SAMPLES = 400  # tau samples for the exact peak speed and acceleration of a segment
_LIMIT_MARGIN = 1.005  # the samples may miss a peak by a hair


@dataclass(frozen=True)
class Segment:
    """A rest-to-rest move through joint knots, quintic in time along the path.

    The path q(s), s in [0, 1], is the natural cubic spline through the knots (evenly spaced
    in s), so joint velocity and acceleration are continuous even where a straight tool line
    bends the joint path (a piecewise-linear path jumps in velocity at every knot). With
    s(tau), tau = t / T, quintic: qd = q'(s) s'(tau) / T and
    qdd = (q''(s) s'(tau)^2 + q'(s) s''(tau)) / T^2, so the duration T is the smallest that
    keeps the sampled peaks of both within the velocity and acceleration limits.
    """

    knots: FloatArray  # (n, nq) [rad], at evenly spaced s
    duration_s: float
    moments: FloatArray  # (n, nq) d2q/ds2 at the knots

    @classmethod
    def plan(cls, knots: FloatArray, limits: JointLimits) -> Segment:
        k = np.array(knots, dtype=float)
        if k.ndim != 2 or k.shape[0] < 2:
            raise ValueError("a segment needs at least two knots")
        moments = _spline_moments(k)
        tau = np.linspace(0.0, 1.0, _LIMIT_SAMPLES + 1)
        s, ds, dds = _quintic(tau)
        _, dq, ddq = _spline_eval(k, moments, s)
        speed = np.abs(dq * ds[:, None]).max(axis=0)  # peak |qd| * T
        accel = np.abs(ddq * (ds * ds)[:, None] + dq * dds[:, None]).max(axis=0)  # * T^2
        v = np.asarray(limits.velocity_rad_s)
        a = np.asarray(limits.acceleration_rad_s2)
        t_vel = _LIMIT_MARGIN * speed / v
        t_acc = np.sqrt(_LIMIT_MARGIN * accel / a)
        duration = max(MIN_SEGMENT_S, float(np.max(np.maximum(t_vel, t_acc))))
        return cls(k, duration, moments)

    @classmethod
    def between(cls, q_start: FloatArray, q_end: FloatArray, limits: JointLimits) -> Segment:
        return cls.plan(np.array([q_start, q_end], dtype=float), limits)

    def sample_all(self, t_s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Position [rad], velocity [rad/s] and acceleration [rad/s2] at times ``t_s``, each
        (len(t_s), nq)."""
        big_t = self.duration_s
        tau = np.clip(np.asarray(t_s, dtype=float) / big_t, 0.0, 1.0)
        s, ds, dds = _quintic(tau)
        q, dq, ddq = _spline_eval(self.knots, self.moments, s)
        sd, sdd = (ds / big_t)[:, None], (dds / (big_t * big_t))[:, None]
        return q, dq * sd, ddq * sd * sd + dq * sdd

    def sample(self, t_s: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Position [rad] and velocity [rad/s] at times ``t_s``, each (len(t_s), nq)."""
        q, qd, _ = self.sample_all(t_s)
        return q, qd
