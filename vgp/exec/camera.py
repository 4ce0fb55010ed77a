"""The simulated top camera: RGB and depth rendered from a simulation, with the camera model
vision needs, optionally under perturbed conditions.

A :class:`Perturbation` moves and turns the camera, changes the lights, and adds blur and
sensor noise, so the vision pipeline is exercised on what a real cell would give. Camera and
lights are changed in the compiled ``MjModel`` of the simulation for the one capture and put
back after it (the scene itself is not touched); blur and noise are applied to the rendered
image. The :class:`vgp.world.camera.Frame` keeps the *nominal* camera pose (what the cell's
calibration says) for vision and the *true* one for checking it.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import cv2
import mujoco
import numpy as np
from numpy.typing import NDArray

from vgp.exec.physics import ARM_GEOM_GROUP, ArmSimulation, RenderError
from vgp.world.camera import CameraPose, Frame, Intrinsics

UInt8Array = NDArray[np.uint8]
FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Perturbation:
    """Departures from the nominal cell for one capture (all zero/one: the nominal cell)."""

    camera_shift_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    camera_turn_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)  # rotation vector, world
    light_gain: float = 1.0  # scales every light's diffuse and the headlight
    light_tint: tuple[float, float, float] = (1.0, 1.0, 1.0)  # per RGB channel
    ambient_gain: float = 1.0
    light_dir_deg: tuple[float, float] = (0.0, 0.0)  # tilt of the lights' direction (x, y)
    blur_sigma_px: float = 0.0
    noise_sigma: float = 0.0  # RGB grey levels
    depth_noise_m: float = 0.0

    @classmethod
    def random(cls, rng: np.random.Generator, shift_m: float = 0.02, turn_deg: float = 2.0,
               light: tuple[float, float] = (0.6, 1.35), blur_px: float = 1.2,
               noise: float = 6.0, depth_noise_m: float = 0.001) -> Perturbation:
        """Uniformly drawn within the given ranges (camera error of a few cm and degrees)."""
        return cls(
            camera_shift_m=tuple(float(v) for v in rng.uniform(-shift_m, shift_m, 3)),  # type: ignore[arg-type]
            camera_turn_deg=tuple(float(v) for v in rng.uniform(-turn_deg, turn_deg, 3)),  # type: ignore[arg-type]
            light_gain=float(rng.uniform(*light)),
            light_tint=tuple(float(v) for v in rng.uniform(0.92, 1.08, 3)),  # type: ignore[arg-type]
            ambient_gain=float(rng.uniform(0.6, 1.4)),
            light_dir_deg=(float(rng.uniform(-25, 25)), float(rng.uniform(-25, 25))),
            blur_sigma_px=float(rng.uniform(0, blur_px)),
            noise_sigma=float(rng.uniform(0, noise)),
            depth_noise_m=float(rng.uniform(0, depth_noise_m)),
        )


def _quat_from_rotvec(rv: NDArray[np.floating]) -> FloatArray:
    angle = float(np.linalg.norm(rv))
    if angle < 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0])
    axis = np.asarray(rv, np.float64) / angle
    return np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis])


def _quat_mul(a: FloatArray, b: FloatArray) -> FloatArray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def _camera_id(model: Any, camera: str) -> int:
    try:
        return int(model.camera(camera).id)
    except KeyError:
        raise RenderError(f"the scene has no camera {camera!r}") from None


def _fresh_data(sim: ArmSimulation) -> Any:
    """A copy of the simulation's state, forwarded: the sim's own data is never touched.

    (With MuJoCo's sleeping enabled, ``mj_forward`` on the sim's data does not recompute
    the static world body's cameras, so a changed ``cam_pos`` would not show.)
    """
    d = mujoco.MjData(sim.model)
    d.qpos[:] = sim.data.qpos
    d.time = sim.data.time
    if sim.model.nmocap:
        d.mocap_pos[:] = sim.data.mocap_pos
        d.mocap_quat[:] = sim.data.mocap_quat
    mujoco.mj_forward(sim.model, d)
    return d


def camera_pose_from_mujoco(position_m: NDArray[np.floating], xmat: NDArray[np.floating]
                            ) -> CameraPose:
    """The world-to-camera transform (OpenCV's camera frame: x right, y down, z forward) of a
    MuJoCo camera at world ``position_m`` with orientation ``xmat`` (``data.cam_xmat``;
    MuJoCo cameras look along their -z with y up)."""
    rotation_mujoco_camera_to_world = np.asarray(xmat, np.float64).reshape(3, 3)
    rotation = np.diag([1.0, -1.0, -1.0]) @ rotation_mujoco_camera_to_world.T
    return CameraPose(rotation, -rotation @ np.asarray(position_m, np.float64))


def camera_pose(sim: ArmSimulation, camera: str = "top", data: Any = None) -> CameraPose:
    """The camera's world pose as the model has it now."""
    cid = _camera_id(sim.model, camera)
    d = data if data is not None else _fresh_data(sim)
    return camera_pose_from_mujoco(np.array(d.cam_xpos[cid]), np.array(d.cam_xmat[cid]))


def intrinsics(sim: ArmSimulation, width: int, height: int, camera: str = "top") -> Intrinsics:
    """The camera's pinhole intrinsics for a ``width`` x ``height`` image."""
    return Intrinsics.from_fovy(float(sim.model.cam_fovy[_camera_id(sim.model, camera)]),
                                width, height)


@contextmanager
def perturbed(sim: ArmSimulation, p: Perturbation, camera: str = "top") -> Iterator[None]:
    """Apply ``p``'s camera and light changes to the simulation's model; restore them after."""
    m = sim.model
    cid = _camera_id(m, camera)
    saved = (np.array(m.cam_pos[cid]), np.array(m.cam_quat[cid]), np.array(m.light_diffuse),
             np.array(m.light_ambient), np.array(m.light_dir),
             np.array(m.vis.headlight.diffuse), np.array(m.vis.headlight.ambient))
    try:
        # The camera is a child of the world body: cam_pos/cam_quat are its world pose.
        m.cam_pos[cid] = saved[0] + np.asarray(p.camera_shift_m)
        turn = _quat_from_rotvec(np.radians(np.asarray(p.camera_turn_deg)))
        q = _quat_mul(turn, saved[1])
        m.cam_quat[cid] = q / np.linalg.norm(q)
        tint = np.asarray(p.light_tint)
        m.light_diffuse[:] = saved[2] * p.light_gain * tint
        m.light_ambient[:] = saved[3] * p.ambient_gain
        tx, ty = (math.radians(v) for v in p.light_dir_deg)
        for k in range(m.nlight):
            d = saved[4][k] + np.array([math.tan(tx), math.tan(ty), 0.0]) * abs(saved[4][k][2])
            m.light_dir[k] = d / np.linalg.norm(d)
        m.vis.headlight.diffuse[:] = saved[5] * p.light_gain * tint
        m.vis.headlight.ambient[:] = saved[6] * p.ambient_gain
        yield
    finally:
        m.cam_pos[cid], m.cam_quat[cid] = saved[0], saved[1]
        m.light_diffuse[:], m.light_ambient[:], m.light_dir[:] = saved[2], saved[3], saved[4]
        m.vis.headlight.diffuse[:], m.vis.headlight.ambient[:] = saved[5], saved[6]


_RENDERERS: dict[tuple[int, int], Any] = {}
_RENDER_MODEL: list[Any] = []  # the model the cached renderers draw


def release_renderers() -> None:
    """Close the cached offscreen renderers (they hold a GL context and the model)."""
    for r in _RENDERERS.values():
        r.close()
    _RENDERERS.clear()
    _RENDER_MODEL.clear()


def _renderer(sim: ArmSimulation, width: int, height: int) -> Any:
    """Offscreen renderers of the last simulation model seen, one per image size; a new
    model closes the old ones (a renderer keeps its model's textures in a GL context)."""
    if not _RENDER_MODEL or _RENDER_MODEL[0] is not sim.model:
        release_renderers()
        _RENDER_MODEL.append(sim.model)
    key = (width, height)
    if key not in _RENDERERS:
        try:
            _RENDERERS[key] = mujoco.Renderer(sim.model, height, width)
        except (mujoco.FatalError, ValueError) as e:
            raise RenderError(f"cannot create a {width}x{height} renderer: {e} (headless "
                              "rendering needs MUJOCO_GL=egl before mujoco is imported; "
                              "images larger than the scene's offscreen buffer fail)") from None
    return _RENDERERS[key]


def degrade(rgb: UInt8Array, p: Perturbation, rng: np.random.Generator) -> UInt8Array:
    """The perturbation's blur and sensor noise applied to an RGB image."""
    img = rgb.astype(np.float32)
    if p.blur_sigma_px > 0.05:
        img = np.asarray(cv2.GaussianBlur(img, (0, 0), p.blur_sigma_px), np.float32)
    if p.noise_sigma > 0:
        img += np.float32(p.noise_sigma) * rng.standard_normal(img.shape, dtype=np.float32)
    return np.asarray(np.clip(img + 0.5, 0, 255), np.uint8)


def capture(sim: ArmSimulation, width: int = 640, height: int = 640,
            perturbation: Perturbation | None = None, rng: np.random.Generator | None = None,
            camera: str = "top", depth: bool = True) -> Frame:
    """Render the top view (arm hidden) and its depth, under ``perturbation`` if given.

    Renders from a copy of the simulation's state with this module's own renderer, so the
    simulation is left exactly as it was.
    """
    p = perturbation or Perturbation()
    rng = rng if rng is not None else np.random.default_rng(0)
    nominal = camera_pose(sim, camera)
    opt = mujoco.MjvOption()
    opt.geomgroup[ARM_GEOM_GROUP] = 0
    r = _renderer(sim, width, height)
    with perturbed(sim, p, camera):
        data = _fresh_data(sim)
        true_pose = camera_pose(sim, camera, data)
        r.disable_depth_rendering()
        r.update_scene(data, camera=camera, scene_option=opt)
        rgb = np.array(r.render(), np.uint8)
        d: NDArray[np.float32] | None = None
        if depth:
            r.enable_depth_rendering()
            r.update_scene(data, camera=camera, scene_option=opt)
            d = np.array(r.render(), np.float32)
            r.disable_depth_rendering()
    if d is not None and p.depth_noise_m > 0:
        d = np.asarray(d + np.float32(p.depth_noise_m) *
                       rng.standard_normal(d.shape, dtype=np.float32), np.float32)
    return Frame(degrade(rgb, p, rng), d, intrinsics(sim, width, height, camera), nominal,
                 true_pose)
