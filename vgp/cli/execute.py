"""``vgp execute``: plan (or read a plan), run it on the simulated arm, report against the goal.

Registered by :mod:`vgp.cli.main` through :func:`add_parser`. This module imports neither
MuJoCo nor Pinocchio nor OpenCV at import time (``vgp --help`` stays fast): they load in
:func:`run_execute`. Exit codes follow the CLI: 0 when the goal holds in the simulated world,
1 when it does not (or no plan was found), 2 on bad input (raised as :class:`InputError` or
another :class:`VgpError`, e.g. an IK failure found before the arm moves).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from vgp.cli.argtypes import add_time_limits, positive_float, seed
from vgp.errors import InputError, VgpError
from vgp.exec.video import Frames

if TYPE_CHECKING:
    from vgp.exec.events import EventConfig, PortEventConfig
    from vgp.exec.executor import ExecutionReport, Scenario
    from vgp.exec.motion import ActionLike
    from vgp.exec.physics import ArmSimulation, StepResult
    from vgp.exec.port_sim import PortWorldState
    from vgp.exec.sim import WorldState
    from vgp.model.plan import Action

    AnyReport = ExecutionReport[WorldState] | ExecutionReport[PortWorldState]

EXIT_OK, EXIT_NOT_REACHED, EXIT_BAD_INPUT = 0, 1, 2

_MIXED_EVENTS = {"move": "p_move", "swap": "p_swap", "remove": "p_remove",
                 "vacuum": "p_vacuum_loss", "drift": "drift_rad_s", "offset": "move_offset_m"}
_PORT_EVENTS = {"knock": "p_knock", "vacuum": "p_vacuum_loss", "drift": "drift_rad_s"}
_COST_RE = re.compile(r"^\s*;\s*cost\s*=\s*(-?\d+(?:\.\d+)?)")


def _frame_size(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"(\d+)x(\d+)", text.strip())
    if not m or not (16 <= int(m[1]) <= 1280 and 16 <= int(m[2]) <= 1280):
        raise argparse.ArgumentTypeError(f"expected WxH between 16x16 and 1280x1280, not {text!r}")
    return int(m[1]), int(m[2])


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``execute`` to the CLI's subparsers (the caller has set their parser class)."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "execute", help="run a plan on the simulated arm (MuJoCo) and check the goal",
        description="Plan for SCENARIO.yaml with vgp's planner (or read --plan FILE), execute "
        "the plan headless on the simulated arm, print each step's result and the final state "
        "read back from the simulator against the goal. Exit 0 when the goal is reached, 1 "
        "when it is not, 2 on bad input or an unreachable plan.")
    p.add_argument("scenario", metavar="SCENARIO.yaml", help="mixed_pieces or port scenario")
    p.add_argument("--plan", metavar="FILE", help="IPC plan file, checked against the scenario "
                   "before it runs (default: plan with gps)")
    p.add_argument("--unchecked", action="store_true",
                   help="run a --plan even where it is no valid plan of the scenario (to "
                   "watch it fail)")
    p.add_argument("--video", metavar="OUT.mp4",
                   help="write an mp4 of the perspective and top cameras side by side")
    p.add_argument("--png-dir", metavar="DIR",
                   help="write a snapshot of both cameras before the plan and after each step")
    p.add_argument("--seed", type=seed, default=0, help="seed of the exogenous events")
    p.add_argument("--events", metavar="SPEC", default="",
                   help="exogenous events as NAME=VALUE,...: mixed pieces move, swap, remove, "
                   "vacuum (probabilities per step), drift (rad/s), offset (m); port knock, "
                   "vacuum, drift. Default: none")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_time_limits(p, 60.0, "planning seconds, loading included, after start-up, without "
                    "--plan")
    p.add_argument("--fps", type=positive_float, default=10.0, help="video frames per simulated "
                   "second, played back at that rate (default 10; each frame renders both "
                   "cameras, about 60 ms at 480x360)")
    p.add_argument("--frame-size", type=_frame_size, default=(480, 360), metavar="WxH",
                   help="size of each camera's image (default 480x360)")
    p.set_defaults(func=run_execute)
    return p


# ---- inputs --------------------------------------------------------------------------------


def _events(spec: str, scenario: Scenario) -> EventConfig | PortEventConfig | None:
    from vgp.exec.events import EventConfig, PortEventConfig
    from vgp.model.port import PortScenario

    if not spec.strip():
        return None
    port = isinstance(scenario, PortScenario)
    names = _PORT_EVENTS if port else _MIXED_EVENTS
    values: dict[str, float] = {}
    for item in spec.split(","):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in names:
            raise InputError(f"--events: expected NAME=VALUE with NAME one of "
                             f"{', '.join(names)} for a {'port' if port else 'mixed-pieces'} "
                             f"scenario, not {item.strip()!r}")
        try:
            values[names[key]] = float(value)
        except ValueError:
            raise InputError(f"--events: {key}: not a number: {value.strip()!r}") from None
    try:
        return PortEventConfig(**values) if port else EventConfig(**values)
    except ValueError as e:
        raise InputError(f"--events: {e}") from None


def _plan_file(path: str) -> tuple[list[Action], list[int], float | None]:
    """The plan, each action's line number, and the ``; cost = N`` footer's value if any."""
    from vgp.files import read_text
    from vgp.model.plan import parse_plan_lines

    text = read_text(path).splitlines()
    plan = parse_plan_lines(text, path)  # InputError with file:line for a malformed line
    lines, cost = [], None
    for i, raw in enumerate(text, start=1):
        if raw.split(";", 1)[0].strip():
            lines.append(i)
        elif m := _COST_RE.match(raw):
            cost = float(m[1])
    return plan, lines, cost


def _solve(scenario: Scenario, time_limit: float, started: float | None = None) -> Any:
    """The plan ``vgp solve SCENARIO --time-limit T`` gives: the one planning path, its limit
    counted from ``started`` (loading included)."""
    from vgp.planning import PlanOptions, load_scenario_problem, plan
    from vgp.planning.plan import check_fits

    problem = load_scenario_problem(scenario, time_limit)
    options = PlanOptions(time_limit=time_limit)
    if started is not None:
        check_fits(problem, options, started)
    return plan(problem, options, started=started)


def _check_plan(scenario: Scenario, plan: list[Action], lines: list[int], path: str,
                time_limit: float) -> None:
    """Refuse a plan file with a step that cannot run in the scenario (what ``vgp validate``
    rejects) before the arm moves, at that step's line. A plan whose every step runs but that
    stops short of the goal is run, with a warning: its end state is worth seeing."""
    from vgp.gps.replay import replay
    from vgp.planning import load_scenario_problem

    ok, _, why = replay(load_scenario_problem(scenario, time_limit).task, plan)
    if ok:
        return
    m = re.match(r"step (\d+): ", why)
    if m is None:
        sys.stderr.write(f"{path}: warning: the plan does not reach the goal: {why}\n")
        return
    raise InputError(f"not a valid plan of this scenario, not executed: {why} (--unchecked "
                     "runs it anyway)", path, lines[int(m[1]) - 1], 1)


# ---- frames --------------------------------------------------------------------------------


class _Observer:
    """Forwards the executor's callbacks to the frames and names the running step."""

    def __init__(self, frames: Frames, plan: Sequence[ActionLike]) -> None:
        self.frames, self.plan = frames, plan

    def started(self, sim: ArmSimulation) -> None:
        if self.plan:
            self.frames.before(0, self.plan[0])
        self.frames.started(sim)

    def stepped(self, sim: ArmSimulation, result: StepResult) -> None:
        self.frames.stepped(sim, result)
        if result.index + 1 < len(self.plan):
            self.frames.before(result.index + 1, self.plan[result.index + 1])


# ---- report --------------------------------------------------------------------------------


def _step_line(s: StepResult, total: int) -> str:
    head = f"step {s.index + 1:>3}/{total} {s.action}"
    if not s.ok:
        return f"{head}: FAILED ({', '.join(f.value for f in s.failures)}): {s.message}"
    return (f"{head}: ok, travel {s.travel_mm:.0f} mm, {s.duration_s:.2f} s simulated, "
            f"tool {s.tcp_error_mm:.1f} mm off")


def goal_lines(scenario: Scenario, report: AnyReport) -> list[str]:
    """The final state against the goal, item by item, in the scenario's terms."""
    from vgp.exec.port_moves import cell_token
    from vgp.exec.port_sim import PortWorldState
    from vgp.model.mixed_pieces import cell_name, grid_text
    from vgp.model.port import PortScenario

    fs = report.final_state
    out: list[str] = []
    if isinstance(scenario, PortScenario) and isinstance(fs, PortWorldState):
        pos, ship = fs.state.positions, set(fs.state.ship)
        for ins in scenario.inserts:
            now = pos.get(ins.container)
            want = "in the port" if ins.at is None else f"at {cell_token(ins.at)}"
            ok = now is not None and ins.at in (None, now)
            found = ("on the ship" if ins.container in ship else "lost") if now is None else (
                f"at {cell_token(now)}")
            out.append(f"  {'ok ' if ok else 'NOT'} insert {ins.container} {want} ({found})")
        for name in scenario.returns:
            out.append(f"  {'ok ' if name in ship else 'NOT'} return {name} to the ship")
        if scenario.retrievals:
            order = [n for n in report.ship_arrivals if n in scenario.retrievals]
            ok = order == list(scenario.retrievals)
            out.append(f"  {'ok ' if ok else 'NOT'} retrieve {', '.join(scenario.retrievals)} "
                       f"in this order (arrived: {', '.join(order) or 'none'})")
        out += [f"  misplaced {o.container} near {o.cell}: {o.why}" for o in fs.misplaced]
        out += [f"  lost {o.container} (off the port and the ship)" for o in fs.lost]
    elif not isinstance(scenario, PortScenario) and not isinstance(fs, PortWorldState):
        out.append("goal:")
        out += [f"  {row}" for row in grid_text(scenario.goal).splitlines()]
        for r, row in enumerate(scenario.goal):
            for c, goal_token in enumerate(row):
                if fs.grid[r][c] != goal_token:
                    out.append(f"  NOT {cell_name((r, c))}: goal {goal_token or '.'}, "
                               f"found {fs.grid[r][c] or '.'}")
        out += [f"  misplaced {o.letter} at {cell_name(o.cell) if o.cell else '?'} "
                f"({o.offset_mm:.0f} mm off)" for o in fs.misplaced]
        out += [f"  off the board: {o.letter}" for o in fs.off_board]
    if fs.held is not None:
        out.append(f"  still held: {fs.held}")
    return out


def run_execute(args: argparse.Namespace) -> int:
    """The ``execute`` command; see :func:`add_parser`."""
    wall0 = time.perf_counter()
    # the simulator (MuJoCo, Pinocchio: seconds) is start-up, not the input's time
    import vgp.exec.events
    import vgp.exec.executor  # noqa: F401
    from vgp.model.mixed_pieces import MixedPiecesScenario
    from vgp.model.port import PortScenario
    from vgp.planning import load_scenario
    from vgp.planning.budget import start_clock
    from vgp.planning.inputs import import_scenario_readers

    import_scenario_readers(rules=not args.plan)
    started = start_clock()
    scenario = load_scenario(args.scenario)
    if not isinstance(scenario, MixedPiecesScenario | PortScenario):
        raise InputError(f"execute runs mixed_pieces and port scenarios, not "
                         f"'{getattr(scenario, 'domain', '?')}'", args.scenario)
    domain = "port" if isinstance(scenario, PortScenario) else "mixed_pieces"
    events = _events(args.events, scenario)
    planned_cost: float | None
    planner: dict[str, Any]
    if args.plan:
        plan, lines, planned_cost = _plan_file(args.plan)
        planner = {"source": args.plan}
    else:
        limit = args.plan_time_limit if args.time_limit is None else min(
            args.plan_time_limit, args.time_limit)
        outcome = _solve(scenario, limit, started)
        planner = {"source": "gps", "status": str(outcome.status),
                   "time_s": round(outcome.time_s, 3)}
        if not outcome.solved:
            message = f"gps: {outcome.status}: {outcome.message}"
            if args.json:
                print(json.dumps({"goal_reached": False, "steps": [], "planned_cost": None,
                                  "measured_travel_mm": 0.0, "final_state": None,
                                  "planner": planner, "message": message,
                                  "wall_s": round(time.perf_counter() - wall0, 3)}))
            else:
                print(message)
            return EXIT_NOT_REACHED
        plan, lines, planned_cost = list(outcome.plan), [], outcome.cost
    plan_wall = time.perf_counter() - wall0

    from vgp.exec.executor import check_actions, execute_scenario
    from vgp.exec.physics import SimOptions

    for index, message in check_actions(scenario, plan)[:1]:
        if args.plan:
            raise InputError(message, args.plan, lines[index], 1)
        raise VgpError(f"the planner's step {index + 1} ({plan[index]}): {message}")
    if args.plan and not args.unchecked:
        _check_plan(scenario, plan, lines, args.plan, args.time_limit)

    frames = Frames(args.video, args.png_dir, args.frame_size, args.fps) if (
        args.video or args.png_dir) else None
    try:
        observer = _Observer(frames, plan) if frames is not None else None
        deadline = None if args.time_limit is None else started + args.time_limit
        report = execute_scenario(scenario, plan, args.seed, events,
                                  SimOptions(deadline=deadline), observer=observer)
    finally:
        if frames is not None:
            frames.close()
    wall = time.perf_counter() - wall0
    if args.json:
        out = report.as_dict()
        out.update({
            "scenario": args.scenario, "domain": domain, "planner": planner,
            "planned_cost": planned_cost, "plan_length": len(plan), "seed": args.seed,
            "execution_wall_s": out["wall_s"], "planning_wall_s": round(plan_wall, 3),
            "wall_s": round(wall, 3),
        })
        if len(report.steps) < len(plan) and all(s.ok for s in report.steps):
            out["stopped"] = (f"time limit reached after {len(report.steps)} of "
                              f"{len(plan)} steps")
        if frames is not None:
            from vgp.world.port_layout import container_labels

            out["video"] = frames.video
            out["video_frames"] = frames.frames
            out["png"] = frames.pngs
            if isinstance(scenario, PortScenario):  # the letter on each container's top
                out["labels"] = container_labels(c.name for c in scenario.containers)
        print(json.dumps(out, allow_nan=False))
    else:
        _print_report(scenario, report, plan, planned_cost, wall, frames)
    return EXIT_OK if report.goal_reached else EXIT_NOT_REACHED


def _print_report(scenario: Scenario, report: AnyReport, plan: Sequence[Action],
                  planned_cost: float | None, wall: float, frames: Frames | None) -> None:
    from vgp.cli.labels import label_mapping

    w = sys.stdout.write
    if frames is not None and (mapping := label_mapping(scenario)):
        w(mapping + "\n")
    for e in report.events:
        if e.before_step == 0 and e.kind.value == "drift":
            w(f"event: {e.description}\n")
    for s in report.steps:
        for e in report.events:
            if e.before_step == s.index and e.kind.value != "drift":
                w(f"event before step {s.index + 1}: {e.kind.value}: {e.description}\n")
        w(_step_line(s, len(plan)) + "\n")
    if len(report.steps) < len(plan):
        w(f"stopped after step {len(report.steps)} of {len(plan)}\n")
    w("final state (read back from the simulator):\n")
    w("".join(f"  {row}\n" for row in report.final_text.splitlines()))
    for line in goal_lines(scenario, report):
        w(line + "\n")
    cost = f"{planned_cost:g}" if planned_cost is not None else "unknown"
    w(f"goal {'reached' if report.goal_reached else 'NOT reached'}: {len(report.steps)} of "
      f"{len(plan)} steps run, planned cost {cost}, measured travel "
      f"{report.measured_travel_mm:.0f} mm, {report.sim_s:.1f} s simulated, {wall:.1f} s wall\n")
    if frames is not None and frames.video:
        w(f"video: {frames.video} ({frames.frames} frames)\n")
    if frames is not None and frames.pngs:
        w(f"snapshots: {len(frames.pngs)} PNG files in {frames.png_dir}\n")
