"""Execution: plan steps become Cartesian waypoints, Pinocchio IK turns them into joint goals,
and MuJoCo runs them on a simulated UR5e-like arm with a vacuum gripper.

Modules, in pipeline order: ``robot`` (the arm model shared by Pinocchio and MuJoCo), ``ik``,
``scene`` (the mixed-pieces MjSpec scene), ``port_scene`` (the port's), ``port_moves`` (port
plan steps as container moves), ``motion`` (waypoints, trajectories), ``physics`` (the
domain-free simulated arm: servos, vacuum, drift, rendering), ``sim``/``port_sim`` (each
domain's plan steps and world state read back), ``camera`` (the simulated top camera: the
frames vision reads), ``events`` (seeded exogenous changes), ``executor`` (a whole plan) and
``video``. The geometry (layouts, camera model, glyphs) is :mod:`vgp.world`'s; execution never
imports :mod:`vgp.vision`. Only this package imports MuJoCo; the planner never does.
"""

import os

# Headless rendering must be chosen before mujoco is first imported (NOTES.md).
os.environ.setdefault("MUJOCO_GL", "egl")
