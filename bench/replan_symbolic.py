"""Symbolic replanning campaign (issue 6 §6): policies under the same seeded disturbances.

Runs ``vgp experiment --symbolic``'s engine on mixed pieces and on the port, prints one table
per domain and checks the targets:

- 100% success over the episodes with random disturbances (per policy; the target is the
  learned policy's, the fixed ones are reported as they are);
- the learned policy's total cost within 5% of the oracle's and below each fixed policy's
  (replan, repair, and the paper's literal threshold rule);
- decision plus new plan at most 50 ms on 8x8 boards (30 blocks, 6 letters): every decision
  of the learned policy timed, with the planner's share.

    .venv/bin/python bench/replan_symbolic.py                      # 200 episodes per domain
    .venv/bin/python bench/replan_symbolic.py --episodes 20 --events 0.1 --domain mixed

Total cost = travel mm + 200 mm/s x planning s (:mod:`vgp.replan.learning`).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

from vgp.replan.experiment import Config, run_experiment
from vgp.replan.learning import Learner
from vgp.replan.loop import run_episode
from vgp.replan.planbase import PlanBase
from vgp.replan.replanner import Replanner


def campaign(domain: str, args: argparse.Namespace, tmp: Path) -> bool:
    cfg = Config(episodes=args.episodes, domains=[domain], seed=args.seed, events=args.events,
                 scenarios=args.scenarios)
    start = time.monotonic()
    with PlanBase(tmp / f"{domain}.sqlite") as base:
        result = run_experiment(cfg, base)
    table = result.to_json()
    print(f"\n== {domain}: {args.episodes} episodes, events {args.events}, seed {args.seed}, "
          f"{args.scenarios} scenarios cycled; {time.monotonic() - start:.0f} s")
    print(f"{'policy':<8s} {'success':>9s} {'total cost':>11s} {'travel mm':>10s} "
          f"{'plan s':>7s} {'stability':>9s} {'dec ms med/max':>15s}  planbase/repair/replan")
    for policy, t in table.items():
        r = t["replans"]
        print(f"{policy:<8s} {t['successes']:>4d}/{t['episodes']:<4d} {t['total_cost']:>11.0f} "
              f"{t['travel_mm']:>10.0f} {t['planning_time_s']:>7.2f} {t['plan_stability']:>9.3f} "
              f"{t['decision_wall_ms_median'] or 0:>7.1f}/{t['decision_wall_ms_max'] or 0:<7.1f}  "
              f"{r['planbase']}/{r['repair']}/{r['replan']}")
        for f in t["failures"][:3]:
            print(f"         failed: {f}")
    learned, oracle = table["learned"]["total_cost"], table["oracle"]["total_cost"]
    fixed = {p: table[p]["total_cost"] for p in ("replan", "repair", "paper") if p in table}
    ok_success = table["learned"]["success_ratio"] == 1.0
    ok_oracle = learned <= 1.05 * oracle
    ok_fixed = all(learned < v for v in fixed.values())
    print(f"learned/oracle = {learned / oracle:.4f} (target <= 1.05: "
          f"{'met' if ok_oracle else 'NOT met'}); below "
          + ", ".join(f"{p} ({learned / v:.3f})" for p, v in fixed.items())
          + f": {'met' if ok_fixed else 'NOT met'}; learned success "
          f"{'100%' if ok_success else 'below 100%'}")
    # Paired by episode (same scenario, same disturbance draws): is the difference real?
    mine = result.totals["learned"][domain].costs
    for policy in table:
        if policy == "learned":
            continue
        diff = [a - b for a, b in zip(mine, result.totals[policy][domain].costs, strict=True)]
        se = statistics.stdev(diff) / len(diff) ** 0.5 if len(diff) > 1 else float("nan")
        print(f"  learned - {policy:<7s} per episode: {statistics.fmean(diff):+8.1f} mm "
              f"(+- {2 * se:.1f}, 2 standard errors)")
    thr = table["learned"].get("threshold", {}).get(domain)
    print(f"learned threshold after the campaign: {thr:.3f}" if thr is not None else "")
    return ok_success and ok_oracle and ok_fixed


def decision_times(args: argparse.Namespace, tmp: Path) -> bool:
    """Every decision on 8x8 boards with 30 blocks, timed, for the learned policy (which may
    plan two or three alternatives) and the replan policy (one new plan)."""
    from vgp.model.mixed_pieces import generate
    from vgp.replan.disturb import Schedule
    from vgp.replan.domain import MixedAdapter
    from vgp.replan.symbolic import SymbolicWorld

    ok = True
    for policy in ("learned", "replan"):
        decide, plan, other, calls, first = [], [], [], [], []
        with PlanBase(tmp / f"8x8-{policy}.sqlite") as base:
            learner = Learner.fresh("mixed_pieces", args.seed, rule="wins")
            for e in range(args.boards):
                ad = MixedAdapter(generate(8, 8, args.blocks, 6, args.seed * 1000 + e))
                world = SymbolicWorld(ad, Schedule(ad.domain, (), 0.1, args.seed + e))
                rp = Replanner(ad, policy, base, learner, episode=e, seed=args.seed)
                r = run_episode(ad, world, rp)
                learner.end_episode()
                first.append(r.planning_wall_s - sum(d.spent_wall_s for d in r.decisions))
                decide += [1000 * d.decision_wall_s for d in r.decisions]
                plan += [1000 * d.spent_wall_s for d in r.decisions]
                other += [1000 * (d.decision_wall_s - d.spent_wall_s) for d in r.decisions]
                calls += [1000 * d.planning_s for d in r.decisions]  # modelled
        decide.sort()
        n = len(decide)
        p95 = decide[min(n - 1, int(0.95 * n))]
        within = sum(d <= 50.0 for d in decide)
        print(f"\n== decision + new plan on 8x8 boards ({args.blocks} blocks, 6 letters), "
              f"policy {policy}, "
              f"{args.boards} boards, {n} decisions")
        print(f"wall per decision [ms]: median {statistics.median(decide):.1f}, p95 {p95:.1f}, "
              f"max {decide[-1]:.1f}; within 50 ms: {within}/{n} ({100 * within / n:.1f} %)")
        print(f"  planner calls per decision [ms]: median {statistics.median(plan):.1f}, max "
              f"{max(plan):.1f}; the chosen plan's own (modelled): median "
              f"{statistics.median(calls):.1f}; "
              f"the rest (replaying, dm, plan base): median {statistics.median(other):.1f}, "
              f"max {max(other):.1f}")
        print(f"  first plan of an episode [s]: median {statistics.median(first):.3f}, "
              f"max {max(first):.3f} (grounding included)")
        ok &= p95 <= 50.0
    return ok


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--episodes", type=int, default=200)
    p.add_argument("--events", type=float, default=0.1)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--scenarios", type=int, default=5)
    p.add_argument("--boards", type=int, default=10, help="8x8 boards for the timing")
    p.add_argument("--blocks", type=int, default=30, help="blocks on those boards")
    p.add_argument("--domain", choices=("mixed", "port", "both"), default="both")
    p.add_argument("--timing-only", action="store_true", help="only the 8x8 decision times")
    args = p.parse_args()
    print(f"load: {os.getloadavg()[0]:.2f} (1 min), {os.cpu_count()} cores")
    ok = True
    with tempfile.TemporaryDirectory(prefix="vgp-bench-") as t:
        tmp = Path(t)
        for domain in ("mixed_pieces", "port"):
            if args.domain in ("both", domain.split("_")[0]) and not args.timing_only:
                ok &= campaign(domain, args, tmp)
        if args.domain in ("both", "mixed"):
            ok &= decision_times(args, tmp)
    print(f"\nload at the end: {os.getloadavg()[0]:.2f}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
