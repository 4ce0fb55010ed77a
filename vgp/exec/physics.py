"""The simulated arm cell without any domain: physics loop, servos, vacuum, drift, rendering.

Both domains' simulations (:mod:`vgp.exec.sim` for mixed pieces, :mod:`vgp.exec.port_sim` for
the port) derive from :class:`ArmSimulation`; they add what a plan step means and how the
symbolic state is read back. Motion runs waypoints -> IK knots along straight tool lines (all
solved before the step moves) -> a cubic spline through the knots, quintic in time within the
joint velocity and acceleration limits -> position servos (gravity-compensated bodies,
velocity feed-forward for the joint damping).
The vacuum is a weld equality switched on with its relative pose set to the current one, so the
grasped body does not jump (NOTES.md: 6.4 cm otherwise).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: headless rendering

import copy
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Protocol

import mujoco
import numpy as np

from vgp.errors import VgpError
from vgp.exec.ik import IKOptions, solve_ik, tool_down_pose
from vgp.exec.motion import MotionOptions, Segment, Waypoint, joint_paths
from vgp.exec.robot import (
    ARM_CONTACTS_SENSOR,
    BASE_BODY,
    GRIPPER_BODY,
    JOINT_NAMES,
    TCP_FRAME,
    TOOL_LENGTH_M,
    ArmModel,
    FloatArray,
    JointLimits,
    contacts_sensor,
    se3_from_pos_quat,
)

ARM_GEOM_GROUP = 1  # arm.xml puts every arm geom in group 1
_CHECK_EVERY = 50  # physics steps between stability checks
SERVO_TORQUE_SHARE = 0.8  # of a joint's torque limit that damping may take at full speed
PROBE_CLEARANCE_M = 0.003  # a planned path must keep the arm this far from what it may not touch


class RenderError(VgpError):
    """An image that cannot be rendered: no OpenGL context for offscreen rendering (usually
    MUJOCO_GL set too late), an image larger than the scene's offscreen buffer, no such
    camera."""


@dataclass(frozen=True)
class SimOptions:
    motion: MotionOptions = field(default_factory=MotionOptions)
    ik: IKOptions = field(default_factory=IKOptions)
    settle_timeout_s: float = 0.5  # after a segment, wait at most this for the servos
    settle_tol_rad: float = 5e-4
    tcp_tol_m: float = 0.003  # true tool position vs the step's last waypoint
    place_tol_m: float = 0.006  # placed body's centre vs its target
    misplaced_fraction: float = 0.2  # world_state: off-centre by more than this x cell size
    suction_reach_m: float = 0.004  # cup-to-top gap the vacuum still seals
    grasp_dwell_s: float = 0.1  # vacuum builds up before the lift
    release_dwell_s: float = 0.2  # body settles before the lift
    # time.monotonic() after which no further step starts (the command's --time-limit)
    deadline: float | None = None


class Failure(Enum):
    """Why a step did not do what the plan expected (a step may have several)."""

    NOTHING_TO_PICK = "nothing-to-pick"  # nothing under the cup
    WRONG_BLOCK = "wrong-block"  # picked a block (or container) with another label
    ALREADY_HOLDING = "already-holding"
    NOTHING_HELD = "nothing-held"  # place without a block
    DROPPED = "dropped"  # lost during a transfer
    OFF_TARGET = "off-target"  # tool or placed body out of tolerance
    UNSTABLE = "unstable"  # MuJoCo diverged; later steps do not run
    UNREACHABLE = "unreachable"  # IK failed at run time (after drift or events)
    BLOCKED = "blocked"  # another body stands in the way down (port: a covered container)
    CONTACT = "contact"  # the arm or the carried body touched something it should not
    UNSAFE = "unsafe"  # refused before moving: the planned path would hit a neighbour


@dataclass(frozen=True)
class Contact:
    """An unintended contact during a step: the arm (a link) or the carried body touching
    another body than the one being picked or the carried body's support."""

    body: str  # the arm's link or the carried body (MuJoCo body name)
    other: str  # the body touched (a world geom's own name: the floor, the hull)
    depth_mm: float  # deepest penetration seen
    force_n: float  # largest normal force seen
    first_s: float  # simulated time of the first touch
    duration_s: float  # from the first to the last physics step it was seen

    def describe(self) -> str:
        return (f"{self.body} touched {self.other} ({self.depth_mm:.1f} mm deep, "
                f"{self.force_n:.1f} N, {1000 * self.duration_s:.0f} ms)")


@dataclass(frozen=True)
class StepResult:
    """What happened when one plan step ran."""

    index: int
    action: str  # IPC form, e.g. "(pick a c-0-1)"
    ok: bool
    message: str
    travel_mm: float  # measured path length of the tool centre point
    duration_s: float  # simulated time
    wall_s: float
    tcp_error_mm: float  # true tool position vs the step's last waypoint
    failures: tuple[Failure, ...] = ()  # empty when ok
    contacts: tuple[Contact, ...] = ()  # unintended contacts, one per pair of bodies


class Graspable(Protocol):
    """A free body the vacuum can hold (a lettered block, a container)."""

    @property
    def name(self) -> str: ...  # MuJoCo body name

    @property
    def label(self) -> str: ...  # what the plan calls it (letter, container name)

    @property
    def weld(self) -> str: ...  # equality that grasps it

    @property
    def half_m(self) -> tuple[float, float, float]: ...  # box half extents


@dataclass
class Held:
    body: Graspable
    eq_id: int


FrameHook = Callable[[], None]


class ArmSimulation:
    """One MuJoCo world with the arm and free graspable boxes; motion, vacuum and rendering."""

    def __init__(
        self,
        model: mujoco.MjModel,
        bodies: Sequence[Graspable],
        home_m: tuple[float, float, float],
        options: SimOptions | None = None,
    ) -> None:
        self.options = options or SimOptions()
        self.model = model
        self.data = mujoco.MjData(model)
        self.bodies: tuple[Graspable, ...] = tuple(bodies)
        m = model
        self._qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in JOINT_NAMES])
        self._vadr = np.array([m.jnt_dofadr[m.joint(n).id] for n in JOINT_NAMES])
        self._act = np.array([m.actuator(n.removesuffix("_joint")).id for n in JOINT_NAMES])
        # ctrl = q_ref + (damping / kp) * qd_ref cancels the servo's steady lag from damping.
        kp = m.actuator_gainprm[self._act, 0]
        self._feedforward_s = m.dof_damping[self._vadr] / kp
        self._tcp = m.site(TCP_FRAME).id
        self._gripper = m.body(GRIPPER_BODY).id
        self._body_id = {b.name: m.body(b.name).id for b in self.bodies}
        self._body_qadr = {b.name: int(m.jnt_qposadr[m.body_jntadr[m.body(b.name).id]])
                           for b in self.bodies}
        self._body_vadr = {b.name: int(m.jnt_dofadr[m.body_jntadr[m.body(b.name).id]])
                           for b in self.bodies}
        self._eq = {b.name: m.equality(b.weld).id for b in self.bodies}
        # Contact watch: the arm's bodies (the tree under the base) and, while held, the
        # carried body are watched; a contact of theirs with anything else but the step's
        # target (the arm) or the carried body's support is a Contact of the step.
        base_id = m.body(BASE_BODY).id
        self._arm_body = np.array([self._in_subtree(i, base_id) for i in range(m.nbody)])
        self._geom_body = np.array(m.geom_bodyid)
        self._target: int | None = None  # body the step picks or places
        self._support: frozenset[int] = frozenset()  # what the carried body stood on
        self._destination: frozenset[int] = frozenset()  # what it is being lowered onto
        self._contacts: dict[tuple[int, int], list[float]] = {}  # (watched, other) body/geom
        self._force = np.zeros(6)
        # Contact-count sensors (vgp.exec.robot.add_contact_sensors): -1 when a scene has none,
        # and then every step with a contact is scanned.
        self._sensor_adr = {name: self._sensor(contacts_sensor(name)) for name in self._body_id}
        self._arm_sensor = self._sensor(ARM_CONTACTS_SENSOR)
        # The path probe: a model copy whose arm geoms report contacts PROBE_CLEARANCE_M early.
        self._probe_model = copy.copy(m)
        arm_geoms = self._arm_body[self._geom_body]
        self._probe_model.geom_margin[arm_geoms] = PROBE_CLEARANCE_M
        self._probe = mujoco.MjData(self._probe_model)
        mujoco.mj_kinematics(m, self.data)
        base = m.body(BASE_BODY).id
        self.arm = ArmModel(world_to_base=se3_from_pos_quat(self.data.xpos[base],
                                                            self.data.xquat[base]),
                            tool_extension_m=float(m.site_pos[self._tcp][2]) - TOOL_LENGTH_M)
        self.limits: JointLimits = self._servo_limits()
        self.drift_rate_rad_s = np.zeros(len(JOINT_NAMES))  # joint-offset drift, see set_drift
        self.held: Held | None = None
        self._update_watch()
        self.diverged: str | None = None
        self._pending_vacuum_loss: float | None = None
        self._mj_warnings: list[str] = []
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}
        self._frame_hook: FrameHook | None = None
        self._frame_period_s = math.inf
        self._next_frame_s = math.inf
        self._home(home_m)

    def _sensor(self, name: str) -> int:
        sid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SENSOR, name)
        return int(self.model.sensor_adr[sid]) if sid >= 0 else -1

    def _in_subtree(self, body: int, root: int) -> bool:
        while body > 0:
            if body == root:
                return True
            body = int(self.model.body_parentid[body])
        return False

    def _servo_limits(self) -> JointLimits:
        """The motion options' limits, each joint's speed capped where its servo's torque
        limit would go on the joint damping alone: the elbow's 150 N m meet 200 N m s/rad at
        0.75 rad/s, and a faster reference saturated it, 35 mm off a straight descent."""
        m, mo = self.model, self.options.motion
        base = self.arm.limits(mo.velocity_rad_s, mo.acceleration_rad_s2)
        damping = m.dof_damping[self._vadr]
        torque = np.where(m.actuator_forcelimited[self._act] > 0,
                          np.abs(m.actuator_forcerange[self._act]).min(axis=1), np.inf)
        cap = np.where(damping > 0, SERVO_TORQUE_SHARE * torque / np.maximum(damping, 1e-12),
                       np.inf)
        velocity = tuple(float(min(v, c)) for v, c in zip(base.velocity_rad_s, cap, strict=True))
        return JointLimits(base.lower_rad, base.upper_rad, velocity, base.acceleration_rad_s2)

    # ----------------------------------------------------------------- state and kinematics

    def _home(self, position_m: tuple[float, float, float]) -> None:
        """Put the arm at rest with the tool down at ``position_m`` (no motion: initial state)."""
        pose = tool_down_pose(position_m, self.options.motion.yaw_rad)
        q = solve_ik(self.arm, pose, None, self.options.ik).q
        self.data.qpos[self._qadr] = q
        self.data.ctrl[self._act] = q
        mujoco.mj_forward(self.model, self.data)

    def joint_offset(self) -> FloatArray:
        """True joint angle minus what the encoders report [rad] (drift, grows with time)."""
        return np.asarray(self.drift_rate_rad_s * self.data.time, dtype=float)

    def measured_q(self) -> FloatArray:
        """Joint angles as the controller sees them (encoders, drift included) [rad]."""
        return np.asarray(self.data.qpos[self._qadr] - self.joint_offset(), dtype=float)

    def step_result(
        self, index: int, label: str, problems: Sequence[tuple[Failure, str]],
        travel_m: Sequence[float], sim0: float, wall0: float,
        target: Sequence[float] | None,
    ) -> StepResult:
        """A step's result: ok when nothing went wrong, tool error against ``target``."""
        err = (float(np.linalg.norm(self.tcp_position() - np.asarray(target)))
               if target is not None else 0.0)
        contacts = self.step_contacts() if not self.diverged else ()  # NaN after divergence
        if contacts:
            problems = [*problems, (Failure.CONTACT, "; ".join(c.describe() for c in contacts))]
        return StepResult(
            index, label, not problems, "; ".join(m for _, m in problems) or "ok",
            1000 * float(sum(travel_m)), self.data.time - sim0, time.perf_counter() - wall0,
            1000 * err, tuple(f for f, _ in problems), contacts,
        )

    # ------------------------------------------------------------------------ contact watch

    def begin_step(self, target: str | None) -> None:
        """A step starts: forget earlier contacts; the arm may touch ``target`` (the body it
        picks or places) and the body it holds."""
        self._contacts.clear()
        self._target = self._body_id[target] if target is not None else None
        self._destination = frozenset()
        self._update_watch()

    def allow_destination(self, support: frozenset[int]) -> None:
        """The carried body may also touch ``support``: what it is being lowered onto."""
        self._destination = support
        self._update_watch()

    def _body_label(self, body: int, geom: int) -> str:
        """A body's name; for the world body the geom's own name (floor, deck, hull)."""
        m = self.model
        if body == 0:
            return m.geom(geom).name or f"world geom {geom}"
        return str(m.body(body).name)

    def step_contacts(self) -> tuple[Contact, ...]:
        """The unintended contacts since :meth:`begin_step`, deepest first."""
        out = []
        for (a, gb), (first, last, depth, force) in self._contacts.items():
            body_b = int(self._geom_body[gb])
            out.append(Contact(str(self.model.body(a).name), self._body_label(body_b, gb),
                               1000 * depth, force, first, last - first))
        return tuple(sorted(out, key=lambda c: (-c.depth_mm, c.body, c.other)))

    def _update_watch(self) -> None:
        """Which bodies are watched, and what each may touch (the arm: itself, the held body
        and the step's target; the carried body: the arm and its support)."""
        held = self._body_id[self.held.body.name] if self.held is not None else None
        self._watched = self._arm_body.copy()
        self._ok_arm = self._arm_body.copy()
        self._ok_held = self._arm_body.copy()
        for b in (held, self._target):
            if b is not None:
                self._ok_arm[b] = True
        if held is not None:
            self._watched[held] = True
            self._ok_held[list(self._support | self._destination)] = True
        self._held_id = -1 if held is None else held
        # Sensor addresses read each step: the arm's and the held body's contact counts.
        adr = [self._arm_sensor] + ([self._sensor_adr[self.held.body.name]]
                                    if self.held is not None else [])
        self._watch_adr = None if min(adr) < 0 else adr

    def _watch_contacts(self) -> None:
        """Record the contacts of watched bodies that are not allowed (every physics step with
        a contact of theirs: a link can pass through a box between two looks); vectorised,
        since most such steps have only allowed contacts (the cup on its target)."""
        d = self.data
        geoms = d.contact.geom
        b = self._geom_body[geoms]
        arm, held = self._arm_body[b], b == self._held_id
        bad0 = (arm[:, 0] & ~self._ok_arm[b[:, 1]]) | (held[:, 0] & ~self._ok_held[b[:, 1]])
        bad1 = (arm[:, 1] & ~self._ok_arm[b[:, 0]]) | (held[:, 1] & ~self._ok_held[b[:, 0]])
        for i in np.flatnonzero(bad0 | bad1):
            swap = not bad0[i]
            watched, other_geom = int(b[i, 1 if swap else 0]), int(geoms[i, 0 if swap else 1])
            mujoco.mj_contactForce(self.model, d, int(i), self._force)
            depth = max(0.0, -float(d.contact.dist[i]))
            rec = self._contacts.get((watched, other_geom))
            if rec is None:
                self._contacts[(watched, other_geom)] = [d.time, d.time, depth,
                                                         float(self._force[0])]
            else:
                rec[1] = d.time
                rec[2] = max(rec[2], depth)
                rec[3] = max(rec[3], float(self._force[0]))

    def _carry_mode(self, name: str, held: bool) -> None:
        """A held body stops colliding with the arm (contype 4 meets neither side's
        conaffinity) but still collides with the scene: the weld holds it, and the cup's
        contact with it, allowed anyway, would only cost a contact scan at every step."""
        m, b = self.model, self._body_id[name]
        start, n = int(m.body_geomadr[b]), int(m.body_geomnum[b])
        m.geom_contype[start : start + n] = 4 if held else 1

    def path_clash(self, waypoints: Sequence[Waypoint], paths: Sequence[FloatArray]) -> str:
        """Where the planned joint ``paths`` (one per waypoint) would bring an arm link within
        ``PROBE_CLEARANCE_M`` of a body it may not touch (the scene as it is now, the arm's
        knots posed kinematically on a model copy), as a message; empty when clear."""
        pm, pd, d = self._probe_model, self._probe, self.data
        pd.qpos[:] = d.qpos
        offset = self.joint_offset()
        for wp, path in zip(waypoints, paths, strict=True):
            for q in path[1:]:
                pd.qpos[self._qadr] = q + offset
                mujoco.mj_kinematics(pm, pd)
                mujoco.mj_collision(pm, pd)
                if not pd.ncon:
                    continue
                geoms = pd.contact.geom
                b = self._geom_body[geoms]
                arm = self._arm_body[b]
                bad = np.flatnonzero((arm[:, 0] & ~self._ok_arm[b[:, 1]])
                                     | (arm[:, 1] & ~self._ok_arm[b[:, 0]]))
                if bad.size:
                    i = int(bad[np.argmin(pd.contact.dist[bad])])
                    (g1, g2), (b1, b2) = geoms[i], b[i]
                    if not arm[i, 0]:
                        g1, g2, b1, b2 = g2, g1, b2, b1
                    gap = 1000 * float(pd.contact.dist[i])
                    how = f"{-gap:.1f} mm into" if gap < 0 else f"within {gap:.1f} mm of"
                    return (f"{wp.label}: {self.model.body(int(b1)).name} would pass "
                            f"{how} {self._body_label(int(b2), int(g2))} (clearance "
                            f"{1000 * PROBE_CLEARANCE_M:.0f} mm)")
        return ""

    def _support_of(self, body: Graspable) -> frozenset[int]:
        """What ``body`` stands on (see :meth:`support_at`)."""
        return self.support_at(self.body_position(body.name).tolist(), body.half_m, body.name)

    def support_at(
        self, centre: Sequence[float], half: Sequence[float], exclude: str
    ) -> frozenset[int]:
        """What a box of ``half`` extents centred at ``centre`` stands on: the bodies (but
        ``exclude``) whose top meets its bottom under it, or the world (floor, board, deck)
        when none does."""
        p = [float(v) for v in centre]
        hx, hy, hz = (float(v) for v in half)
        under = set()
        for other in self.bodies:
            if other.name == exclude:
                continue
            q = self.body_position(other.name)
            gx, gy, gz = other.half_m
            if (abs(q[0] - p[0]) < hx + gx and abs(q[1] - p[1]) < hy + gy
                    and abs((q[2] + gz) - (p[2] - hz)) < 0.005):
                under.add(self._body_id[other.name])
        return frozenset(under) if under else frozenset({0})

    def tcp_position(self) -> FloatArray:
        return np.array(self.data.site_xpos[self._tcp])

    def body_position(self, name: str) -> FloatArray:
        """Body centre [m], from qpos (sleeping bodies' xpos may be stale)."""
        adr = self._body_qadr[name]
        return np.array(self.data.qpos[adr : adr + 3])

    def body_quat(self, name: str) -> FloatArray:
        adr = self._body_qadr[name]
        return np.array(self.data.qpos[adr + 3 : adr + 7])

    def body_poses(self) -> dict[str, tuple[float, ...]]:
        """Every graspable body's pose, name -> (x, y, z [m], qw, qx, qy, qz), from qpos: the
        exact final poses that the same seed must reproduce."""
        return {b.name: tuple(float(v) for v in (*self.body_position(b.name),
                                                 *self.body_quat(b.name)))
                for b in self.bodies}

    def body_tilt_rad(self, name: str) -> float:
        """Angle between the body's z axis and the world's (a toppled box is ~90 deg)."""
        w, x, y, z = (float(v) for v in self.body_quat(name))
        n = w * w + x * x + y * y + z * z
        cos_tilt = (w * w - x * x - y * y + z * z) / n if n > 0 else 1.0
        return math.acos(max(-1.0, min(1.0, cos_tilt)))

    def plan_paths(self, waypoints: Sequence[Waypoint], label: str) -> list[FloatArray]:
        """Joint knots along straight tool lines through ``waypoints``, from where the
        controller believes the tool is; raises IKError before any motion."""
        q = self.measured_q()
        return joint_paths(self.arm, waypoints, self.arm.fk(q).translation, q, label,
                           self.options.ik)

    # ----------------------------------------------------------------------- physics loop

    def set_frame_hook(self, hook: FrameHook | None, period_s: float = 0.05) -> None:
        """Call ``hook`` every ``period_s`` of simulated time during motion (video frames)."""
        if hook is not None and period_s <= 0:
            raise ValueError("the frame period must be positive")
        self._frame_hook = hook
        self._frame_period_s = period_s if hook is not None else math.inf
        self._next_frame_s = self.data.time if hook is not None else math.inf

    def _run_rows(self, ctrl: FloatArray, travel: list[float]) -> None:
        """Step physics once per row of joint references; accumulate the tool's path length.

        Stability is checked every ``_CHECK_EVERY`` steps so a diverged run stops early.
        """
        m, d, act, tcp = self.model, self.data, self._act, self._tcp
        # MjData's arrays are views of its buffers: fetched once, not per physics step (the
        # attribute lookups were a quarter of the loop's cost besides mj_step).
        d_ctrl, d_xpos, sensors = d.ctrl, d.site_xpos, d.sensordata
        watch = self._watch_adr  # changes only between calls (grasp, release)
        step = mujoco.mj_step
        n = ctrl.shape[0]
        path = np.empty((n + 1, 3))
        path[0] = d_xpos[tcp]
        done = 0
        hook = self._frame_hook
        # MuJoCo's warnings (instability) become the step's message instead of stderr and a
        # MUJOCO_LOG.TXT in the working directory; the previous handler is restored.
        previous = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(self._mj_warnings.append)
        try:
            for start in range(0, n, _CHECK_EVERY):
                for k in range(start, min(n, start + _CHECK_EVERY)):
                    d_ctrl[act] = ctrl[k]
                    step(m, d)
                    # The contact-count sensors say whether a watched body touches anything;
                    # usually it is only boxes on boxes, and the scan is skipped.
                    if d.ncon and (watch is None or any(sensors[a] for a in watch)):
                        self._watch_contacts()
                    path[k + 1] = d_xpos[tcp]
                    if hook is not None and d.time >= self._next_frame_s - 1e-9:
                        self._next_frame_s += self._frame_period_s
                        hook()
                done = min(n, start + _CHECK_EVERY)
                self._check_stable()
                if self.diverged:
                    break
        finally:
            mujoco.set_mju_user_warning(previous)
        steps = np.linalg.norm(np.diff(path[: done + 1], axis=0), axis=1)
        travel.append(float(steps[np.isfinite(steps)].sum()))

    def _check_stable(self) -> None:
        d = self.data
        bad = [w for w in (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQVEL,
                           mujoco.mjtWarning.mjWARN_BADQPOS) if d.warning[w].number > 0]
        if self.diverged is None and (bad or not np.isfinite(d.qpos).all()):
            names = ", ".join(w.name for w in bad) or "non-finite state"
            first = f": {self._mj_warnings[0].strip()}" if self._mj_warnings else ""
            self.diverged = f"simulation unstable at t={d.time:.3f} s ({names}){first}"

    def _hold(self, q_goal: FloatArray, seconds: float, travel: list[float]) -> None:
        n = max(1, round(seconds / self.model.opt.timestep))
        t = self.data.time + self.model.opt.timestep * np.arange(1, n + 1)
        self._run_rows(q_goal[None, :] + self.drift_rate_rad_s[None, :] * t[:, None], travel)

    def _move(self, knots: FloatArray, travel: list[float], transfer: bool = True) -> None:
        """Track a segment through ``knots`` (the first replaced by the measured joints), then
        let the servos settle on the last. A scheduled vacuum loss strikes only in a loaded
        ``transfer`` (not in a lift or a descent)."""
        path = np.array(knots, dtype=float)
        path[0] = self.measured_q()
        q_goal = path[-1]
        seg = Segment.plan(path, self.limits)
        dt = self.model.opt.timestep
        n = max(1, math.ceil(seg.duration_s / dt))
        t_rel = dt * np.arange(1, n + 1)
        q_ref, qd_ref = seg.sample(t_rel)
        t_abs = self.data.time + t_rel
        ctrl = q_ref + self._feedforward_s[None, :] * qd_ref
        ctrl += self.drift_rate_rad_s[None, :] * t_abs[:, None]
        vacuum_loss = self._pending_vacuum_loss
        if vacuum_loss is not None and self.held is not None and transfer:
            cut = max(1, min(n - 1, round(vacuum_loss * n)))
            self._run_rows(ctrl[:cut], travel)
            self._pending_vacuum_loss = None
            self._release()
            self._run_rows(ctrl[cut:], travel)
        else:
            self._run_rows(ctrl, travel)
        # Settle: hold the goal until the measured joints are within tolerance.
        steps = round(self.options.settle_timeout_s / dt)
        chunk = 10
        for _ in range(0, steps, chunk):
            if self.diverged:
                return
            err = np.abs(self.measured_q() - q_goal).max()
            if err < self.options.settle_tol_rad:
                return
            self._hold(q_goal, chunk * dt, travel)

    def settle(self, seconds: float = 0.3) -> None:
        """Let physics run with the arm holding still (after exogenous changes)."""
        self._hold(self.measured_q(), seconds, [])

    # ---------------------------------------------------------------------------- vacuum

    def body_under_cup(self) -> Graspable | None:
        """The body whose top face the cup touches (within reach and near its centre)."""
        tcp = self.tcp_position()
        best: tuple[float, Graspable] | None = None
        for b in self.bodies:
            hx, hy, hz = b.half_m
            p = self.body_position(b.name)
            dx, dy = abs(p[0] - tcp[0]), abs(p[1] - tcp[1])
            gap = tcp[2] - (p[2] + hz)
            lateral = math.hypot(dx, dy)
            near_centre = dx < 0.6 * min(hx, hy) and dy < 0.6 * min(hx, hy)
            if near_centre and -0.01 < gap < self.options.suction_reach_m and (
                best is None or lateral < best[0]
            ):
                best = (lateral, b)
        return None if best is None else best[1]

    def _grasp(self, body: Graspable) -> None:
        """Switch the body's weld on at the current relative pose (no jump)."""
        m, d = self.model, self.data
        mujoco.mj_kinematics(m, d)
        g, b = self._gripper, self._body_id[body.name]
        gripper_to_world = np.zeros(4)
        mujoco.mju_negQuat(gripper_to_world, d.xquat[g])
        rel_pos = np.zeros(3)
        mujoco.mju_rotVecQuat(rel_pos, d.xpos[b] - d.xpos[g], gripper_to_world)
        rel_quat = np.zeros(4)
        mujoco.mju_mulQuat(rel_quat, gripper_to_world, d.xquat[b])
        eq = self._eq[body.name]
        # Weld data: anchor (3, on body2), relpose of body2 in body1 (pos 3, quat 4), ...
        m.eq_data[eq, 0:3] = 0.0
        m.eq_data[eq, 3:6] = rel_pos
        m.eq_data[eq, 6:10] = rel_quat
        self._support = self._support_of(body)
        d.eq_active[eq] = 1
        self.held = Held(body, eq)
        self._carry_mode(body.name, True)
        self._update_watch()

    def _release(self) -> None:
        """Switch the vacuum off. The released body gets a small downward speed, well above
        MuJoCo's sleep tolerance: welded to an arm holding still, its tree has been slow long
        enough to fall asleep on the next step, in the air (measured: a container released
        3 mm above its stack floated there, rising 3 mm more at every regrasp, until the cup
        no longer found it, Caserta 5x4 step 51)."""
        if self.held is not None:
            name = self.held.body.name
            self.data.eq_active[self.held.eq_id] = 0
            self.held = None
            self._support = frozenset()
            self._carry_mode(name, False)
            self._update_watch()
            vz = self._body_vadr[name] + 2
            wake = -10.0 * float(self.model.opt.sleep_tolerance)
            self.data.qvel[vz] = min(float(self.data.qvel[vz]), wake)

    def held_body_attached(self) -> bool:
        """Whether the held body is still where the weld put it (not dropped)."""
        if self.held is None:
            return False
        p = self.body_position(self.held.body.name)
        return float(np.linalg.norm(p - self.tcp_position())) < 2 * self.held.body.half_m[2]

    def schedule_vacuum_loss(self, at_fraction: float) -> None:
        """Exogenous: the vacuum fails part-way (0..1) through the next loaded motion."""
        self._pending_vacuum_loss = float(np.clip(at_fraction, 0.0, 1.0))

    def cancel_vacuum_loss(self) -> None:
        self._pending_vacuum_loss = None

    def _try_grasp(
        self, want: str, where: str, travel: list[float], q: FloatArray
    ) -> list[tuple[Failure, str]]:
        """Switch the vacuum on at the end of a descent; what went wrong, if anything."""
        if self.held is not None:
            return [(Failure.ALREADY_HOLDING, f"gripper already holds {self.held.body.label}")]
        body = self.body_under_cup()
        if body is None:
            return [(Failure.NOTHING_TO_PICK, f"nothing under the suction cup at {where}")]
        self._grasp(body)
        self._hold(q, self.options.grasp_dwell_s, travel)
        if body.label.lower() != want.lower():
            return [(Failure.WRONG_BLOCK, f"picked {body.label} at {where}, expected {want}")]
        return []

    def _try_release(
        self, where: str, target_xy: tuple[float, float], travel: list[float], q: FloatArray
    ) -> list[tuple[Failure, str]]:
        """Switch the vacuum off at the end of a descent and check where the body came to rest."""
        if self.held is None:
            return [(Failure.NOTHING_HELD, f"nothing to place at {where}")]
        body = self.held.body
        self._release()
        self._hold(q, self.options.release_dwell_s, travel)
        p = self.body_position(body.name)
        off = math.hypot(float(p[0]) - target_xy[0], float(p[1]) - target_xy[1])
        if off > self.options.place_tol_m:
            return [(Failure.OFF_TARGET,
                     f"placed {body.label} {1000 * off:.1f} mm from the centre of {where}")]
        return []

    # ---------------------------------------------------------------- exogenous primitives

    def _set_body_pose(self, name: str, position_m: Sequence[float]) -> None:
        adr, vadr = self._body_qadr[name], self._body_vadr[name]
        self.data.qpos[adr : adr + 3] = tuple(float(v) for v in position_m)
        self.data.qpos[adr + 3 : adr + 7] = (1.0, 0.0, 0.0, 0.0)
        # A small downward velocity wakes the body's tree if it sleeps.
        self.data.qvel[vadr : vadr + 6] = (0.0, 0.0, -1e-3, 0.0, 0.0, 0.0)

    def _check_not_held(self, name: str) -> None:
        if self.held is not None and self.held.body.name == name:
            raise ValueError(f"{name} is in the gripper")

    def set_drift(self, rate_rad_s: FloatArray) -> None:
        """Joint-offset drift: encoders are off by ``rate * t`` [rad], growing with sim time."""
        rate = np.asarray(rate_rad_s, dtype=float)
        if rate.shape != (len(JOINT_NAMES),):
            raise ValueError(f"drift needs {len(JOINT_NAMES)} rates, got shape {rate.shape}")
        self.drift_rate_rad_s = rate.copy()

    # -------------------------------------------------------------------------- rendering

    def _renderer(self, width: int, height: int) -> mujoco.Renderer:
        key = (width, height)
        if key not in self._renderers:
            try:
                self._renderers[key] = mujoco.Renderer(self.model, height, width)
            except mujoco.FatalError as e:
                raise RenderError(
                    f"cannot create a {width}x{height} MuJoCo renderer ({e}). Headless "
                    "rendering needs MUJOCO_GL=egl in the environment before mujoco is first "
                    "imported: import vgp.exec before mujoco, or export MUJOCO_GL=egl "
                    f"(MUJOCO_GL is {os.environ.get('MUJOCO_GL')!r} now)"
                ) from None
        return self._renderers[key]

    def _camera_scene(self, renderer: mujoco.Renderer, camera: str, show_arm: bool) -> None:
        opt = mujoco.MjvOption()
        opt.geomgroup[ARM_GEOM_GROUP] = int(show_arm)
        mujoco.mj_forward(self.model, self.data)
        renderer.update_scene(self.data, camera=camera, scene_option=opt)

    def render(
        self, camera: str = "top", width: int = 480, height: int = 480, show_arm: bool = True
    ) -> np.ndarray:
        """RGB image (height, width, 3) uint8; ``show_arm=False`` hides the arm (vision)."""
        r = self._renderer(width, height)
        r.disable_depth_rendering()
        self._camera_scene(r, camera, show_arm)
        return np.asarray(r.render())

    def render_depth(
        self, camera: str = "top", width: int = 480, height: int = 480, show_arm: bool = True
    ) -> np.ndarray:
        """Depth image (height, width) float32 [m] along the camera axis."""
        r = self._renderer(width, height)
        r.enable_depth_rendering()
        self._camera_scene(r, camera, show_arm)
        depth = np.asarray(r.render())
        r.disable_depth_rendering()
        return depth

    def close(self) -> None:
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()
