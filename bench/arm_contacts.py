"""Execution you can trust (issue 19): contacts, displaced bodies and goals with a collidable arm.

Runs, with the arm's links, wrist and gripper collidable in MuJoCo and the executor watching
every 2 ms physics step:

* ``boards``: random pick-and-places (move-arm, pick, move-arm, place into an empty cell) on
  8x8 boards of 5 cm cells with 40 blocks (``vgp.model.mixed_pieces.generate``); the
  real-time factor without rendering is measured here (execution only);
* ``caserta``: Caserta bays (benchmarks/caserta, ``vgp import-brp``'s reading: one bay,
  max height T + 2) up to 6 tiers x 6 stacks, planned by gps;
* ``sweep``: the generator over seeds and sizes: every scenario is refused by the reach check
  (with the reason) or planned by gps and executed; a table by size counts refusals,
  executions, IKErrors, goals, deep contacts, simulated and wall seconds. Its executed
  scenarios are the ``ports`` part.

A pick-and-place is one container transfer (a port step) or the four steps of a board move.
Counted per pick-and-place: unintended contacts (arm or carried body with anything but the
target and the carried body's support) deeper than 1 mm, bodies other than the step's target
displaced by more than 5 mm or 2 deg, steps refused as unsafe, failed steps; per run: goal
reached, read back from the simulator.

    nice -n 5 .venv/bin/python bench/arm_contacts.py     # the issue's figures, ~1 h (load 12)
    .venv/bin/python bench/arm_contacts.py --quick       # a smoke run, ~2 min
    nice -n 5 .venv/bin/python bench/arm_contacts.py --sweep-only  # the sweep alone, ~30 min
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported (headless rendering)

import argparse
import math
import random
import signal
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vgp.errors import VgpError
from vgp.exec.executor import execute_port_plan
from vgp.exec.ik import IKError
from vgp.exec.physics import ArmSimulation, Failure, StepResult
from vgp.exec.port_moves import port_move
from vgp.exec.reach import port_reach_problems
from vgp.exec.sim import Simulation
from vgp.model.brp import read_caserta
from vgp.model.mixed_pieces import generate
from vgp.model.port import PortScenario, generate_port, port_scenario_to_yaml
from vgp.planning import PlanOptions, load, plan

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from bench.exec_sim import random_pick_place

ROOT = Path(__file__).resolve().parents[1]
DEEP_MM = 1.0
MOVED_MM, TURNED_DEG = 5.0, 2.0


@dataclass
class Tally:
    runs: int = 0
    goals: int = 0
    pick_places: int = 0
    contacts: int = 0
    deep: int = 0
    deepest_mm: float = 0.0
    displaced: int = 0
    unsafe: int = 0
    failed_steps: int = 0
    sim_s: float = 0.0
    wall_s: float = 0.0
    cpu_s: float = 0.0  # this process's CPU time (boards only): the RTF a shared machine keeps
    notes: list[str] = field(default_factory=list)

    def add_step(self, res: StepResult, displaced: list[str]) -> None:
        self.contacts += len(res.contacts)
        for c in res.contacts:
            self.deepest_mm = max(self.deepest_mm, c.depth_mm)
            if c.depth_mm > DEEP_MM:
                self.deep += 1
                self.notes.append(f"{res.action}: {c.describe()}")
        self.displaced += len(displaced)
        self.notes += [f"{res.action}: displaced {d}" for d in displaced]
        if Failure.UNSAFE in res.failures:
            self.unsafe += 1
        if not res.ok:
            self.failed_steps += 1
            self.notes.append(f"{res.action}: {res.message[:160]}")


def _turn_deg(a: Sequence[float], b: Sequence[float]) -> float:
    dot = abs(float(np.dot(np.asarray(a[3:7]), np.asarray(b[3:7]))))
    return math.degrees(2 * math.acos(min(1.0, dot)))


def displaced_bodies(before: dict[str, tuple[float, ...]], after: dict[str, tuple[float, ...]],
                     moved: set[str]) -> list[str]:
    """Bodies but ``moved`` (the step's target) that moved > 5 mm or turned > 2 deg."""
    out = []
    for name, p in before.items():
        if name in moved:
            continue
        q = after[name]
        mm = 1000 * math.dist(p[:3], q[:3])
        deg = _turn_deg(p, q)
        if mm > MOVED_MM or deg > TURNED_DEG:
            out.append(f"{name} by {mm:.1f} mm, {deg:.1f} deg")
    return out


class PortWatch:
    """Observer of a port run: every step's displaced bodies and its tally."""

    def __init__(self, scenario: PortScenario, tally: Tally) -> None:
        self.scenario, self.tally = scenario, tally
        self.poses: dict[str, tuple[float, ...]] = {}

    def started(self, sim: ArmSimulation) -> None:
        self.poses = sim.body_poses()

    def stepped(self, sim: ArmSimulation, result: StepResult) -> None:
        words = result.action.strip("()").split()
        move = port_move(self.scenario, words[0], words[1:])
        after = sim.body_poses()
        if move.moves:
            self.tally.pick_places += 1
            target = {f"container_{move.container.name}"}
            self.tally.add_step(result, displaced_bodies(self.poses, after, target))
        self.poses = after


def run_port(scenario: PortScenario, tally: Tally, time_limit: float,
             planner: str = "gps") -> str:
    """Plan (gps unless told) and execute; '' or why it did not run."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "s.yaml"
        path.write_text(port_scenario_to_yaml(scenario), encoding="utf-8")
        out = plan(load([str(path)]), PlanOptions(planner=planner, time_limit=time_limit))
    if not out.solved:
        return f"no plan ({out.status})"
    watch = PortWatch(scenario, tally)
    try:
        rep = execute_port_plan(scenario, out.plan, observer=watch)
    except IKError as e:
        return f"IKError: {e}"
    except VgpError as e:
        return f"refused: {e}"
    tally.runs += 1
    tally.goals += rep.goal_reached
    tally.sim_s += rep.sim_s
    tally.wall_s += rep.wall_s
    return ""


def run_board(seed: int, n: int, tally: Tally) -> None:
    """``n`` random pick-and-places on an 8x8 board with 40 blocks; the goal is every block
    where the simulation's own bookkeeping put it."""
    sc = generate(8, 8, 40, 6, seed=seed)
    sim = Simulation.from_scenario(sc)
    sim.settle(1.0)
    rng = random.Random(seed)
    step, ok_run = 0, True
    expected = [list(r) for r in sim.world_state().grid]
    wall = 0.0
    s0 = sim.data.time
    for _ in range(n):
        src, dst, letter, actions = random_pick_place(expected, sim.arm_cell, rng)
        tally.pick_places += 1
        for a in actions:
            before = sim.body_poses()
            held0 = sim.held.body.name if sim.held is not None else None
            target = sim.block_in(src) if a.name == "pick" else None
            t0, c0 = time.perf_counter(), time.process_time()
            res = sim.execute(step, a)
            wall += time.perf_counter() - t0
            tally.cpu_s += time.process_time() - c0
            step += 1
            held1 = sim.held.body.name if sim.held is not None else None
            moved = {x for x in (held0, held1, target.name if target else None) if x}
            tally.add_step(res, displaced_bodies(before, sim.body_poses(), moved))
            ok_run = ok_run and res.ok
        expected[dst[0]][dst[1]], expected[src[0]][src[1]] = letter, None
    ws = sim.world_state()
    tally.runs += 1
    tally.goals += ok_run and [list(r) for r in ws.grid] == expected and not ws.misplaced
    tally.sim_s += sim.data.time - s0
    tally.wall_s += wall
    sim.close()


SWEEP_SIZES = [(d, w, h, c) for d in (1, 2, 3) for w in (3, 4, 6, 8) for h in (2, 3, 4, 5)
               for c in (0.05, 0.08, 0.1)]


Size4 = tuple[int, int, int, float]


@dataclass
class Drawn:
    """One generator call of the sweep: its size, the scenario, what the reach check says."""

    size: Size4
    scenario: PortScenario
    problems: list[str]

    @property
    def refusal(self) -> str:
        """The generator's reason in kind ('' when it passed): what was out of reach."""
        if not self.problems:
            return ""
        kinds = sorted({"ship slot" if p.startswith("ship") else "port cell"
                        for p in self.problems})
        return " and ".join(kinds) + " out of reach"


def sweep(n: int, seed0: int) -> tuple[list[Drawn], int]:
    """Generator calls over seeds and sizes until ``n`` scenarios were generated, each with
    its reach check, and how many calls the generator's own argument checks refused (random
    counts that do not add up; drawn again)."""
    drawn: list[Drawn] = []
    rng = random.Random(seed0)
    bad_args, k = 0, 0
    while len(drawn) < n and k < 5 * n:
        d, w, h, c = rng.choice(SWEEP_SIZES)
        in_port = rng.randint(2, min(d * w * h - 1, 3 * d * w))
        k += 1
        try:
            sc = generate_port(seed0 + k, depth=d, width=w, max_height=h, cell_size=c,
                               in_port=in_port, on_ship=rng.randint(0, 2),
                               large=rng.randint(0, 1), returns=rng.randint(0, 1),
                               retrievals=rng.randint(0, 2))
        except VgpError:
            bad_args += 1
            continue
        drawn.append(Drawn((d, w, h, c), sc, port_reach_problems(sc)))
    return drawn, bad_args


@dataclass
class SweepRow:
    """The sweep's figures for one group of sizes (or all)."""

    generated: int = 0
    refused: Counter[str] = field(default_factory=Counter)
    executed: int = 0
    ik_errors: int = 0
    not_run: int = 0  # no plan within the limit, or refused at execution
    tally: Tally = field(default_factory=Tally)

    def line(self, label: str) -> str:
        t = self.tally
        refused = sum(self.refused.values())
        return (f"{label:<16} {self.generated:5d} {refused:7d} {self.executed:8d} "
                f"{self.ik_errors:7d} {t.goals:5d} {self.not_run:7d} {t.pick_places:6d} "
                f"{t.deep:8d} {t.displaced:9d} {t.failed_steps:6d} {t.sim_s:8.0f} "
                f"{t.wall_s:7.0f}")


SWEEP_HEAD = (f"{'sizes':<16} {'gen':>5} {'refused':>7} {'executed':>8} {'IKError':>7} "
              f"{'goal':>5} {'not run':>7} {'p&p':>6} {'> 1 mm':>8} {'displaced':>9} "
              f"{'failed':>6} {'sim s':>8} {'wall s':>7}")


def execute_sweep(drawn: Sequence[Drawn], time_limit: float, planner: str = "gps") -> SweepRow:
    """Plan and execute every scenario the reach check passed; print the table by
    depth x width and cell size, every refusal's reason and everything that went wrong."""
    rows: dict[str, SweepRow] = {}
    total = SweepRow()
    notes: list[str] = []
    stopped = ""
    try:
        for k, dr in enumerate(drawn):
            d, w, h, c = dr.size
            label = f"{d}x{w}, {100 * c:.0f} cm"
            row = rows.setdefault(label, SweepRow())
            for r in (row, total):
                r.generated += 1
            what = f"{dr.scenario.name} ({d}x{w}x{h}, {100 * c:.0f} cm cells)"
            if dr.refusal:
                for r in (row, total):
                    r.refused[dr.refusal] += 1
                notes.append(f"refused {what}: {dr.problems[0]}"
                             + (f" (+{len(dr.problems) - 1} more)" if len(dr.problems) > 1 else ""))
                continue
            one = Tally()
            why = run_port(dr.scenario, one, time_limit, planner)
            for r in (row, total):
                r.executed += not why
                r.ik_errors += why.startswith("IKError")
                r.not_run += bool(why) and not why.startswith("IKError")
                _merge(r.tally, one)
            if why:
                notes.append(f"{what}: {why[:200]}")
            elif one.goals != one.runs or one.deep or one.displaced or one.failed_steps:
                notes.append(f"{what}: goal {'reached' if one.goals else 'NOT reached'}; "
                             + "; ".join(one.notes[:3]))
            print(f"    [{k + 1}/{len(drawn)}] {what}: "
                  + (why[:120] if why else f"{one.pick_places} p&p, goal {bool(one.goals)}, "
                     f"> 1 mm {one.deep}, displaced {one.displaced}, failed steps "
                     f"{one.failed_steps}, sim {one.sim_s:.0f} s, wall {one.wall_s:.0f} s"),
                  flush=True)
    except KeyboardInterrupt:  # SIGINT, or SIGTERM (main): the table of what ran so far
        stopped = f" (stopped after {total.generated} of {len(drawn)})"
    print(SWEEP_HEAD)
    for label in sorted(rows):
        print(rows[label].line(label))
    print(total.line("total") + stopped)
    for reason, n in total.refused.most_common():
        print(f"    refused {n:4d}: {reason}")
    for note in notes:
        print(f"    {note}")
    return total


def _merge(into: Tally, t: Tally) -> None:
    for f in ("runs", "goals", "pick_places", "contacts", "deep", "displaced", "unsafe",
              "failed_steps", "sim_s", "wall_s"):
        setattr(into, f, getattr(into, f) + getattr(t, f))
    into.deepest_mm = max(into.deepest_mm, t.deepest_mm)
    into.notes += t.notes


def caserta_files(classes: Sequence[str], per_class: int) -> list[Path]:
    out = []
    for cls in classes:
        files = sorted((ROOT / "benchmarks" / "caserta" / cls).glob("*.dat"),
                       key=lambda p: int(p.stem.rsplit("-", 1)[1]))
        out += files[:per_class]
    return out


def report(name: str, t: Tally) -> None:
    rtf = t.sim_s / t.wall_s if t.wall_s else float("nan")
    print(f"{name:<9} runs {t.runs:3d}  goal {t.goals:3d}  pick-and-places {t.pick_places:5d}  "
          f"contacts {t.contacts:3d} (> 1 mm {t.deep:3d}, deepest {t.deepest_mm:5.1f} mm)  "
          f"displaced {t.displaced:3d}  unsafe {t.unsafe:3d}  failed steps {t.failed_steps:3d}  "
          f"RTF {rtf:5.1f}x" + (f" (on CPU time {t.sim_s / t.cpu_s:.1f}x, load "
                                f"{os.getloadavg()[0]:.1f})" if t.cpu_s else ""))
    for note in t.notes[:8]:
        print(f"    {note}")


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a smoke run (a few of each)")
    ap.add_argument("--seed", type=int, default=0, help="default: 0")
    ap.add_argument("--time-limit", type=float, default=180.0,
                    help="gps's limit per scenario [s] (default: 180)")
    ap.add_argument("--sweep", type=int, metavar="N", default=None,
                    help="generator calls of the sweep, each executed when it passes the reach "
                         "check (default: 240, 12 with --quick)")
    ap.add_argument("--sweep-only", action="store_true",
                    help="only the generator sweep (default: off)")
    ap.add_argument("--sweep-pick", metavar="I,J,...", default="",
                    help="execute only these of the sweep's scenarios (1-based, as its progress "
                         "lines number them; default: all)")
    ap.add_argument("--planner", choices=("gps", "fd"), default="gps",
                    help="planner of the sweep's scenarios (default: gps)")
    ap.add_argument("--caserta", type=int, metavar="N", default=None,
                    help="Caserta instances per class (default: 2 of 3x3, 4x4, 5x4, 6x6; 1 of "
                         "3x3, 4x4 with --quick; 0: none)")
    ap.add_argument("--boards", type=int, metavar="N", default=None,
                    help="8x8 boards of 100 random pick-and-places each (default: 7, 1 of 10 "
                         "with --quick)")
    args = ap.parse_args(argv)
    signal.signal(signal.SIGTERM, _interrupt)  # a stopped sweep still prints its table
    q = args.quick
    boards, per_board = (1, 10) if q else (7, 100)
    boards = boards if args.boards is None else args.boards
    classes = ["3x3", "4x4"] if q else ["3x3", "4x4", "5x4", "6x6"]
    per_class = (1 if q else 2) if args.caserta is None else args.caserta
    sweep_n = args.sweep if args.sweep is not None else (12 if q else 240)
    t_all = time.perf_counter()

    print(f"sweep: {sweep_n} scenarios from vgp generate port's generator over "
          f"{len(SWEEP_SIZES)} sizes (depth 1-3, width 3-8, max height 2-5, cells 5/8/10 cm); "
          "each refused by the reach check (with the reason) or planned by "
          f"{args.planner} (limit "
          f"{args.time_limit:.0f} s) and executed")
    drawn, bad_args = sweep(sweep_n, args.seed)
    print(f"    ({bad_args} calls refused by the generator's argument checks, drawn again)")
    if args.sweep_pick:
        picked = {int(i) for i in args.sweep_pick.split(",")}
        drawn = [dr for k, dr in enumerate(drawn, 1) if k in picked]
    swept = execute_sweep(drawn, args.time_limit, args.planner)
    print(f"sweep: {swept.generated} generated, {sum(swept.refused.values())} refused with "
          f"the reason, {swept.executed} executed, IKError in {swept.ik_errors}, "
          f"{swept.not_run} not run, goal reached in {swept.tally.goals}; wall "
          f"{time.perf_counter() - t_all:.0f} s")
    if args.sweep_only:
        return

    tallies = {"boards": Tally(), "ports": swept.tally, "caserta": Tally()}
    for k in range(boards):
        run_board(args.seed + k, per_board, tallies["boards"])
    for f in caserta_files(classes, per_class):
        sc = read_caserta(f)
        why = run_port(sc, tallies["caserta"], args.time_limit)
        if why:
            tallies["caserta"].notes.append(f"{f.name}: {why[:160]}")
    print("executed (arm collidable, contacts watched every physics step); ports: the "
          "sweep's executed scenarios")
    total = Tally()
    for name, t in tallies.items():
        report(name, t)
        _merge(total, t)
    total.notes.clear()  # each printed with its part
    total.sim_s = total.wall_s = 0.0  # the RTF is the boards' (execution only)
    report("total", total)
    print(f"RTF: boards' execution only, 8x8 with 40 blocks, no rendering (target >= 20x); "
          f"wall {time.perf_counter() - t_all:.0f} s in all")


if __name__ == "__main__":
    main()
