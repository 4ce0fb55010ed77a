"""vgp's replay (``vgp solve``'s default validator) against unified-planning's validator on
thousands of plans: vgp's own plan, random walks and mutants of both (tests/oracle/
plan_mutants.py), on IPC problems read by vgp's reader (unified-planning reads the files)
and scenarios (unified-planning reads their exported PDDL). Prints per problem how many plans
were checked, how many were valid, the disagreements (verdict, cost, failing step) and both
validators' time per plan.

    python bench/validate_differential.py [--plans 300] [--seed 1]
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tests.oracle.plan_mutants import compare, plans  # noqa: E402
from vgp.gps.replay import replay  # noqa: E402
from vgp.planning import load  # noqa: E402

IPC = ROOT / "benchmarks" / "ipc"
INPUTS = [
    [IPC / "blocks/domain.pddl", IPC / "blocks/probBLOCKS-4-0.pddl"],
    [IPC / "blocks/domain.pddl", IPC / "blocks/probBLOCKS-6-0.pddl"],
    [IPC / "gripper/domain.pddl", IPC / "gripper/prob02.pddl"],
    [IPC / "depot/domain.pddl", IPC / "depot/pfile1.pddl"],
    [IPC / "logistics00/domain.pddl", IPC / "logistics00/problogistics-5-0.pddl"],
    [IPC / "hanoi/domain.pddl", IPC / "hanoi/pfile4.pddl"],
    [ROOT / "problems/mixed_pieces/tiny.yaml"],
    [ROOT / "problems/mixed_pieces/demo.yaml"],
    [ROOT / "tests/data/fuzz/port_tiny.yaml"],
    [ROOT / "problems/port/brp_3x3.yaml"],
]


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--plans", type=int, default=300, help="plans per problem (default 300)")
    ap.add_argument("--seed", type=int, default=1, help="the plans' seed (default 1)")
    args = ap.parse_args(argv)
    print(f"{'problem':28} {'plans':>6} {'valid':>6} {'disagree':>9} {'vgp ms':>7} "
          f"{'up ms':>7}")
    total = bad = 0
    for inputs in INPUTS:
        problem = load(inputs)
        batch = plans(problem, args.seed, args.plans)
        t0 = time.perf_counter()
        for p in batch:
            replay(problem.task, p)
        ours = time.perf_counter() - t0
        t0 = time.perf_counter()
        found = [compare(problem, p) for p in batch]
        theirs = time.perf_counter() - t0 - ours  # compare replays again: its share taken off
        wrong = [c for c in found if not c.agree]
        total, bad = total + len(found), bad + len(wrong)
        name = f"{inputs[-1].parent.name}/{inputs[-1].name}"
        print(f"{name:28} {len(found):6d} {sum(c.ours[0] for c in found):6d} {len(wrong):9d} "
              f"{1000 * ours / len(found):7.3f} {1000 * theirs / len(found):7.1f}")
        for c in wrong[:3]:
            print(f"  {[str(a) for a in c.plan]}: vgp {c.ours}, unified-planning {c.theirs}")
    print(f"# {total} plans, {bad} disagreements (verdict; cost when valid; failing step where "
          "both name one)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
