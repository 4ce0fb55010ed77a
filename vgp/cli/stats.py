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
    print(f"plan base {stats['path']}: {stats['problems']} problems, {stats['states']} states "
          f"{stats['states_by_domain']}, {stats['outcomes']} decisions "
          f"{stats['outcomes_by_alternative']}")
    from vgp.replan.learning import ALTERNATIVES, Learner

    params: dict[str, float] = stats["params"]
    for name in sorted(n for n in params if n.endswith(".thr")):
        prefix, _, domain = name.removesuffix(".thr").rpartition(".")
        prefix = f"{prefix}." if prefix else ""
        with open_base(args.db) as base:
            learner = Learner.load(base, domain, 0, prefix=prefix)
        rows = by_name.get(name, [])
        shown = rows if args.history == 0 else rows[-args.history:]
        trail = " <- ".join(f"{v:.3f}" for _, _, v, _, _ in reversed(shown))
        print(f"{prefix}{domain}: thr = {learner.thr:.4f} after {learner.episodes} episodes "
              f"({len(rows)} changes; newest first: {trail})")
        for alt in ALTERNATIVES:
            a, b = learner.extra[alt].coef()
            ta, tb = learner.time[alt].coef()
            print(f"  {alt:<8s} {learner.samples(alt):4d} samples  extra travel "
                  f"{a:8.1f} {b:+8.1f} dm mm   planning {ta:7.4f} {tb:+7.4f} dm s")
    return 0


def add_parser(sub: Any) -> None:
    s = sub.add_parser("stats", help="the plan base's learned values and their history")
    s.add_argument("--db", metavar="PATH", help="plan base file (default: the user's)")
    s.add_argument("--history", type=positive_int, default=5, metavar="N",
                   help="changes shown per value (default 5; 0: all)")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_stats)
