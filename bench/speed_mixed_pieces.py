"""Planner speed on mixed pieces: the rules' first plan on 8x8 boards (issue 3 target b, time),
replanning with a reused grounding (issue 6: at most 50 ms), and with versus without rules
(issue 3 target e: nodes and time).

    .venv/bin/python bench/speed_mixed_pieces.py [--seeds N] [--bare-limit S] [--no-bare]

Per instance set (8x8, blocks x letters): the first plan's time as ``vgp solve --json`` reports
it (``time_s``: the engine's wall time, grounding + search + shortcutting, validation not
included), the CPU time of the same call without validation (process time: on a loaded
machine wall time is mostly waiting), the grounding's CPU time alone, cost and nodes; the
replanning time with a reused grounding (``vgp.planning.PlanningSession``) from the goal with three
blocks mixed; then the bare engine (no rules, ``gbfs`` and ``dfs``, no shortcutting) on the
same boards under a time limit (its time includes grounding). Load averages are printed
before and after: the machine is shared. Not a test.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

from vgp.gps import ground
from vgp.gps.status import Status
from vgp.model.mixed_pieces import generate
from vgp.planning import (
    PlanningSession,
    PlanOptions,
    Problem,
    domain_file,
    plan,
    task_from_data,
)
from vgp.replan.disturb import mixed_grid
from vgp.rules import RuleSet, load_rules, rules_for_domain

SETS = ((20, 3), (20, 12), (30, 8), (40, 3), (40, 12))


def load_avg() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def timed(fn: Callable[[], Any]) -> tuple[Any, float, float]:
    """``fn()``, its wall time and its CPU time (this process)."""
    w, c = time.monotonic(), time.process_time()
    out = fn()
    return out, time.monotonic() - w, time.process_time() - c


def stats(xs: list[float]) -> str:
    return f"median {1000 * statistics.median(xs):6.1f}  max {1000 * max(xs):6.1f}"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--size", type=int, default=8)
    ap.add_argument("--bare-limit", type=float, default=10.0)
    ap.add_argument("--no-bare", action="store_true", help="skip the engine without rules")
    ap.add_argument("--scale", action="store_true",
                    help="also the first plan on larger boards (20x20, 30x30), one seed each")
    args = ap.parse_args()
    domain = domain_file("mixed_pieces")
    rules_path = rules_for_domain(domain)
    assert rules_path is not None
    rules = load_rules(rules_path, domain)
    n = args.size
    print(f"load before: {load_avg()}  ({os.cpu_count()} cores)")
    # Warm-up: imports and first-call costs are not the planner's.
    warm = generate(n, n, 30, 8, 99)
    plan(Problem(domain, task_from_data(domain, warm.problem()), warm.problem()),
         PlanOptions(rules=rules, time_limit=None))
    print(f"{n}x{n} boards, rules {rules_path.name}, strategy dfs; times in ms")
    for blocks, letters in SETS:
        wall, cpu, gcpu, costs, nodes, valid = [], [], [], [], [], 0
        bare: dict[str, list[tuple[int | None, int, float]]] = {"gbfs": [], "dfs": []}
        replan_cpu: list[float] = []
        for seed in range(args.seeds):
            sc = generate(n, n, blocks, letters, seed)
            data = sc.problem()
            problem = Problem(domain, task_from_data(domain, data), data)
            out = plan(problem, PlanOptions(rules=rules, time_limit=None))
            valid += out.valid
            wall.append(out.time_s)  # what `vgp solve --json` reports as time_s
            costs.append(out.cost or 0)
            nodes.append(out.nodes or 0)
            task = problem.task
            _, _, c = timed(partial(plan, problem, PlanOptions(rules=rules, time_limit=None,
                                                               validate=False)))
            cpu.append(c)  # the same call as `vgp solve`, validation left out
            _, _, g = timed(partial(ground, task))
            gcpu.append(g)
            session = PlanningSession(cache_groundings=True)
            replan_options = PlanOptions(rules=rules, time_limit=None, validate=False)
            plan(problem, replan_options, session)
            for k in range(3):
                state = mixed_grid(sc, sc.goal, 3, seed * 10 + k)
                replan = sc.problem(state, arm=(k, n - 1 - k))
                _, _, c = timed(partial(plan, Problem.from_data(domain, replan), replan_options,
                                        session))
                replan_cpu.append(c)
            if not args.no_bare:
                for strategy in ("gbfs", "dfs"):
                    res, w, _ = timed(partial(plan, task, strategy, args.bare_limit,
                                              improve=False))
                    ok = res.status is Status.SOLVED
                    bare[strategy].append((res.cost if ok else None, res.nodes, w))
        print(f"\n{blocks} blocks, {letters} letters, {args.seeds} seeds: {valid} valid")
        print(f"  first plan  time_s (wall) {stats(wall)}   cpu {stats(cpu)}")
        print(f"  grounding   cpu {stats(gcpu)}")
        print(f"  replan (goal with 3 blocks mixed, grounding reused) cpu {stats(replan_cpu)}")
        print(f"  rules + dfs   cost {statistics.mean(costs):7.0f}  nodes "
              f"{statistics.mean(nodes):7.0f}  time {1000 * statistics.mean(wall):8.1f}")
        for strategy, rs in bare.items():
            if not rs:
                continue
            solved = [r for r in rs if r[0] is not None]
            cost = (f"{statistics.mean(r[0] for r in solved if r[0] is not None):7.0f}"
                    if solved else "      -")
            print(f"  no rules {strategy:4} cost {cost}  nodes "
                  f"{statistics.mean(r[1] for r in rs):7.0f}  time "
                  f"{1000 * statistics.mean(r[2] for r in rs):8.1f}  solved {len(solved)}/"
                  f"{len(rs)} within {args.bare_limit:g} s")
    if args.scale:
        scale(domain, rules)
    print(f"\nload after: {load_avg()}")


def scale(domain: Path, rules: RuleSet) -> None:
    """The ground engine's reach: grounding arm moves is quadratic in the cells (8x8: 4032
    actions, 30x30: 809,100, 200x200: 1.6e9, beyond the 2e6 cap: issue 3 target c needs
    lifted search, not done)."""
    print("\nlarger boards, rules + dfs, one seed (time_s wall / cpu, seconds):")
    for n, blocks in ((20, 100), (30, 225)):
        sc = generate(n, n, blocks, 12, 1)
        data = sc.problem()
        problem = Problem(domain, task_from_data(domain, data), data)
        _, _, g = timed(partial(ground, problem.task))
        out, _, c = timed(partial(plan, problem, PlanOptions(rules=rules, time_limit=None,
                                                             validate=False)))
        print(f"  {n}x{n}, {blocks} blocks: {out.status}, cost {out.cost}, nodes {out.nodes}, "
              f"time_s {out.time_s:.2f}, cpu {c:.2f} (grounding alone {g:.2f})")


if __name__ == "__main__":
    main()
