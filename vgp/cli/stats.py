"""``vgp stats``: the plan base's learned values and their history."""

from __future__ import annotations

import argparse
import json
from typing import Any

from vgp.cli.argtypes import positive_int
from vgp.cli.replan_options import open_base


def cmd_stats(args: argparse.Namespace) -> int:
    with open_base(args.db, must_exist=True) as base:
        stats = base.stats()
        history = base.history()
    by_name: dict[str, list[tuple[int, str, float, int | None, str]]] = {}
    for row in history:
        by_name.setdefault(row[1], []).append(row)
    if args.json:
        stats["history"] = {
            n: [{"seq": s, "value": v, "episode": e, "note": t} for s, _, v, e, t in rows]
            for n, rows in by_name.items()}
        print(json.dumps(stats))
        return 0
    print(f"plan base {stats['path']}:")
    print(f"  {stats['problems']} problems, {stats['states']} states filed"
          + _counts(stats["states_by_domain"]))
    print(f"  {stats['outcomes']} replanning decisions recorded"
          + _counts(stats["outcomes_by_alternative"]))
    from vgp.replan.learning import ALTERNATIVES, Learner

    if any(n.endswith(".thr") for n in stats["params"]):
        print(LEGEND)
    params: dict[str, float] = stats["params"]
    for name in sorted(n for n in params if n.endswith(".thr")):
        prefix, _, domain = name.removesuffix(".thr").rpartition(".")
        prefix = f"{prefix}." if prefix else ""
        with open_base(args.db) as base:
            learner = Learner.load(base, domain, 0, prefix=prefix)
        rows = by_name.get(name, [])
        shown = rows if args.history == 0 else rows[-args.history:]
        trail = " <- ".join(f"{v:.3f}" for _, _, v, _, _ in reversed(shown))
        policy = "paper" if prefix else "learned"
        print(f"{prefix}{domain} ({policy} policy): thr = {learner.thr:.4f} [dm] after "
              f"{learner.episodes} episodes ({len(rows)} changes; newest first: {trail})")
        for alt in ALTERNATIVES:
            a, b = learner.extra[alt].coef()
            ta, tb = learner.time[alt].coef()
            print(f"  {alt:<8s} {learner.samples(alt):4d} samples   extra travel "
                  f"{a:+8.1f} mm {b:+8.1f} mm x dm   planning {ta:+8.4f} s {tb:+8.4f} s x dm")
    return 0


LEGEND = """\
thr: the discrepancy dm (how far what vision saw is from what the plan expected) above which
  the policy replans rather than repairs. Per alternative, two lines learned from its
  decisions: the extra travel its new plan costs over what the old plan had left [mm; below
  0: shorter], and its planning time [s], each as a + b x dm."""


def _counts(by: dict[str, int]) -> str:
    return (": " + ", ".join(f"{k} {v}" for k, v in by.items())) if by else ""


def add_parser(sub: Any) -> None:
    s = sub.add_parser("stats", help="the plan base's learned values and their history")
    s.add_argument("--db", metavar="PATH", help="plan base file (default: the user's)")
    s.add_argument("--history", type=positive_int, default=5, metavar="N",
                   help="changes shown per value (default 5; 0: all)")
    s.add_argument("--json", action="store_true",
                   help="print one JSON object: counts, learned values and their history")
    s.set_defaults(func=cmd_stats)
