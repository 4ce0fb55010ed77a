"""Issue 3 target 4c: mixed pieces at scale with the lifted, rule-guided engine.

For each size: generate a board (``vgp.model.mixed_pieces.generate``, seeded), build the task
as ``vgp solve`` does (scenario -> ProblemData -> Task), plan with ``--strategy lifted``'s
engine and the shipped rules, and check the plan by replay. On 8x8 boards the ground engine
(rule-guided dfs, the default for small boards) runs beside it, to compare plan costs.

    .venv/bin/python bench/scale_mixed_pieces.py                     # 8x8, 50x50, 100x100, 200x200
    .venv/bin/python bench/scale_mixed_pieces.py --sizes 200:10000 --time-limit 600

Times are wall-clock seconds on a shared machine: give the load (``uptime``) with them.
"""

from __future__ import annotations

import argparse
import os
import time

from vgp.gps.engine import plan
from vgp.gps.lifted import plan_lifted
from vgp.model.mixed_pieces import generate
from vgp.planning import domain_file, task_from_data
from vgp.rules import RulePolicy, load_rules

RULES = domain_file("mixed_pieces").with_suffix(".rules")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", nargs="+", default=["8:30", "50:625", "100:2500", "200:10000"],
                    help="N:BLOCKS for an NxN board")
    ap.add_argument("--labels", type=int, default=12)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1])
    ap.add_argument("--time-limit", type=float, default=300.0)
    ap.add_argument("--ground-up-to", type=int, default=8, help="also run the ground engine "
                    "on boards up to this side")
    args = ap.parse_args()
    dpath = domain_file("mixed_pieces")
    rules = load_rules(RULES, dpath)
    print(f"load average {os.getloadavg()[0]:.2f}")
    print(f"{'board':>9} {'blocks':>6} {'seed':>4} {'load_s':>7} {'plan_s':>7} {'steps':>6} "
          f"{'cost':>9} {'valid':>5} {'ground_cost':>11} {'ground_s':>8}")
    for size in args.sizes:
        n, blocks = (int(x) for x in size.split(":"))
        for seed in args.seeds:
            start = time.monotonic()
            sc = generate(n, n, blocks, args.labels, seed)
            task = task_from_data(dpath, sc.problem())
            load_s = time.monotonic() - start
            res = plan_lifted(task, rules, args.time_limit)
            ground_cost, ground_s = "-", "-"
            if n <= args.ground_up_to:
                t0 = time.monotonic()
                g = plan(task, "dfs", args.time_limit, policy=RulePolicy(rules))
                ground_s = f"{time.monotonic() - t0:.3f}"
                ground_cost = str(g.cost)
            print(f"{n:>4}x{n:<4} {blocks:>6} {seed:>4} {load_s:>7.2f} {res.time_s:>7.2f} "
                  f"{res.steps:>6} {res.cost!s:>9} {res.valid!s:>5} {ground_cost:>11} "
                  f"{ground_s:>8}  {res.status}", flush=True)


if __name__ == "__main__":
    main()
