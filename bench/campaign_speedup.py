"""Campaign speed-up: the same replicates of a symbolic ``vgp experiment`` run one after the
other in this process, then as tasks on a local Ray of ``--workers`` CPUs.

    nice -n 5 python bench/campaign_speedup.py [--replicates 32] [--workers 2]

Prints both wall times (Ray's start-up and shut-down counted in its time), their ratio, the
CPU time of this process, and the load average before and after each phase: on a machine
shared with other jobs the ratio measures the contention as much as Ray. It also checks that
the two merged results are the same apart from wall-time fields (exit 1 if not).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from typing import Any

from vgp.cli.progress import Bar, add_quiet
from vgp.replan.campaign import run_tasks
from vgp.replan.experiment import Config, Result, merge, run_replicate, tasks_for


def no_wall(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: no_wall(v) for k, v in x.items() if "wall" not in k}
    if isinstance(x, list):
        return [no_wall(v) for v in x]
    return x


def load() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    ap.add_argument("--replicates", type=int, default=32, help="seeds 0..R-1")
    ap.add_argument("--workers", type=int, default=2, help="Ray's CPUs in the parallel run")
    ap.add_argument("--episodes", type=int, default=3, help="per replicate")
    ap.add_argument("--policies", default="replan,paper,learned,oracle")
    add_quiet(ap, "the line per replicate")
    args = ap.parse_args(argv)
    cfg = Config(episodes=args.episodes, domains=["mixed_pieces"], seed=0, events=0.3,
                 policies=args.policies.split(","), scenarios=1, rows=3, cols=3, blocks=3,
                 labels=2)
    specs = [(c, True, None) for c in tasks_for(cfg, args.replicates, split_domains=False)]
    print(f"{args.replicates} replicates of {args.episodes} symbolic episodes (3x3 board, "
          f"3 blocks, disturbance rate 0.3) x {len(cfg.policies)} policies")
    rows, results = [], []
    for workers in (1, args.workers):
        before, c0, t0 = load(), time.process_time(), time.monotonic()
        with Bar(args, len(specs), f"workers {workers}") as bar:

            def done(i: int, r: Result, bar: Bar = bar) -> None:
                bar.log(f"seed {r.config.seed} done")
                bar.advance()

            parts = run_tasks(run_replicate, specs, workers, None, done)
        wall, cpu = time.monotonic() - t0, time.process_time() - c0
        rows.append((workers, wall, cpu, before, load()))
        results.append(no_wall(merge(parts, cfg).to_json()))
    print(f"{'workers':>7} {'wall s':>8} {'cpu s here':>10}  {'load before':<16} load after")
    for workers, wall, cpu, before, after in rows:
        print(f"{workers:>7} {wall:>8.1f} {cpu:>10.1f}  {before:<16} {after}")
    ratio = rows[0][1] / rows[1][1]
    print(f"speed-up {ratio:.2f}x with {args.workers} workers (target >= 1.7x on 2 idle "
          f"cores; {os.cpu_count()} CPUs here)")
    same = results[0] == results[1]
    print("merged results: " + ("identical apart from wall times" if same else "DIFFER"))
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
