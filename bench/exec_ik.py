"""IK benchmark: success rate and solve time over random reachable board and port targets.

Board targets: tool-down poses uniformly over an 8x8 board of 5 cm cells (the largest board the
layout places in front of the arm without moving it) at heights from grasp to safe height.
Port targets: the poses a port transfer asks for (grasp on a container's top, release just
above its support, the safe height over it), on random stacks at every tier and on the ship's
deck slots, over the port layouts execution builds: the paper's Fig. 1 port (``vgp generate
port`` defaults, 10 cm cells, 2 bays x 4 columns x 3 tiers, small and large containers), the
tests' tiny port (8 cm cells, a large container), a deeper 3 x 5 x 4 port of 8 cm cells, and
a Caserta BRP 3x3 bay (5 cm cells, five tiers, nine deck slots).
Modes: ``warm`` starts each solve from the previous solution (what execution does), ``cold``
from the fixed elbow-up seeds only, ``random-yaw`` (board only) adds a random tool yaw.
Each group is reported on its own and all are pooled ("combined"). Issue targets: >= 99.9 %
success, <= 1 ms median.

    .venv/bin/python bench/exec_ik.py [--n 1000] [--port-n 1000] [--seed 0]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from vgp.exec.ik import IKError, solve_ik, tool_down_pose
from vgp.exec.motion import MotionOptions, safe_height_m
from vgp.exec.robot import ArmModel, FloatArray
from vgp.model.brp import brp_scenario
from vgp.model.port import Cell, Container, PortScenario, PortState, Size, generate_port
from vgp.world.layout import BoardLayout
from vgp.world.port_layout import PortLayout

Point = tuple[float, float, float]


def board_targets(layout: BoardLayout, n: int, seed: int) -> list[Point]:
    rng = np.random.default_rng(seed)
    half_x, half_y = layout.depth_m / 2, layout.width_m / 2
    z_lo = layout.top_z_m + layout.block_size_m - 0.001
    z_hi = safe_height_m(layout, MotionOptions())
    return [
        (layout.centre_x_m + rng.uniform(-half_x, half_x),
         layout.centre_y_m + rng.uniform(-half_y, half_y),
         rng.uniform(z_lo, z_hi))
        for _ in range(n)
    ]


def _tiny_port() -> PortScenario:
    """tests/exec/conftest.py's TINY_PORT: one bay of four columns, L large on A and B."""
    c = (Container("A", Size.SMALL), Container("B", Size.SMALL), Container("L", Size.LARGE),
         Container("S", Size.SMALL))
    state = PortState.make({"A": Cell(1, 1, 1), "B": Cell(1, 1, 2), "L": Cell(1, 2, 1)}, ["S"])
    return PortScenario("tiny-port", 1, 4, 2, 0.08, generate_port(0).cost, c, state,
                        retrievals=("A",))


def port_layouts() -> list[tuple[str, PortLayout]]:
    fig1 = generate_port(0)  # 2 bays x 4 columns x 3 tiers, 10 cm, ship slots 2 + 1 + 2
    deep = generate_port(0, depth=3, width=5, max_height=4, cell_size=0.08, in_port=10,
                         on_ship=2, large=3, returns=1, retrievals=3)
    brp = brp_scenario([[3, 7, 1], [2, 6, 5], [8, 9, 4]], "data3-3-1")  # 9 retrievals
    return [
        ("fig1 2x4x3 10cm", PortLayout.for_scenario(fig1)),
        ("tiny 1x4x2 8cm", PortLayout.for_scenario(_tiny_port(), ship_slots=2)),
        ("deep 3x5x4 8cm", PortLayout.for_scenario(deep)),
        ("brp 1x3x5 5cm", PortLayout.for_scenario(brp)),
    ]


def port_targets(n: int, seed: int) -> tuple[list[Point], list[Point]]:
    """(stack targets, ship targets): about three quarters on stacks, the rest on the deck."""
    rng = np.random.default_rng(seed + 100)
    mo = MotionOptions()
    layouts = port_layouts()
    stacks: list[Point] = []
    ship: list[Point] = []
    for _ in range(n):
        _, lay = layouts[int(rng.integers(len(layouts)))]
        on_ship = rng.random() < 0.25
        size = Size.LARGE if (lay.width >= 2 and rng.random() < 0.4) else Size.SMALL
        half_z = lay.half_extents(size)[2]
        if on_ship:
            centre = lay.slot_centre(int(rng.integers(lay.ship_slots)))
        else:
            last = lay.width - (2 if size is Size.LARGE else 1) + 1
            anchor = Cell(int(rng.integers(1, lay.depth + 1)),
                          int(rng.integers(1, lay.max_height + 1)),
                          int(rng.integers(1, last + 1)))
            centre = lay.centre(size, anchor)
        phase = int(rng.integers(3))
        top = centre[2] + half_z
        z = (top - mo.grasp_press_m, top + mo.place_gap_m,
             lay.safe_height_m(mo.clearance_m))[phase]
        (ship if on_ship else stacks).append((centre[0], centre[1], z))
    return stacks, ship


@dataclass
class Tally:
    times_ms: list[float] = field(default_factory=list)
    iterations: list[int] = field(default_factory=list)
    fails: int = 0
    worst_mm: float = 0.0

    def add(self, other: Tally) -> None:
        self.times_ms += other.times_ms
        self.iterations += other.iterations
        self.fails += other.fails
        self.worst_mm = max(self.worst_mm, other.worst_mm)

    def line(self, name: str) -> str:
        n = len(self.times_ms)
        return (f"{name:<26} n={n:<5} success {100 * (n - self.fails) / n:6.2f} %  "
                f"median {statistics.median(self.times_ms):.3f} ms  "
                f"p95 {float(np.percentile(self.times_ms, 95)):.3f} ms  "
                f"max {max(self.times_ms):.3f} ms  "
                f"median iterations {statistics.median(self.iterations or [0]):.0f}  "
                f"worst residual {self.worst_mm:.4f} mm")


def run(mode: str, arm: ArmModel, pts: Sequence[Point], seed: int) -> Tally:
    rng = np.random.default_rng(seed + 1)
    tally = Tally()
    q: FloatArray | None = None
    for p in pts:
        yaw = rng.uniform(-math.pi, math.pi) if mode == "random-yaw" else 0.0
        target = tool_down_pose(p, yaw)
        t0 = time.perf_counter()
        try:
            sol = solve_ik(arm, target, None if mode == "cold" else q)
        except IKError:
            tally.fails += 1
            tally.times_ms.append(1000 * (time.perf_counter() - t0))
            continue
        tally.times_ms.append(1000 * (time.perf_counter() - t0))
        tally.iterations.append(sol.iterations)
        tally.worst_mm = max(tally.worst_mm, 1000 * sol.residual_position_m)
        q = sol.q
    return tally


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--n", type=int, default=1000, help="board targets")
    ap.add_argument("--port-n", type=int, default=1000, help="port targets (stacks and ship)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    arm = ArmModel()
    layout = BoardLayout.for_board(8, 8, 0.05)
    board = board_targets(layout, args.n, args.seed)
    stacks, ship = port_targets(args.port_n, args.seed)
    print(f"board 8x8 x 0.05 m, x {layout.centre_x_m - layout.depth_m / 2:.3f}.."
          f"{layout.centre_x_m + layout.depth_m / 2:.3f} m, y +-{layout.width_m / 2:.3f} m")
    for name, lay in port_layouts():
        x0, x1, y0, y1 = lay.extent_xy()
        print(f"port {name}: x {x0:.3f}..{x1:.3f} m, y {y0:.3f}..{y1:.3f} m, "
              f"safe height {lay.safe_height_m(MotionOptions().clearance_m):.3f} m, "
              f"{lay.ship_slots} deck slots")
    for mode in ("warm", "cold", "random-yaw"):
        b = run(mode, arm, board, args.seed)
        print(b.line(f"{mode} board"))
        if mode == "random-yaw":
            continue
        s, sh = run(mode, arm, stacks, args.seed), run(mode, arm, ship, args.seed)
        print(s.line(f"{mode} port stacks"))
        print(sh.line(f"{mode} port ship"))
        port = Tally()
        port.add(s)
        port.add(sh)
        print(port.line(f"{mode} port (all)"))
        port.add(b)
        print(port.line(f"{mode} combined"))


if __name__ == "__main__":
    main()
