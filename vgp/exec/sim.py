"""The simulated cell for mixed pieces: a MuJoCo arm executing plan steps, and what it observes.

Motion, vacuum, drift and rendering are the domain-free :class:`vgp.exec.physics.ArmSimulation`;
this module adds what ``move-arm``, ``pick`` and ``place`` mean on the board. Failures during
motion (nothing under the cup, a dropped block, a tool or block off its target, a diverging
simulation) come back as the step's :class:`StepResult`, never as an exception; only IK
failures raise, before motion.

Ground truth is read from MuJoCo: :meth:`Simulation.world_state` gives the symbolic grid. The
exogenous-event primitives (move, swap, remove a block; joint-offset drift) live here so the
seeded schedule in :mod:`vgp.exec.events` stays pure bookkeeping.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: headless rendering

import math
import time
from dataclasses import dataclass

import mujoco
import numpy as np

from vgp.exec.motion import (
    ActionLike,
    Gripper,
    Waypoint,
    action_cell,
    action_waypoints,
    safe_height_m,
    step_label,
)
from vgp.exec.physics import (
    ARM_GEOM_GROUP,
    ArmSimulation,
    Failure,
    RenderError,
    SimOptions,
    StepResult,
)
from vgp.exec.robot import FloatArray
from vgp.exec.scene import BlockInfo, Scene, build_scene
from vgp.model.mixed_pieces import Cell, Grid, MixedPiecesScenario, cell_name
from vgp.world.layout import BoardLayout

__all__ = [
    "ARM_GEOM_GROUP",
    "BlockObservation",
    "Failure",
    "RenderError",
    "SimOptions",
    "Simulation",
    "StepResult",
    "WorldState",
]


@dataclass(frozen=True)
class BlockObservation:
    block: str  # body name
    letter: str
    cell: Cell | None  # nearest cell, None when off the board
    offset_mm: float  # from that cell's centre (inf off the board)
    lifted_mm: float  # bottom face above the board (stacked or tilted blocks)


@dataclass(frozen=True)
class WorldState:
    """The symbolic state read from the simulator."""

    grid: Grid  # which letter in which cell; a misplaced block is in its nearest cell
    misplaced: tuple[BlockObservation, ...]  # on the board but off-centre, lifted or doubled
    off_board: tuple[BlockObservation, ...]
    held: str | None  # letter in the gripper
    arm_cell: Cell | None


class Simulation(ArmSimulation):
    """One MuJoCo world of a mixed-pieces board with the arm; steps execute plan actions."""

    def __init__(
        self,
        grid: Grid,
        cell_size_m: float,
        arm_cell: Cell = (0, 0),
        options: SimOptions | None = None,
        layout: BoardLayout | None = None,
    ) -> None:
        self.scene: Scene = build_scene(grid, cell_size_m, layout)
        self.layout = self.scene.layout
        self.blocks: tuple[BlockInfo, ...] = self.scene.blocks
        self._by_name = {b.name: b for b in self.blocks}
        opts = options or SimOptions()
        x, y = self.layout.cell_xy(arm_cell)
        super().__init__(self.scene.model, self.blocks,
                         (x, y, safe_height_m(self.layout, opts.motion)), opts)
        self.arm_cell: Cell | None = arm_cell
        self._removed = 0

    @classmethod
    def from_scenario(
        cls, scenario: MixedPiecesScenario, options: SimOptions | None = None
    ) -> Simulation:
        return cls(scenario.initial, scenario.cell_size, scenario.arm, options)

    def block_position(self, name: str) -> FloatArray:
        """Block centre [m], from qpos (sleeping bodies' xpos may be stale)."""
        return self.body_position(name)

    def block_quat(self, name: str) -> FloatArray:
        return self.body_quat(name)

    @property
    def held_block(self) -> BlockInfo | None:
        return self._by_name[self.held.body.name] if self.held is not None else None

    # ------------------------------------------------------------------------- plan steps

    def step_paths(self, index: int, action: ActionLike) -> tuple[list[Waypoint], list[FloatArray]]:
        """The step's waypoints and joint knots along straight tool lines to them, from where
        the controller believes the tool is; raises IKError before any motion."""
        wps = action_waypoints(action, self.layout, self.options.motion)
        return wps, self.plan_paths(wps, step_label(index, action))

    def execute(self, index: int, action: ActionLike) -> StepResult:
        """Run one plan step; motion failures come back in the result (IKError is raised)."""
        label = "(" + " ".join((action.name, *action.args)) + ")"
        wall0, sim0 = time.perf_counter(), self.data.time
        travel: list[float] = []
        problems: list[tuple[Failure, str]] = []

        def result(target: tuple[float, float, float] | None) -> StepResult:
            return self.step_result(index, label, problems, travel, sim0, wall0, target)

        cell = action_cell(action)
        target = self.held_block if action.name != "pick" else self.block_in(cell)
        self.begin_step(target.name if target is not None else None)
        if self.diverged:
            problems.append((Failure.UNSTABLE, f"not run: {self.diverged}"))
            return result(None)
        wps, paths = self.step_paths(index, action)
        clash = self.path_clash(wps, paths)
        if clash:  # refused before the arm moves
            problems.append((Failure.UNSAFE, f"refused before moving: {clash}"))
            return result(None)
        carried = self.held_block
        for wp, path in zip(wps, paths, strict=True):
            self._move(path, travel)
            if self.diverged:
                problems.append((Failure.UNSTABLE, self.diverged))
                return result(wp.position_m)
            if wp.gripper is Gripper.GRASP:
                want = action.args[0].upper() if action.args else ""
                problems.extend(self._try_grasp(want, cell_name(cell), travel, path[-1]))
            elif wp.gripper is Gripper.RELEASE:
                problems.extend(self._try_release(cell_name(cell), self.layout.cell_xy(cell),
                                                  travel, path[-1]))
        if action.name == "move-arm":
            self.arm_cell = cell
            problems.extend(self._dropped(carried))
        if self.diverged:
            problems.append((Failure.UNSTABLE, self.diverged))
            return result(wps[-1].position_m)
        err_m = float(np.linalg.norm(self.tcp_position() - np.asarray(wps[-1].position_m)))
        if err_m > self.options.tcp_tol_m:
            problems.append((Failure.OFF_TARGET,
                             f"tool {1000 * err_m:.1f} mm from {wps[-1].label}"))
        return result(wps[-1].position_m)

    def _dropped(self, carried: BlockInfo | None) -> list[tuple[Failure, str]]:
        """After a transfer: the block we carried is no longer in the gripper, if so."""
        if carried is None:
            return []
        if self.held is not None and self.held.body is carried and self.held_body_attached():
            return []
        self._release()
        p = self.block_position(carried.name)
        cell, off = self.layout.nearest_cell(float(p[0]), float(p[1]))
        lies = f"near {cell_name(cell)} ({1000 * off:.0f} mm off)" if cell else "off the board"
        return [(Failure.DROPPED, f"dropped {carried.letter} during the transfer; it lies {lies}")]

    # -------------------------------------------------------------------- observed world

    def world_state(self) -> WorldState:
        """Which letter is in which cell, from the blocks' simulated poses."""
        lay = self.layout
        tol = self.options.misplaced_fraction * lay.cell_size_m
        held = self.held.body.name if self.held is not None else None
        on_board: dict[Cell, list[BlockObservation]] = {}
        misplaced: list[BlockObservation] = []
        off_board: list[BlockObservation] = []
        for b in self.blocks:
            if b.name == held:
                continue
            p = self.block_position(b.name)
            cell, off = lay.nearest_cell(float(p[0]), float(p[1]))
            lifted = float(p[2]) - lay.block_rest_z()
            obs = BlockObservation(b.name, b.letter, cell, 1000 * off, 1000 * lifted)
            if cell is None:
                off_board.append(obs)
                continue
            on_board.setdefault(cell, []).append(obs)
        grid_rows: list[list[str | None]] = [[None] * lay.cols for _ in range(lay.rows)]
        for cell, obs_list in on_board.items():
            obs_list.sort(key=lambda o: (abs(o.lifted_mm) > 0.3 * 1000 * lay.block_size_m,
                                         o.offset_mm))
            grid_rows[cell[0]][cell[1]] = obs_list[0].letter
            for k, o in enumerate(obs_list):
                lifted_far = abs(o.lifted_mm) > 0.3 * 1000 * lay.block_size_m
                if k > 0 or o.offset_mm > 1000 * tol or lifted_far:
                    misplaced.append(o)
        return WorldState(
            tuple(tuple(r) for r in grid_rows),
            tuple(sorted(misplaced, key=lambda o: o.block)),
            tuple(off_board),
            self.held.body.label if self.held is not None else None,
            self.arm_cell,
        )

    # ---------------------------------------------------------------- exogenous primitives

    def _set_block_pose(self, name: str, x_m: float, y_m: float) -> None:
        self._set_body_pose(name, (x_m, y_m, self.layout.block_rest_z()))

    def block_in(self, cell: Cell) -> BlockInfo | None:
        """The block nearest to the centre of ``cell`` (within half a cell), if any."""
        x, y = self.layout.cell_xy(cell)
        best: tuple[float, BlockInfo] | None = None
        for b in self.blocks:
            if self.held is not None and self.held.body is b:
                continue
            p = self.block_position(b.name)
            d = math.hypot(float(p[0]) - x, float(p[1]) - y)
            if d < self.layout.cell_size_m / 2 and (best is None or d < best[0]):
                best = (d, b)
        return None if best is None else best[1]

    def move_block(self, name: str, cell: Cell, offset_m: tuple[float, float] = (0.0, 0.0),
                   yaw_deg: float = 0.0) -> None:
        """Exogenous: someone puts a block into ``cell`` (optionally off-centre and turned
        by ``yaw_deg`` about the vertical)."""
        self._check_not_held(name)
        x, y = self.layout.cell_xy(cell)
        self._set_block_pose(name, x + offset_m[0], y + offset_m[1])
        if yaw_deg:
            half = math.radians(yaw_deg) / 2
            adr = self._body_qadr[name]
            self.data.qpos[adr + 3 : adr + 7] = (math.cos(half), 0.0, 0.0, math.sin(half))
        mujoco.mj_forward(self.model, self.data)

    def swap_blocks(self, a: str, b: str) -> None:
        self._check_not_held(a)
        self._check_not_held(b)
        pa, pb = self.block_position(a), self.block_position(b)
        self._set_block_pose(a, float(pb[0]), float(pb[1]))
        self._set_block_pose(b, float(pa[0]), float(pa[1]))
        mujoco.mj_forward(self.model, self.data)

    def remove_block(self, name: str) -> None:
        """Exogenous: a block is taken off the board (parked on the table beside it)."""
        self._check_not_held(name)
        x, y = self.layout.parking_xy(self._removed)
        self._removed += 1
        self._set_block_pose(name, x, y)
        mujoco.mj_forward(self.model, self.data)
