"""Run a whole plan in simulation (mixed pieces or port) and report what happened."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Generic, Protocol, TypeVar

from vgp.exec.events import (
    Event,
    EventConfig,
    ExogenousEvents,
    PortEventConfig,
    PortEvents,
)
from vgp.exec.ik import IKError
from vgp.exec.motion import ActionLike, action_cell, check_plan_reachable
from vgp.exec.physics import ArmSimulation, Failure, SimOptions, StepResult
from vgp.exec.port_moves import port_move
from vgp.exec.port_sim import PortSimulation, PortWorldState
from vgp.exec.reach import check_port_reachable
from vgp.exec.sim import Simulation, WorldState
from vgp.model.mixed_pieces import MixedPiecesScenario, grid_text
from vgp.model.port import PortScenario
from vgp.world.layout import BoardLayout

Scenario = MixedPiecesScenario | PortScenario
S = TypeVar("S", WorldState, PortWorldState)


def _num(x: float, digits: int) -> float | None:
    """Rounded, or None for NaN/inf (a diverged step), which strict JSON cannot carry."""
    return round(x, digits) if math.isfinite(x) else None


class ExecutionObserver(Protocol):
    """Watches a run: the video recorder and the PNG snapshots of ``vgp execute``."""

    def started(self, sim: ArmSimulation) -> None: ...

    def stepped(self, sim: ArmSimulation, result: StepResult) -> None: ...


@dataclass(frozen=True)
class ExecutionReport(Generic[S]):
    """What a run did; ``final_state`` is the domain's world state read from the simulator."""

    steps: tuple[StepResult, ...]
    events: tuple[Event, ...]
    final_state: S
    goal_reached: bool  # the goal holds in the observed state, nothing misplaced or held
    completed: bool  # every plan step ran and succeeded
    measured_travel_mm: float  # tool path length over all steps
    sim_s: float
    wall_s: float
    ship_arrivals: tuple[str, ...] = ()  # port: containers in the order they reached the ship
    # Body name -> (x, y, z [m], qw, qx, qy, qz) at the end, read from the simulator.
    final_poses: Mapping[str, tuple[float, ...]] = field(default_factory=dict)

    @property
    def contact_count(self) -> int:
        """Unintended contacts of the arm or the carried body (one per pair and step)."""
        return sum(len(s.contacts) for s in self.steps)

    @property
    def final_text(self) -> str:
        """The final state in the scenario's own text form."""
        fs = self.final_state
        return fs.text if isinstance(fs, PortWorldState) else grid_text(fs.grid)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form (the CLI's ``execute --json``)."""
        out: dict[str, Any] = {
            "goal_reached": self.goal_reached,
            "completed": self.completed,
            "steps": [
                {"index": s.index, "action": s.action, "ok": s.ok, "message": s.message,
                 "failures": [f.value for f in s.failures],
                 "travel_mm": _num(s.travel_mm, 1), "duration_s": _num(s.duration_s, 3),
                 "wall_s": _num(s.wall_s, 4), "tcp_error_mm": _num(s.tcp_error_mm, 2),
                 "contacts": [{"body": c.body, "other": c.other, "depth_mm": round(c.depth_mm, 2),
                               "force_n": round(c.force_n, 2), "at_s": round(c.first_s, 3),
                               "duration_s": round(c.duration_s, 3)} for c in s.contacts]}
                for s in self.steps
            ],
            "contacts": self.contact_count,
            "events": [{"before_step": e.before_step, "kind": e.kind.value,
                        "description": e.description} for e in self.events],
            "measured_travel_mm": _num(self.measured_travel_mm, 1),
            "final_state": self.final_text,
        }
        fs = self.final_state
        if isinstance(fs, PortWorldState):
            out["misplaced"] = [
                {"container": o.container, "cell": list(o.cell) if o.cell else None,
                 "offset_mm": round(o.offset_mm, 1), "why": o.why} for o in fs.misplaced]
            out["lost"] = [o.container for o in fs.lost]
            out["ship_arrivals"] = list(self.ship_arrivals)
        else:
            out["misplaced"] = [
                {"letter": o.letter, "cell": list(o.cell) if o.cell else None,
                 "offset_mm": round(o.offset_mm, 1)} for o in fs.misplaced]
            out["off_board"] = [o.letter for o in fs.off_board]
        out["held"] = fs.held
        out["final_poses"] = {name: [round(v, 6) for v in pose]
                              for name, pose in sorted(self.final_poses.items())}
        out["sim_s"] = round(self.sim_s, 3)
        out["wall_s"] = round(self.wall_s, 3)
        return out


def check_actions(scenario: Scenario, plan: Sequence[ActionLike]) -> list[tuple[int, str]]:
    """(step index, message) for every step the simulator cannot map to a motion: unknown
    actions, containers or cells, malformed arguments. Checked before anything is built."""
    bad: list[tuple[int, str]] = []
    for i, a in enumerate(plan):
        try:
            if isinstance(scenario, PortScenario):
                port_move(scenario, a.name, a.args)
            else:
                r, c = action_cell(a)
                if not (0 <= r < scenario.rows and 0 <= c < scenario.cols):
                    raise ValueError(f"{a.name}: cell c-{r}-{c} is not on the "
                                     f"{scenario.rows}x{scenario.cols} board")
                if a.name in ("pick", "place") and not a.args[0].isalpha():
                    raise ValueError(f"{a.name}: argument 1 must be a letter")
        except ValueError as e:
            bad.append((i, str(e)))
    return bad


def _run(
    sim: ArmSimulation,
    execute: Callable[[int, ActionLike], StepResult],
    plan: Sequence[ActionLike],
    before_step: Callable[[int, ActionLike], list[Event]] | None,
    log: list[Event],
    stop_on_failure: bool,
    observer: ExecutionObserver | None,
) -> list[StepResult]:
    """The plan loop shared by both domains: events, one step, the observer, stop on failure."""
    if observer is not None:
        observer.started(sim)
    results: list[StepResult] = []
    deadline = sim.options.deadline
    longest = 0.0  # [s] wall: a step is not started where one this long would pass the deadline
    for i, action in enumerate(plan):
        began = time.monotonic()
        if deadline is not None and began + longest >= deadline:
            break
        if before_step is not None:
            log.extend(before_step(i, action))
        try:
            res = execute(i, action)
        except IKError as e:  # only after drift or events; the plan itself was checked
            res = StepResult(i, str(action), False, str(e), 0.0, 0.0, 0.0, 0.0,
                             (Failure.UNREACHABLE,))
        longest = max(longest, time.monotonic() - began)
        results.append(res)
        if observer is not None:
            observer.stepped(sim, res)
        if not res.ok and stop_on_failure:
            break
    return results


def execute_plan(
    scenario: MixedPiecesScenario,
    plan: Sequence[ActionLike],
    seed: int = 0,
    events: EventConfig | None = None,
    options: SimOptions | None = None,
    stop_on_failure: bool = True,
    layout: BoardLayout | None = None,
    observer: ExecutionObserver | None = None,
) -> ExecutionReport[WorldState]:
    """Execute a mixed-pieces ``plan`` from ``scenario.initial``; ``seed`` drives the events.

    Every waypoint's IK is solved first, so an unreachable plan raises
    :class:`vgp.exec.ik.IKError` (naming the step) before the arm moves. Motion failures are
    step results; with ``stop_on_failure`` execution stops at the first one, since the rest of
    the plan assumed it would succeed (the monitor replans from the observed state).
    ``layout`` overrides where the board lies (default: in front of the arm, sized to fit).
    """
    wall0 = time.perf_counter()
    sim = Simulation(scenario.initial, scenario.cell_size, scenario.arm, options, layout)
    try:
        check_plan_reachable(sim.arm, sim.layout, plan, sim.measured_q(), sim.options.motion,
                             sim.options.ik)
        schedule = ExogenousEvents(events, seed) if events is not None else None
        log: list[Event] = schedule.start(sim) if schedule else []
        before = ((lambda i, a: schedule.before_step(sim, i, a)) if schedule is not None
                  else None)
        results = _run(sim, sim.execute, plan, before, log, stop_on_failure, observer)
        state = sim.world_state()
        completed = len(results) == len(plan) and all(r.ok for r in results)
        goal = state.grid == scenario.goal and not state.misplaced and state.held is None
        return ExecutionReport(
            tuple(results), tuple(log), state, goal, completed,
            sum(r.travel_mm for r in results), sim.data.time, time.perf_counter() - wall0,
            final_poses=sim.body_poses(),
        )
    finally:
        sim.close()


def execute_port_plan(
    scenario: PortScenario,
    plan: Sequence[ActionLike],
    seed: int = 0,
    events: PortEventConfig | None = None,
    options: SimOptions | None = None,
    stop_on_failure: bool = True,
    observer: ExecutionObserver | None = None,
) -> ExecutionReport[PortWorldState]:
    """Execute a port ``plan`` from ``scenario.initial``; as :func:`execute_plan`.

    The goal is judged on the state read back from the simulator: inserted containers where
    the goal wants them, returned and retrieved ones on the ship (retrievals in their order of
    arrival), nothing misplaced, lost or held. A scenario with places the arm cannot reach is
    refused first (:class:`vgp.exec.reach.UnreachableScenario`, naming them).
    """
    wall0 = time.perf_counter()
    sim = PortSimulation.for_plan(scenario, plan, options)
    try:
        check_port_reachable(scenario, sim.layout, sim.options.motion)
        sim.check_plan_reachable(plan)
        schedule = PortEvents(events, seed) if events is not None else None
        log: list[Event] = schedule.start(sim) if schedule else []
        before = ((lambda i, a: schedule.before_step(sim, i, a)) if schedule is not None
                  else None)
        results = _run(sim, sim.execute, plan, before, log, stop_on_failure, observer)
        state = sim.world_state()
        completed = len(results) == len(plan) and all(r.ok for r in results)
        return ExecutionReport(
            tuple(results), tuple(log), state, sim.goal_reached(state), completed,
            sum(r.travel_mm for r in results), sim.data.time, time.perf_counter() - wall0,
            tuple(sim.ship_arrivals), sim.body_poses(),
        )
    finally:
        sim.close()


def execute_scenario(
    scenario: Scenario,
    plan: Sequence[ActionLike],
    seed: int = 0,
    events: EventConfig | PortEventConfig | None = None,
    options: SimOptions | None = None,
    stop_on_failure: bool = True,
    observer: ExecutionObserver | None = None,
) -> ExecutionReport[WorldState] | ExecutionReport[PortWorldState]:
    """Either domain's executor, chosen by the scenario's type."""
    if isinstance(scenario, PortScenario):
        if events is not None and not isinstance(events, PortEventConfig):
            raise TypeError("a port scenario takes PortEventConfig events")
        return execute_port_plan(scenario, plan, seed, events, options, stop_on_failure,
                                 observer)
    if events is not None and not isinstance(events, EventConfig):
        raise TypeError("a mixed-pieces scenario takes EventConfig events")
    return execute_plan(scenario, plan, seed, events, options, stop_on_failure,
                        observer=observer)
