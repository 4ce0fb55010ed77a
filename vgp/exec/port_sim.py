"""The simulated port: the arm carrying containers between stacks and the ship, and what it sees.

Every port action (``domains/port.pddl``) is one transfer: above the source at the safe height,
descend onto the container's top (its centre, so a large one is held in the middle), vacuum on,
lift, carry, descend until its bottom is just above the destination's support, vacuum off,
lift. ``aim-*`` actions move nothing. As in :mod:`vgp.exec.sim`, motion failures come back as
the step's :class:`StepResult`; only IK failures raise, before the step moves.

:meth:`PortSimulation.world_state` reads the stacks back from the containers' simulated poses
in the scenario's own text form, so the monitor compares like with like; :meth:`knock` is the
exogenous event of a container pushed a cell aside.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: headless rendering

import math
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from vgp.exec.motion import ActionLike, Gripper, Waypoint, joint_paths, step_label
from vgp.exec.physics import ArmSimulation, Failure, SimOptions, StepResult
from vgp.exec.port_moves import PortMove, cell_token, port_move
from vgp.exec.port_scene import ContainerInfo, PortScene, build_port_scene
from vgp.exec.robot import FloatArray
from vgp.model.port import Cell, Container, PortScenario, PortState, Size
from vgp.world.port_layout import PortLayout

Point = tuple[float, float, float]
MAX_TILT_RAD = math.radians(10)  # a container tilted more is misplaced
INITIAL_SETTLE_S = 0.2  # stacks come to rest (and fall asleep) before the first step


@dataclass(frozen=True)
class ContainerObservation:
    container: str  # the scenario's name
    where: str  # port | ship | table
    cell: Cell | None  # nearest (left) cell for port, None elsewhere
    offset_mm: float  # from that cell's nominal centre (0 on the ship)
    tilt_deg: float
    why: str = ""  # why it is misplaced, when it is


@dataclass(frozen=True)
class PortWorldState:
    """The symbolic port state read from the simulator."""

    state: PortState  # containers standing in cells (misplaced ones at their nearest cell)
    text: str  # the scenario's text form of ``state`` (bays, then the ship)
    misplaced: tuple[ContainerObservation, ...]  # off-centre, tilted, doubled or floating
    lost: tuple[ContainerObservation, ...]  # neither in the port nor on the ship
    held: str | None  # container in the gripper


def _where(cell: Cell | None) -> str:
    return cell_token(cell) if cell is not None else "the ship"


class PortSimulation(ArmSimulation):
    """One MuJoCo world of a port scenario with the arm; steps execute port actions."""

    def __init__(
        self,
        scenario: PortScenario,
        options: SimOptions | None = None,
        layout: PortLayout | None = None,
    ) -> None:
        self.scenario = scenario
        self.scene: PortScene = build_port_scene(scenario, layout)
        self.layout = self.scene.layout
        self.containers: tuple[ContainerInfo, ...] = self.scene.containers
        self._by_container = {c.container: c for c in self.containers}
        opts = options or SimOptions()
        cx, cy = self.layout.port_centre_xy()
        super().__init__(self.scene.model, self.containers,
                         (cx, cy, self.layout.safe_height_m(opts.motion.clearance_m)), opts)
        # Which container sits in each deck slot: the simulator's own bookkeeping of the ship.
        self.slots: list[str | None] = [None] * self.layout.ship_slots
        for name, k in self.scene.ship_slots.items():
            self.slots[k] = name
        self.ship_arrivals: list[str] = []  # containers as they were seen arriving on the ship
        self.settle(INITIAL_SETTLE_S)

    @classmethod
    def for_plan(
        cls, scenario: PortScenario, plan: Iterable[ActionLike], options: SimOptions | None = None
    ) -> PortSimulation:
        """A simulation with as many deck slots as ``plan`` can fill (the ship's containers
        plus every move to the ship)."""
        moves = [port_move(scenario, a.name, a.args) for a in plan]
        to_ship = sum(1 for m in moves if m.moves and m.destination is None)
        slots = len(scenario.initial.ship) + to_ship
        return cls(scenario, options, PortLayout.for_scenario(scenario, ship_slots=slots))

    def container_position(self, name: str) -> FloatArray:
        """Centre [m] of the container the scenario calls ``name``."""
        return self.body_position(self._by_container[name].name)

    # ------------------------------------------------------------------------- plan steps

    def _free_slot(self, slots: Sequence[str | None]) -> int:
        for k, name in enumerate(slots):
            if name is None:
                return k
        raise ValueError(f"no free deck slot on the ship (all {len(slots)} taken)")

    def transfer_height_m(self) -> float:
        """Tool height for a transfer from the stacks as they stand: the carried container's
        bottom ``clearance_m`` above the highest top in the port and on the deck (never above
        the layout's height for max-height stacks, which the plan check solved IK for)."""
        held = self.held.body.name if self.held is not None else None
        top = max([self.layout.deck_top_m, self.layout.floor_z_m]
                  + [float(self.body_position(c.name)[2]) + c.half_m[2]
                     for c in self.containers if c.name != held])
        mo = self.options.motion
        return min(top + self.layout.box_height_m + mo.clearance_m,
                   self.layout.safe_height_m(mo.clearance_m))

    def move_waypoints(
        self, move: PortMove, slots: Sequence[str | None] | None = None, actual: bool = True
    ) -> tuple[list[Waypoint], Point, Point, int | None]:
        """The transfer's waypoints, the container's centre at the source and at the
        destination, and the deck slot it fills (for a move to the ship), with ``slots`` the
        deck's occupancy (default: the current one). Transfers run at the height the stacks
        need now (``actual``) or at the layout's height for max-height stacks."""
        lay, mo = self.layout, self.options.motion
        slots = self.slots if slots is None else slots
        c = move.container
        half_z = lay.half_extents(c.size)[2]
        if move.source is None:
            if c.name not in slots:
                raise ValueError(f"'{c.name}' is not on the ship's deck")
            src = lay.slot_centre(list(slots).index(c.name))
        else:
            src = lay.centre(c.size, move.source)
        slot: int | None = None
        if move.destination is None:
            slot = self._free_slot(slots)
            dst = lay.slot_centre(slot)
        else:
            dst = lay.centre(c.size, move.destination)
        safe = self.transfer_height_m() if actual else lay.safe_height_m(mo.clearance_m)
        yaw = mo.yaw_rad
        a, b = _where(move.source), _where(move.destination)
        if move.destination is None:
            b = f"the ship (slot {slot})"
        grasp_z = src[2] + half_z - mo.grasp_press_m
        release_z = dst[2] + half_z + mo.place_gap_m
        return [
            Waypoint(f"above {a}", (src[0], src[1], safe), yaw),
            Waypoint(f"descend to {c.name} at {a}", (src[0], src[1], grasp_z), yaw, Gripper.GRASP),
            Waypoint(f"lift {c.name} from {a}", (src[0], src[1], safe), yaw),
            Waypoint(f"carry {c.name} above {b}", (dst[0], dst[1], safe), yaw),
            Waypoint(f"lower {c.name} onto {b}", (dst[0], dst[1], release_z), yaw,
                     Gripper.RELEASE),
            Waypoint(f"lift from {b}", (dst[0], dst[1], safe), yaw),
        ], src, dst, slot

    def check_plan_reachable(self, plan: Sequence[ActionLike]) -> None:
        """Solve IK along every path of the plan before anything moves; raise the first
        IKError (naming the step and waypoint). The deck's slots are followed as they fill."""
        q = self.measured_q()
        p: Sequence[float] = self.arm.fk(q).translation
        slots = list(self.slots)
        for i, action in enumerate(plan):
            move = port_move(self.scenario, action.name, action.args)
            if not move.moves:
                continue
            wps, _, _, slot = self.move_waypoints(move, slots, actual=False)
            paths = joint_paths(self.arm, wps, p, q, step_label(i, action), self.options.ik)
            q, p = paths[-1][-1], wps[-1].position_m
            if move.source is None:
                slots[slots.index(move.container.name)] = None
            if slot is not None:
                slots[slot] = move.container.name

    def execute(self, index: int, action: ActionLike) -> StepResult:
        """Run one plan step; motion failures come back in the result (IKError is raised,
        ValueError for an action that is no port action of this scenario)."""
        label = "(" + " ".join((action.name, *action.args)) + ")"
        wall0, sim0 = time.perf_counter(), self.data.time
        travel: list[float] = []
        problems: list[tuple[Failure, str]] = []
        move = port_move(self.scenario, action.name, action.args)

        def result(target: Sequence[float] | None) -> StepResult:
            self._observe_arrivals()
            self.cancel_vacuum_loss()  # a loss scheduled for this step's transfer, if none ran
            return self.step_result(index, label, problems, travel, sim0, wall0, target)

        self.begin_step(self._by_container[move.container.name].name)
        if self.diverged:
            problems.append((Failure.UNSTABLE, f"not run: {self.diverged}"))
            return result(None)
        if not move.moves:
            return result(None)
        wps, src, dst, slot = self.move_waypoints(move)
        paths = self.plan_paths(wps, step_label(index, action))
        c = move.container
        info = self._by_container[c.name]
        self.allow_destination(self.support_at(dst, info.half_m, info.name))
        # A container on top of the one to pick is the plan's problem (BLOCKED), not the
        # path's: say so before probing the path, which would also refuse it.
        blocked = self._blocked(c, src, picking=True)
        if blocked:
            problems.append((Failure.BLOCKED, blocked))
            return result(None)
        clash = self.path_clash(wps, paths)
        if clash:  # refused before the arm moves
            problems.append((Failure.UNSAFE, f"refused before moving: {clash}"))
            return result(None)
        src_name, dst_name = _where(move.source), _where(move.destination)
        released = False
        for k, (wp, path) in enumerate(zip(wps, paths, strict=True)):
            self._move(path, travel, transfer=k == 3)
            if self.diverged:
                problems.append((Failure.UNSTABLE, self.diverged))
                return result(wp.position_m)
            if k == 3:
                problems.extend(self._dropped(c))
                if self.held is None:
                    return result(wp.position_m)
            if k in (0, 3):  # a covered target or destination: look down the way first
                blocked = self._blocked(c, src if k == 0 else dst, picking=k == 0)
                if blocked:
                    problems.append((Failure.BLOCKED, blocked))
                    return result(wp.position_m)
            if wp.gripper is Gripper.GRASP:
                failed = self._try_grasp(c.name, f"{c.name}'s place {src_name}", travel,
                                         path[-1])
                problems.extend(failed)
                if failed:  # lift the cup clear and give up the step: nothing to carry
                    self._move(paths[k + 1], travel)
                    return result(wps[k + 1].position_m)
            elif wp.gripper is Gripper.RELEASE:
                problems.extend(self._try_release(dst_name, (dst[0], dst[1]), travel, path[-1]))
                released = True
                problems.extend(self._check_level(c, dst, dst_name))
        if released:
            if move.source is None and c.name in self.slots:
                self.slots[self.slots.index(c.name)] = None
            if slot is not None:
                self.slots[slot] = c.name
        if self.diverged:
            problems.append((Failure.UNSTABLE, self.diverged))
            return result(wps[-1].position_m)
        err_m = float(np.linalg.norm(self.tcp_position() - np.asarray(wps[-1].position_m)))
        if err_m > self.options.tcp_tol_m:
            problems.append((Failure.OFF_TARGET,
                             f"tool {1000 * err_m:.1f} mm from {wps[-1].label}"))
        return result(wps[-1].position_m)

    def _blocked(self, c: Container, at: Sequence[float], picking: bool) -> str:
        """What stands in the way down to ``c``'s top where the plan expects it (picking) or to
        the place it is lowered to (``at``: its centre there), as a message; empty when clear."""
        info = self._by_container[c.name]
        hx, hy, hz = info.half_m
        held = self.held.body.name if self.held is not None else None
        x, y = float(at[0]), float(at[1])
        floor = float(at[2]) + (hz if picking else -hz)
        margin = 0.1 * self.layout.pitch_m
        blockers = []
        for other in self.containers:
            if other.name in (info.name, held):
                continue
            ox, oy, oz = (float(v) for v in self.body_position(other.name))
            gx, gy, gz = other.half_m
            if (abs(ox - x) < hx + gx - margin and abs(oy - y) < hy + gy - margin
                    and oz + gz > floor + margin):
                blockers.append(other.container)
        if not blockers:
            return ""
        what = "on top of" if picking else "in the way of"
        verb = "is" if len(blockers) == 1 else "are"
        return f"{', '.join(sorted(blockers))} {verb} {what} {c.name}"

    def _check_level(
        self, c: Container, dst: Sequence[float], where: str
    ) -> list[tuple[Failure, str]]:
        """A released container should rest at its tier; higher means it landed on something."""
        info = self._by_container[c.name]
        z = float(self.body_position(info.name)[2])
        if abs(z - dst[2]) > 0.3 * self.layout.pitch_m:
            return [(Failure.OFF_TARGET, f"{c.name} rests {1000 * (z - dst[2]):+.0f} mm off the "
                     f"height of {where}")]
        return []

    def _dropped(self, c: Container) -> list[tuple[Failure, str]]:
        """After the carry: the container is no longer in the gripper, if so."""
        if self.held is not None and self.held_body_attached():
            return []
        self._release()
        name = c.name
        obs = self._observe(self._by_container[name])
        lies = (f"near {cell_token(obs.cell)}" if obs.where == "port" and obs.cell
                else f"on the {obs.where}")
        return [(Failure.DROPPED, f"dropped {name} during the transfer; it lies {lies}")]

    def _observe_arrivals(self) -> None:
        on_ship = set(self.world_state().state.ship)
        for name in sorted(on_ship - set(self.ship_arrivals)):
            self.ship_arrivals.append(name)
        self.ship_arrivals[:] = [n for n in self.ship_arrivals if n in on_ship]

    # -------------------------------------------------------------------- observed world

    def _observe(self, info: ContainerInfo) -> ContainerObservation:
        lay = self.layout
        p = [float(v) for v in self.body_position(info.name)]
        tilt = math.degrees(self.body_tilt_rad(info.name))
        if lay.slot_at(p) is not None:
            return ContainerObservation(info.container, "ship", None, 0.0, tilt)
        anchor, off = lay.nearest_anchor(info.size, p)
        if not lay.in_port(info.size, anchor):
            return ContainerObservation(info.container, "table", None, 1000 * off, tilt)
        why = []
        if off > self.options.misplaced_fraction * lay.pitch_m:
            why.append(f"{1000 * off:.0f} mm off the centre")
        if tilt > math.degrees(MAX_TILT_RAD):
            why.append(f"tilted {tilt:.0f} deg")
        return ContainerObservation(info.container, "port", anchor, 1000 * off, tilt,
                                    ", ".join(why))

    def world_state(self) -> PortWorldState:
        """Where every container stands, from the simulated poses, in the scenario's terms."""
        held = self.held.body.name if self.held is not None else None
        observed = [self._observe(c) for c in self.containers if c.name != held]
        misplaced: list[ContainerObservation] = []
        lost: list[ContainerObservation] = []
        positions: dict[str, Cell] = {}
        filled: dict[Cell, str] = {}
        ship: list[str] = []
        # Bottom tiers first, so support is known when a container above is looked at.
        for obs in sorted(observed, key=lambda o: (o.cell.tier if o.cell else 0, o.container)):
            if obs.where == "ship":
                ship.append(obs.container)
                continue
            if obs.where == "table" or obs.cell is None:
                lost.append(obs)
                continue
            size = self._by_container[obs.container].size
            cells = [obs.cell] if size is Size.SMALL else [obs.cell, obs.cell.right()]
            why = [obs.why] if obs.why else []
            if any(x in filled for x in cells):
                why.append(f"overlaps {filled[next(x for x in cells if x in filled)]}")
            elif any(x.tier > 1 and x.under() not in filled for x in cells):
                why.append("nothing under it")
            if not any(w.startswith("overlaps") for w in why):
                positions[obs.container] = obs.cell
                filled.update(dict.fromkeys(cells, obs.container))
            if why:
                misplaced.append(ContainerObservation(obs.container, obs.where, obs.cell,
                                                      obs.offset_mm, obs.tilt_deg,
                                                      ", ".join(why)))
        state = PortState.make(positions, ship)
        return PortWorldState(
            state, self.scenario.state_text(state),
            tuple(sorted(misplaced, key=lambda o: o.container)),
            tuple(sorted(lost, key=lambda o: o.container)),
            self.held.body.label if self.held is not None else None,
        )

    def goal_reached(self, ws: PortWorldState | None = None) -> bool:
        """The scenario's goal holds in the observed state, retrievals arrived on the ship in
        their order, and nothing is misplaced, lost or held."""
        ws = ws or self.world_state()
        order = [n for n in self.ship_arrivals if n in self.scenario.retrievals]
        return (self.scenario.goal_reached(ws.state) and not ws.misplaced and not ws.lost
                and ws.held is None and order == list(self.scenario.retrievals))

    # ---------------------------------------------------------------- exogenous primitives

    def knock(self, name: str, anchor: Cell) -> None:
        """Exogenous: container ``name`` is pushed into ``anchor`` (its new left cell)."""
        info = self._by_container[name]
        self._check_not_held(info.name)
        self._set_body_pose(info.name, self.layout.centre(info.size, anchor))
        mujoco.mj_forward(self.model, self.data)

    def stack_heights(self, ws: PortWorldState | None = None) -> dict[tuple[int, int], int]:
        """Observed height of every stack (bay, column): its top filled tier, 0 when empty."""
        ws = ws or self.world_state()
        heights = {(b, w): 0 for b in range(1, self.layout.depth + 1)
                   for w in range(1, self.layout.width + 1)}
        for name, anchor in ws.state.placed:
            for cell in self.scenario.container(name).cells(anchor):
                key = (cell.bay, cell.column)
                heights[key] = max(heights[key], cell.tier)
        return heights
