"""The arm's kinematics in Pinocchio, loaded from the MJCF file that MuJoCo simulates.

One file serves both engines, so forward kinematics agree by construction; the one known gap is
the root body: ``pin.buildModelFromMJCF`` ignores a jointless root body's world pose (NOTES.md).
:class:`ArmModel` therefore takes MuJoCo's base pose as ``world_to_base`` and composes it with
Pinocchio's own base frame explicitly, so a scene may place the arm anywhere.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

ARM_XML = Path(__file__).with_name("assets") / "arm.xml"
JOINT_NAMES = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
BASE_BODY = "base"
TCP_FRAME = "tcp"  # site at the suction cup's face, +z out of the tool
GRIPPER_BODY = "gripper"
# Frames that must stay above the table (z = 0 at the base); the elbow must also stay above the
# shoulder ("elbow up"), since arm links do not collide with each other in simulation.
SHOULDER_FRAME = "upper_arm_link"
ELBOW_FRAME = "forearm_link"
WRIST_FRAMES = ("wrist_1_link", "wrist_2_link", "wrist_3_link", "gripper")

FloatArray = NDArray[np.float64]
TOOL_LENGTH_M = 0.1  # arm.xml: the gripper body's face to the tcp, before any lengthening
TOOL_STEM, TOOL_CUP = "tool_stem", "tool_cup"
ARM_CONTACTS_SENSOR = "contacts_arm"  # how many contacts the arm's links have


def lengthen_tool(spec: mujoco.MjSpec, extension_m: float) -> None:
    """Lengthen the suction tool's slim stem by ``extension_m``: the cup and the tcp move
    out along the tool axis, so the wide parts (the gripper's adapter, the wrist) stay above
    neighbouring stacks when the cup reaches down between them. :class:`ArmModel` reads the
    extension back from a compiled model (``extension_m`` argument)."""
    if extension_m < 0:
        raise ValueError("the tool can only be lengthened")
    if extension_m == 0:
        return
    stem, cup = spec.geom(TOOL_STEM), spec.geom(TOOL_CUP)
    stem.size[1] += extension_m / 2
    stem.pos[2] += extension_m / 2
    cup.pos[2] += extension_m
    spec.site(TCP_FRAME).pos[2] += extension_m


def contacts_sensor(body: str) -> str:
    """Name of the sensor counting ``body``'s contacts (see :func:`add_contact_sensors`)."""
    return f"contacts_{body}"


def add_contact_sensors(spec: mujoco.MjSpec, bodies: Iterable[str]) -> None:
    """Contact-count sensors for the arm (its subtree) and for each of ``bodies``: MuJoCo
    counts in C, so the executor's per-step watch reads one number instead of scanning the
    contact list in Python when nothing of the arm or the carried body touches anything."""
    found, reduce_none, num = 1, 0, 1  # data="found" reduce="none" num="1"
    spec.add_sensor(name=ARM_CONTACTS_SENSOR, type=mujoco.mjtSensor.mjSENS_CONTACT,
                    objtype=mujoco.mjtObj.mjOBJ_XBODY, objname=BASE_BODY,
                    intprm=[found, reduce_none, num])
    for b in bodies:
        spec.add_sensor(name=contacts_sensor(b), type=mujoco.mjtSensor.mjSENS_CONTACT,
                        objtype=mujoco.mjtObj.mjOBJ_BODY, objname=b,
                        intprm=[found, reduce_none, num])


@dataclass(frozen=True)
class JointLimits:
    """Position, velocity and acceleration limits per joint, in ``JOINT_NAMES`` order."""

    lower_rad: tuple[float, ...]
    upper_rad: tuple[float, ...]
    velocity_rad_s: tuple[float, ...]
    acceleration_rad_s2: tuple[float, ...]

    def __post_init__(self) -> None:
        n = len(self.lower_rad)
        sizes = {len(self.upper_rad), len(self.velocity_rad_s), len(self.acceleration_rad_s2)}
        if sizes != {n}:
            raise ValueError("joint limits need one value per joint in every field")
        if any(lo >= hi for lo, hi in zip(self.lower_rad, self.upper_rad, strict=True)):
            raise ValueError("every lower joint limit must be below its upper limit")
        if min(self.velocity_rad_s) <= 0 or min(self.acceleration_rad_s2) <= 0:
            raise ValueError("velocity and acceleration limits must be positive")


# UR5e: 180 deg/s on every joint; we plan at half of it, and at an acceleration that keeps the
# position servos (kp 3000-3500, Menagerie) within a few mm of the reference.
UR5E_MAX_VELOCITY_RAD_S = np.pi
DEFAULT_VELOCITY_RAD_S = 0.5 * UR5E_MAX_VELOCITY_RAD_S
DEFAULT_ACCELERATION_RAD_S2 = 4.0


def se3_from_pos_quat(pos: FloatArray, quat_wxyz: FloatArray) -> pin.SE3:
    """An SE3 from MuJoCo's position and (w, x, y, z) quaternion."""
    w, x, y, z = (float(v) for v in quat_wxyz)
    return pin.SE3(pin.Quaternion(w, x, y, z).normalized().matrix(), np.asarray(pos, float))


class ArmModel:
    """Pinocchio model of the arm with world-frame forward kinematics of the tool."""

    def __init__(
        self,
        xml_path: Path = ARM_XML,
        world_to_base: pin.SE3 | None = None,
        tool_extension_m: float = 0.0,
    ) -> None:
        self.xml_path = Path(xml_path)
        self.model = pin.buildModelFromMJCF(str(self.xml_path))
        self.tool_extension_m = float(tool_extension_m)
        self.data = self.model.createData()
        names = tuple(self.model.names[1:])
        if names != JOINT_NAMES:
            raise ValueError(f"{self.xml_path}: expected joints {JOINT_NAMES}, found {names}")
        self.tcp_id = self._frame_id(TCP_FRAME)
        if self.tool_extension_m:  # as lengthen_tool does to the MuJoCo model
            frame = self.model.frames[self.tcp_id]
            frame.placement = frame.placement * pin.SE3(
                np.eye(3), np.array([0.0, 0.0, self.tool_extension_m]))
            self.model.frames[self.tcp_id] = frame
            self.data = self.model.createData()
        self.shoulder_id = self._frame_id(SHOULDER_FRAME)
        self.elbow_id = self._frame_id(ELBOW_FRAME)
        self.wrist_ids = tuple(self._frame_id(n) for n in WRIST_FRAMES)
        self.nq: int = int(self.model.nq)
        self.lower: FloatArray = np.array(self.model.lowerPositionLimit, dtype=float)
        self.upper: FloatArray = np.array(self.model.upperPositionLimit, dtype=float)
        # Pinocchio's universe -> its base frame (identity as long as pin ignores the root pose).
        pin.framesForwardKinematics(self.model, self.data, np.zeros(self.nq))
        self._pin_to_base = self.data.oMf[self._frame_id(BASE_BODY)].copy()
        self.set_world_to_base(world_to_base if world_to_base is not None else pin.SE3.Identity())

    def _frame_id(self, name: str) -> int:
        if not self.model.existFrame(name):
            frames = ", ".join(f.name for f in self.model.frames)
            raise ValueError(f"frame '{name}' not in {self.xml_path}. Frames: {frames}")
        return int(self.model.getFrameId(name))

    def set_world_to_base(self, world_to_base: pin.SE3) -> None:
        """Where the arm's base stands in the world (MuJoCo's pose of the root body)."""
        self.world_to_base = world_to_base.copy()
        self.world_to_pin: pin.SE3 = world_to_base * self._pin_to_base.inverse()
        self.pin_to_world: pin.SE3 = self.world_to_pin.inverse()

    def limits(
        self,
        velocity_rad_s: float = DEFAULT_VELOCITY_RAD_S,
        acceleration_rad_s2: float = DEFAULT_ACCELERATION_RAD_S2,
    ) -> JointLimits:
        return JointLimits(
            tuple(float(v) for v in self.lower),
            tuple(float(v) for v in self.upper),
            (velocity_rad_s,) * self.nq,
            (acceleration_rad_s2,) * self.nq,
        )

    def fk(self, q: FloatArray) -> pin.SE3:
        """World pose of the tool centre point."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return self.world_to_pin * self.data.oMf[self.tcp_id]

    def frame_world(self, q: FloatArray, frame_id: int) -> pin.SE3:
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return self.world_to_pin * self.data.oMf[frame_id]

    def posture_problem(self, q: FloatArray, min_height_m: float = 0.02) -> str | None:
        """Why ``q`` is not a usable posture (elbow down, wrist in the table), or None.

        IK must refuse postures a real arm could not take (its links do not collide with
        themselves in simulation); heights are world z, the table top's plane, so a base on
        a pedestal still keeps its wrist above the table.
        """
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        oMf = self.data.oMf
        to_base = self.world_to_pin
        elbow_z = (to_base * oMf[self.elbow_id]).translation[2]
        shoulder_z = (to_base * oMf[self.shoulder_id]).translation[2]
        if elbow_z < shoulder_z:
            return f"elbow down ({1000 * elbow_z:.0f} mm, shoulder at {1000 * shoulder_z:.0f} mm)"
        for fid in self.wrist_ids:
            z = (to_base * oMf[fid]).translation[2]
            if z < min_height_m:
                name = self.model.frames[fid].name
                return f"{name} at {1000 * z:.0f} mm, below {1000 * min_height_m:.0f} mm"
        return None
