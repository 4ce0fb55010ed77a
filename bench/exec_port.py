"""Port execution benchmark: wall time per transfer, real-time factor, travel, render cost.

Runs a port scenario's plan (the planner's, or ``--plan FILE``) through
:func:`vgp.exec.executor.execute_port_plan` a few times, then times rendering both cameras
(the cost of a ``vgp execute --video`` frame).

    .venv/bin/python bench/exec_port.py [problems/port/small.yaml] [--plan FILE] [--runs 3]
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported (headless rendering)

import argparse
import statistics
import time

from vgp.exec.executor import execute_port_plan
from vgp.exec.port_scene import PERSPECTIVE_CAMERA, TOP_CAMERA
from vgp.exec.port_sim import PortSimulation
from vgp.model.plan import read_plan
from vgp.model.port import PortScenario
from vgp.planning import PlanOptions, load, load_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", default="problems/port/small.yaml")
    ap.add_argument("--plan", help="IPC plan file (default: plan with gps)")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--frame-size", default="480x360")
    args = ap.parse_args()
    sc = load_scenario(args.scenario)
    assert isinstance(sc, PortScenario), "a port scenario"
    if args.plan:
        plan, cost = read_plan(args.plan), None
    else:
        t = time.perf_counter()
        out = plan(load([args.scenario]), PlanOptions(time_limit=60))
        plan, cost = out.plan, out.cost
        print(f"planning: {out.status}, {len(plan)} steps, cost {cost}, "
              f"{time.perf_counter() - t:.2f} s")
    walls, rtfs = [], []
    for _ in range(args.runs):
        rep = execute_port_plan(sc, plan)
        walls.append(rep.wall_s)
        rtfs.append(rep.sim_s / rep.wall_s)
    moves = [s for s in rep.steps if s.travel_mm > 0]
    print(f"execution: goal reached {rep.goal_reached}, {len(rep.steps)} steps, "
          f"{rep.sim_s:.1f} s simulated, wall {statistics.median(walls):.2f} s "
          f"(median of {args.runs}), RTF {statistics.median(rtfs):.0f}")
    print(f"per transfer: wall median {statistics.median(s.wall_s for s in moves):.3f} s, "
          f"max {max(s.wall_s for s in moves):.3f} s (n={len(moves)}), "
          f"{statistics.mean(s.duration_s for s in moves):.1f} s simulated, "
          f"{statistics.mean(s.travel_mm for s in moves):.0f} mm tool travel, "
          f"max tool error {max(s.tcp_error_mm for s in rep.steps):.2f} mm")
    print(f"travel: planned cost {cost} (model: straight lines between cells), measured "
          f"{rep.measured_travel_mm:.0f} mm (up, across, down)")
    w, h = (int(v) for v in args.frame_size.split("x"))
    sim = PortSimulation(sc)
    for cam in (TOP_CAMERA, PERSPECTIVE_CAMERA):
        sim.render(cam, w, h)  # warm up the context
    n, t = 20, time.perf_counter()
    for _ in range(n):
        sim.render(TOP_CAMERA, w, h)
        sim.render(PERSPECTIVE_CAMERA, w, h)
    print(f"render: {1000 * (time.perf_counter() - t) / n:.0f} ms per video frame "
          f"(both cameras at {w}x{h})")
    sim.close()


if __name__ == "__main__":
    main()
