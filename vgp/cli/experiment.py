"""``vgp experiment``: replanning policies compared under the same seeded disturbances."""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

from vgp.cli.argtypes import non_negative_float, positive_int
from vgp.cli.progress import add_quiet
from vgp.cli.replan_options import POLICY_CHOICES, add_common
from vgp.errors import InputError


def cmd_experiment(args: argparse.Namespace) -> int:
    from vgp.cli.progress import Bar
    from vgp.planning.budget import start_clock
    from vgp.planning.inputs import import_scenario_readers
    from vgp.replan.experiment import (
        DOMAINS,
        Config,
        run_experiment,
        sim_world,
        symbolic_world,
    )
    from vgp.replan.learning import TIME_WEIGHT_MM_PER_S
    from vgp.replan.planbase import PlanBase  # numpy: start-up, before the clock
    from vgp.vision import compare  # noqa: F401  (every step's dm: OpenCV)

    import_scenario_readers()
    if not args.symbolic:
        try:  # the simulator is start-up too; and fail before the first episode, cleanly
            import vgp.replan.sim_world  # noqa: F401
        except ImportError as e:
            raise InputError(f"the simulated world is not available ({e}); use --symbolic"
                             ) from None
    started = start_clock()
    deadline = None if args.time_limit is None else started + args.time_limit
    if args.episodes < 1:
        raise InputError("--episodes must be at least 1")
    policies = [p.strip() for p in args.policies.split(",") if p.strip()]
    for p in policies:
        if p not in POLICY_CHOICES:
            raise InputError(f"--policies: unknown policy '{p}' "
                             f"(known: {', '.join(POLICY_CHOICES)})")
    if args.rows < 1 or args.cols < 1 or not 1 <= args.blocks <= args.rows * args.cols:
        raise InputError("--rows/--cols/--blocks: a board needs 1..rows*cols blocks")
    domains = list(DOMAINS.values()) if args.domain == "both" else [args.domain]
    cfg = Config(
        episodes=args.episodes, domains=domains, seed=args.seed, events=args.events,
        policies=policies, scenarios=args.scenarios, time_limit=args.plan_time_limit,
        time_weight=TIME_WEIGHT_MM_PER_S if args.time_weight is None else args.time_weight,
        rows=args.rows, cols=args.cols, blocks=args.blocks, labels=args.labels,
        improve_s=args.improve, decision_budget_s=args.decision_budget or None)
    if args.plot:
        from vgp.replan.plots import check_path

        check_path(args.plot)  # before the episodes, not after
    if args.report:
        from vgp.replan.report import make_folder

        make_folder(args.report)
    factory = symbolic_world if args.symbolic else sim_world

    runs = cfg.episodes * len(cfg.domains) * len(cfg.policies)
    with Bar(args, runs, "episodes") as bar:

        def progress(text: str) -> None:
            bar.log(text)
            bar.advance()

        with tempfile.TemporaryDirectory(prefix="vgp-exp-") as tmp:
            path = Path(args.db) if args.db else Path(tmp) / "plans.sqlite"
            with PlanBase(path) as base:
                result = run_experiment(cfg, base, factory, progress, deadline)
    table = result.to_json()
    written = []
    if args.plot:
        from vgp.replan.experiment import plot

        written.append(f"plot: {plot(result, args.plot)}")
    if args.report:
        from vgp.replan.report import write_experiment_report

        page = write_experiment_report(args.report, result, table,
                                       _table(table, cfg.time_weight))
        written.append(f"report: {page}")
    if args.json:
        print(json.dumps(table))
        for line in written:  # stdout holds the one JSON object
            sys.stderr.write(line + "\n")
    else:
        print(_table(table, cfg.time_weight))
        for line in written:
            print(line)
    if result.stopped:
        sys.stderr.write(f"vgp experiment: {result.stopped} (--time-limit {args.time_limit:g})\n")
        return 1
    return 0


def _domain(text: str) -> str:
    """The YAML's name of a domain, from it or an accepted other spelling."""
    return {"mixed": "mixed_pieces", "mixed-pieces": "mixed_pieces"}.get(text, text)


def _table(table: dict[str, Any], weight: float) -> str:
    head = (f"{'policy':<8s} {'domain':<12s} {'success':>9s} {'total cost':>11s} "
            f"{'travel mm':>10s} {'plan s':>8s} {'stability':>9s} {'decide ms':>9s}  replans "
            f"(planbase/repair/replan)")
    lines = [head]
    for policy, entry in table.items():
        rows = [*entry["by_domain"].items(), ("all", entry)]
        for domain, t in rows:
            if domain == "all" and len(entry["by_domain"]) == 1:
                continue
            r = t["replans"]
            med = t["decision_wall_ms_median"]
            lines.append(
                f"{policy:<8s} {domain:<12s} {t['successes']:>4d}/{t['episodes']:<4d} "
                f"{t['total_cost']:>11.0f} {t['travel_mm']:>10.0f} {t['planning_time_s']:>8.2f} "
                f"{t['plan_stability'] or 0:>9.3f} {'-' if med is None else f'{med:.1f}':>9s}  "
                f"{r['planbase']}/{r['repair']}/{r['replan']}")
    lines.append(f"(total cost = travel mm + {weight:g} mm/s x planning s)")
    return "\n".join(lines)


def add_parser(sub: Any) -> None:
    x = sub.add_parser(
        "experiment", help="compare replanning policies under the same seeded disturbances",
        description="Run every policy (replan, repair, paper, learned, oracle) on the same seeded "
        "random scenarios and disturbances; report success, cost, travel, planning time and "
        "plan stability per policy.")
    x.add_argument("--episodes", type=positive_int, default=10, metavar="N",
                   help="episodes per domain, each run once by every policy")
    x.add_argument("--symbolic", action="store_true", help="no physics or vision")
    x.add_argument("--domain", type=_domain, choices=("mixed_pieces", "port", "both"),
                   default="both", help="the domain of the episodes, as a scenario's domain: "
                   "names it (mixed-pieces and mixed are accepted)")
    x.add_argument("--policies", default=",".join(POLICY_CHOICES), metavar="P,P",
                   help="comma-separated subset of " + ", ".join(POLICY_CHOICES))
    x.add_argument("--scenarios", type=positive_int, default=5, metavar="K",
                   help="distinct scenarios per domain, cycled over the episodes (default 5)")
    x.add_argument("--rows", type=positive_int, default=5, help="mixed pieces: board rows")
    x.add_argument("--cols", type=positive_int, default=5, help="mixed pieces: board columns")
    x.add_argument("--blocks", type=positive_int, default=8, help="mixed pieces: blocks")
    x.add_argument("--labels", type=positive_int, default=3,
                   help="mixed pieces: distinct letters")
    x.add_argument("--plot", metavar="OUT.png", help="write a figure of the learning policies' "
                   "threshold and decision costs over episodes (.png, .svg or .pdf; default: "
                   "none)")
    x.add_argument("--report", metavar="DIR",
                   help="write a report into DIR: index.html with the policy table, the "
                   "learning plot and the JSON (default: none)")
    x.add_argument("--improve", type=non_negative_float, default=1.0, metavar="S",
                   help="offline anytime improvement of each scenario's plan for the plan-base "
                   "policies: the budget standing for S seconds, untimed (default 1; 0: none)")
    add_common(x, "plan base file (default: a temporary one, so each experiment starts afresh)",
               events=0.1)
    add_quiet(x, "the line per episode and policy")
    x.set_defaults(func=cmd_experiment)
