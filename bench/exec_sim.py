"""Simulation benchmark: real-time factor without rendering, and wall time per pick-and-place.

Scenes: a 5x5 board of 5 cm cells with 12 blocks (``--rows/--cols/--blocks`` to change).
``idle``: the arm holds still for 10 s of simulated time (resting boxes dominate; NOTES.md).
``pick-and-place``: N random pick-and-places (move-arm, pick, move-arm, place) into empty
cells, run as plan steps through :class:`vgp.exec.sim.Simulation`, so IK, trajectory
generation and the Python control loop are included. Each runs with MuJoCo's sleep on (the
scene's default) and off. Issue target: RTF >= 20 on 2 cores (MuJoCo is single-threaded here).
The RTF is given on the wall clock and on this process's CPU time: on a shared machine the
first falls with the load average (printed beside it), the second much less.

    .venv/bin/python bench/exec_sim.py [--pick-places 10] [--seed 0]
    .venv/bin/python bench/exec_sim.py --rows 8 --cols 8 --blocks 40 --sleep-on-only --no-render
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported (headless rendering)

import argparse
import random
import statistics
import time
from collections.abc import Sequence

import mujoco
import numpy as np

from vgp.exec.scene import TOP_CAMERA
from vgp.exec.sim import Simulation
from vgp.model.mixed_pieces import Cell, cell_name, generate
from vgp.model.plan import Action

BOARD = {"rows": 5, "cols": 5, "blocks": 12}


def make_sim(seed: int, sleep: bool) -> Simulation:
    sc = generate(BOARD["rows"], BOARD["cols"], BOARD["blocks"], 6, seed=seed)
    sim = Simulation.from_scenario(sc)
    if not sleep:
        sim.model.opt.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_SLEEP)
    return sim


def idle_rtf(seed: int, sleep: bool, seconds: float = 10.0) -> float:
    sim = make_sim(seed, sleep)
    t0, s0 = time.perf_counter(), sim.data.time
    sim.settle(seconds)
    return (sim.data.time - s0) / (time.perf_counter() - t0)


def random_pick_place(grid: Sequence[Sequence[str | None]], arm: Cell | None,
                      rng: random.Random) -> tuple[Cell, Cell, str, list[Action]]:
    """A random block moved to a random empty cell: (source, target, letter, the four steps
    from the arm's cell, or from the source when the arm is nowhere yet)."""
    full = [(r, c) for r, row in enumerate(grid) for c, t in enumerate(row) if t]
    empty = [(r, c) for r, row in enumerate(grid) for c, t in enumerate(row) if not t]
    src, dst = rng.choice(full), rng.choice(empty)
    letter = grid[src[0]][src[1]] or ""
    start = arm or src
    return src, dst, letter, [
        Action("move-arm", (cell_name(start), cell_name(src))),
        Action("pick", (letter.lower(), cell_name(src))),
        Action("move-arm", (cell_name(src), cell_name(dst))),
        Action("place", (letter.lower(), cell_name(dst))),
    ]


def pick_and_places(seed: int, sleep: bool,
                    n: int) -> tuple[float, float, list[float], list[str]]:
    """N random pick-and-places: RTF on the wall clock, RTF on this process's CPU time (what
    a shared machine's load does not change much), wall per pick-and-place, failures."""
    sim = make_sim(seed, sleep)
    sim.settle(1.0)  # let the boxes come to rest (and fall asleep) as between real steps
    rng = random.Random(seed)
    wall_per_pp: list[float] = []
    failures: list[str] = []
    sim_s, wall_s, cpu_s = 0.0, 0.0, 0.0
    step = 0
    for _ in range(n):
        ws = sim.world_state()
        _, _, _, actions = random_pick_place(ws.grid, sim.arm_cell, rng)
        t0, c0, s0 = time.perf_counter(), time.process_time(), sim.data.time
        for a in actions:
            res = sim.execute(step, a)
            step += 1
            if not res.ok:
                failures.append(f"{res.action}: {res.message}")
        wall = time.perf_counter() - t0
        cpu_s += time.process_time() - c0
        wall_per_pp.append(wall)
        sim_s += sim.data.time - s0
        wall_s += wall
    return sim_s / wall_s, sim_s / cpu_s, wall_per_pp, failures


def render_ms(seed: int, size: int = 480, frames: int = 10) -> float:
    sim = make_sim(seed, True)
    sim.render(TOP_CAMERA, size, size, show_arm=False)  # context creation excluded
    t0 = time.perf_counter()
    for _ in range(frames):
        sim.render(TOP_CAMERA, size, size, show_arm=False)
    ms = 1000 * (time.perf_counter() - t0) / frames
    sim.close()
    return ms


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pick-places", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--rows", type=int, default=5)
    ap.add_argument("--cols", type=int, default=5)
    ap.add_argument("--blocks", type=int, default=12)
    ap.add_argument("--no-render", action="store_true", help="skip the rendering timing")
    ap.add_argument("--sleep-on-only", action="store_true",
                    help="skip the runs with MuJoCo's sleep off (default: both)")
    args = ap.parse_args(argv)
    BOARD.update(rows=args.rows, cols=args.cols, blocks=args.blocks)
    print(f"scene: {args.rows}x{args.cols} board of 5 cm cells, {args.blocks} blocks, "
          "timestep 2 ms, no rendering")
    for sleep in (True,) if args.sleep_on_only else (True, False):
        tag = "sleep on " if sleep else "sleep off"
        print(f"{tag}  idle RTF {idle_rtf(args.seed, sleep):7.1f}x")
        rtf, rtf_cpu, walls, fails = pick_and_places(args.seed, sleep, args.pick_places)
        print(f"{tag}  pick-and-place RTF {rtf:7.1f}x (on CPU time {rtf_cpu:.1f}x, load "
              f"{os.getloadavg()[0]:.1f})  wall per pick-and-place: median "
              f"{1000 * statistics.median(walls):.1f} ms, max {1000 * max(walls):.1f} ms "
              f"(n={len(walls)}, failed steps {len(fails)})")
        for f in fails:
            print(f"    failed: {f}")
    if not args.no_render:
        print(f"render top view 480x480 (egl): {render_ms(args.seed):.1f} ms a frame")
    print(f"numpy {np.__version__}, mujoco {mujoco.__version__}")


if __name__ == "__main__":
    main()
