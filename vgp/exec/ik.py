"""Inverse kinematics of the tool pose: damped least squares on Pinocchio, with restarts.

IK is local (NOTES.md: 57 of 100 reachable poses from one seed), so :func:`solve_ik` tries the
current configuration first (the warm start that keeps it fast and the motion short), then a few
fixed elbow-up seeds turned towards the target. A solution must also be a usable posture (elbow
up, wrist above the table) because the simulated arm does not collide with itself or the table.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from vgp.errors import VgpError
from vgp.exec.robot import ArmModel, FloatArray

# Tool pointing down, tool x along world x: a half turn about world x.
TOOL_DOWN = np.diag([1.0, -1.0, -1.0])

# Elbow-up, wrist-down postures of the UR5e for a tool-down pose in front of the base, found by
# solving from random seeds and keeping the elbow-up family; joint 0 is replaced by the target's
# azimuth plus the offset. [rad]
ELBOW_UP_SEEDS: tuple[tuple[float, ...], ...] = (
    (-0.3, -1.31, 2.28, -2.54, -np.pi / 2, 0.0),
    (-0.3, -1.0, 1.6, -2.17, -np.pi / 2, 0.0),
    (-0.3, -1.7, 2.6, -2.47, -np.pi / 2, np.pi / 2),
    (-0.3, -0.97, 1.71, 0.83, np.pi / 2, 0.0),
)


def tool_down_pose(position_m: Sequence[float], yaw_rad: float = 0.0) -> pin.SE3:
    """World pose of the tool pointing straight down at ``position_m``, turned by ``yaw_rad``."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    rot_z = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return pin.SE3(rot_z @ TOOL_DOWN, np.asarray(position_m, dtype=float))


@dataclass(frozen=True)
class IKOptions:
    max_iterations: int = 60  # per seed
    tol_position_m: float = 1e-5
    tol_rotation_rad: float = 1e-4
    damping: float = 1e-6  # lambda^2 of the damped pseudo-inverse
    max_step_rad: float = 0.6  # per iteration and joint, so a far seed does not wrap around
    min_height_m: float = 0.02  # wrist and gripper frames above the table
    # Residual a caller may accept when every seed failed to converge (close, but not tight).
    accept_position_m: float = 1e-4
    accept_rotation_rad: float = 1e-3


@dataclass(frozen=True)
class IKSolution:
    q: FloatArray  # [rad], JOINT_NAMES order
    residual_position_m: float
    residual_rotation_rad: float
    iterations: int  # summed over the seeds tried
    seed_index: int  # into seeds_for(): 0 is the warm start when one was given


class IKError(VgpError):
    """No usable joint configuration reaches the target; carries the target and best residual."""

    def __init__(
        self,
        target: pin.SE3,
        residual_position_m: float,
        residual_rotation_rad: float,
        reason: str = "no converged seed",
        step: str | None = None,
    ) -> None:
        self.target = target
        self.residual_position_m = residual_position_m
        self.residual_rotation_rad = residual_rotation_rad
        self.reason = reason
        self.step = step
        super().__init__(self.describe())

    def describe(self) -> str:
        x, y, z = (1000 * float(v) for v in self.target.translation)
        where = f"step {self.step}: " if self.step else ""
        return (
            f"{where}IK failed for tool target ({x:.1f}, {y:.1f}, {z:.1f}) mm: {self.reason}; "
            f"best residual {1000 * self.residual_position_m:.2f} mm, "
            f"{math.degrees(self.residual_rotation_rad):.2f} deg"
        )

    def with_step(self, step: str) -> IKError:
        return IKError(
            self.target, self.residual_position_m, self.residual_rotation_rad, self.reason, step
        )


def _dls(
    arm: ArmModel, target_pin: pin.SE3, q0: FloatArray, opt: IKOptions
) -> tuple[FloatArray, float, float, int]:
    """One damped-least-squares descent from ``q0``; target in Pinocchio's base frame.

    The error is (position, world-frame rotation vector) with the LOCAL_WORLD_ALIGNED Jacobian,
    which avoids the Jlog6 product and converges in a handful of steps from a warm start.
    """
    model, data, fid = arm.model, arm.data, arm.tcp_id
    p_goal, r_goal = target_pin.translation, target_pin.rotation
    # Called for every knot of every path (~70 a board pick-and-place, 2-3 iterations each):
    # plain ufuncs and dot products instead of np.clip and np.linalg.norm, whose Python
    # wrappers cost more than the 6x6 arithmetic.
    lower, upper, step = arm.lower, arm.upper, opt.max_step_rad
    q = np.minimum(np.maximum(q0, lower), upper)
    err = np.zeros(6)
    eye = opt.damping * np.eye(6)
    for it in range(opt.max_iterations + 1):
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacement(model, data, fid)
        oMf = data.oMf[fid]
        err[:3] = p_goal - oMf.translation
        err[3:] = pin.log3(r_goal @ oMf.rotation.T)
        e_pos = math.sqrt(float(err[:3] @ err[:3]))
        e_rot = math.sqrt(float(err[3:] @ err[3:]))
        converged = e_pos < opt.tol_position_m and e_rot < opt.tol_rotation_rad
        if converged or it == opt.max_iterations:
            return q, e_pos, e_rot, it
        jac = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        dq = jac.T @ np.linalg.solve(jac @ jac.T + eye, err)
        dq = np.minimum(np.maximum(dq, -step), step)
        q = np.minimum(np.maximum(q + dq, lower), upper)
    raise AssertionError("unreachable")  # pragma: no cover


def _wrap_towards(
    q: FloatArray, ref: FloatArray, lower: FloatArray, upper: FloatArray
) -> FloatArray:
    """Shift joints by whole turns towards ``ref`` (same pose, shorter motion), within limits."""
    turns = np.round((ref - q) / (2 * np.pi))
    shifted = q + 2 * np.pi * turns
    ok = (shifted >= lower) & (shifted <= upper)
    return np.where(ok, shifted, q)


def seeds_for(arm: ArmModel, target: pin.SE3,
              q_current: FloatArray | None) -> Iterator[FloatArray]:
    """Warm start first, then the elbow-up seeds turned towards the target's azimuth (made
    only when asked for: the warm start nearly always converges)."""
    if q_current is not None:
        yield np.asarray(q_current, dtype=float)
    base_target = arm.world_to_base.actInv(target).translation
    azimuth = math.atan2(float(base_target[1]), float(base_target[0]))
    for s in ELBOW_UP_SEEDS:
        seed = np.array(s, dtype=float)
        seed[0] += azimuth
        yield seed


def solve_ik(
    arm: ArmModel,
    target: pin.SE3,
    q_current: FloatArray | None = None,
    options: IKOptions | None = None,
) -> IKSolution:
    """Joint configuration putting the tool at ``target`` (world frame); raises :class:`IKError`.

    The returned configuration is wrapped by whole turns towards ``q_current`` so the motion to
    it is as short as the joint limits allow.
    """
    opt = options or IKOptions()
    target_pin = arm.pin_to_world * target
    best: tuple[float, float] = (math.inf, math.inf)
    reason = "no seed converged"
    fallback: IKSolution | None = None
    total_it = 0
    for k, seed in enumerate(seeds_for(arm, target, q_current)):
        q, e_pos, e_rot, it = _dls(arm, target_pin, seed, opt)
        total_it += it
        if e_pos + e_rot < sum(best):
            best = (e_pos, e_rot)
        if e_pos > opt.accept_position_m or e_rot > opt.accept_rotation_rad:
            continue
        if q_current is not None:
            q = _wrap_towards(q, np.asarray(q_current, dtype=float), arm.lower, arm.upper)
        problem = arm.posture_problem(q, opt.min_height_m)
        if problem is not None:
            reason = f"converged only to unusable postures ({problem})"
            continue
        sol = IKSolution(q, e_pos, e_rot, total_it, k)
        if e_pos < opt.tol_position_m and e_rot < opt.tol_rotation_rad:
            return sol
        fallback = fallback or sol
    if fallback is not None:
        return IKSolution(
            fallback.q,
            fallback.residual_position_m,
            fallback.residual_rotation_rad,
            total_it,
            fallback.seed_index,
        )
    raise IKError(target, best[0], best[1], reason)
