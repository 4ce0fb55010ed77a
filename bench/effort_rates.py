"""Calibrate the planning-effort model of :mod:`vgp.replan.effort` (how its constants were set).

Runs the experiment of ``vgp experiment --symbolic --seed 4 --episodes 3`` with every planner
call of the replanner recorded (its decision counts and its wall time), fits wall time on
``1, decisions`` per domain by least squares, and times the anytime improvement for the
budget standing for one second. Prints the fits beside the constants in use; it changes
nothing (the constants are fixed on purpose: re-measuring them at run time would bring the
machine's speed back into the decisions).

    .venv/bin/python bench/effort_rates.py
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from vgp.replan import domain, effort
from vgp.replan.experiment import Config, run_experiment, scenario_for
from vgp.replan.planbase import PlanBase


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seed", type=int, default=4)
    p.add_argument("--episodes", type=int, default=3)
    args = p.parse_args()
    calls: list[tuple[str, bool, int, float]] = []  # domain, anytime, decisions, wall
    plan_data = domain.plan_data

    def recorded(path: Path, data: Any, limit: float | None, anytime: bool = False,
                 budget: int | None = None) -> domain.PlanResult:
        res = plan_data(path, data, limit, anytime, budget)
        calls.append((path.stem, anytime, res.decisions, res.wall_s))
        return res

    domain.plan_data = recorded  # type: ignore[assignment]
    cfg = Config(episodes=args.episodes, seed=args.seed)
    with tempfile.TemporaryDirectory() as tmp, PlanBase(Path(tmp) / "p.sqlite") as base:
        run_experiment(cfg, base)
    domain.plan_data = plan_data  # type: ignore[assignment]
    print(f"{len(calls)} planner calls (seed {args.seed}, {args.episodes} episodes)")
    print(f"{'domain':<13s} {'calls':>5s} {'median dec':>10s} {'median ms':>9s} "
          f"{'fit ms/call':>11s} {'fit ms/dec':>10s}   in use: ms/call ms/dec")
    for name in sorted({c[0] for c in calls}):
        rows = [(d, w) for dom, anytime, d, w in calls if dom == name and not anytime]
        rows = rows[1:]  # the first call of a domain grounds it (untimed in the experiment)
        dec = np.array([d for d, _ in rows], float)
        wall = np.array([w for _, w in rows])
        (a, b), *_ = np.linalg.lstsq(np.c_[np.ones_like(dec), dec], wall, rcond=None)
        print(f"{name:<13s} {len(rows):>5d} {statistics.median(dec):>10.0f} "
              f"{1000 * statistics.median(wall):>9.1f} {1000 * a:>11.2f} {1000 * b:>10.3f}"
              f"   {1000 * effort.CALL_S:>14.1f} "
              f"{1000 * effort.DECISION_S.get(name, effort.DEFAULT_DECISION_S):.3f}")
    print("\nimprovement for the budget standing for 1 s, per scenario [s on the clock]:")
    for name in ("mixed_pieces", "port"):
        took = []
        for i in range(3):
            ad = scenario_for(name, cfg, i)
            ad.plan(ad.initial(), None, 10.0)  # ground first, as the experiment does
            t0 = time.monotonic()
            ad.plan(ad.initial(), None, 1.0, anytime=True)
            took.append(time.monotonic() - t0)
        print(f"  {name:<13s} budget {effort.improve_budget(name, 1.0):>6d}: "
              + ", ".join(f"{t:.2f}" for t in took))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
