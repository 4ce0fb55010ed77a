"""``vgp run``, ``vgp experiment`` and ``vgp stats``: argparse registration and reports.

Imports stay light here (the CLI builds every parser on start); the loop, the planner and the
simulation are imported when a command runs. ``vgp run`` without ``--symbolic`` builds
``vgp.replan.sim_world.SimWorld(scenario, disturbances, seed, events_rate, video_path)``.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

from vgp.argtypes import non_negative_float, positive_float, positive_int, probability
from vgp.errors import InputError

DECISION_BUDGET_S = 0.05  # = vgp.replan.replanner.DECISION_BUDGET_S, not imported: kept light

POLICY_CHOICES = ("replan", "repair", "paper", "learned", "oracle")


def _common(p: argparse.ArgumentParser, db_help: str) -> None:
    p.add_argument("--events", type=probability, default=0.0, metavar="RATE",
                   help="probability per step of a random disturbance (default 0)")
    p.add_argument("--seed", type=int, default=0, help="seeds disturbances and thr's start")
    p.add_argument("--db", metavar="PATH", help=db_help)
    p.add_argument("--time-limit", type=positive_float, default=10.0, metavar="S",
                   help="seconds per planner call (default 10)")
    p.add_argument("--time-weight", type=non_negative_float, default=None, metavar="MM_PER_S",
                   help="planning time's weight in the total cost (default 200 mm/s)")
    p.add_argument("--decision-budget", type=non_negative_float, default=DECISION_BUDGET_S,
                   metavar="S",
                   help="learned policy: plan a further alternative only while the decision "
                   f"is expected to stay within S seconds (default {DECISION_BUDGET_S}; "
                   "0: no cap)")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def add_replan_parsers(sub: Any) -> None:
    r = sub.add_parser(
        "run", help="execute a scenario with monitoring and replanning (paper §2)",
        description="Plan, execute step by step, observe after every step and replan on a "
        "discrepancy, choosing plan base, repair or replan; learned values persist in the "
        "plan base. In MuJoCo with vision unless --symbolic.")
    r.add_argument("scenario", metavar="SCENARIO.yaml")
    r.add_argument("--video", metavar="OUT.mp4", help="record the simulation")
    r.add_argument("--symbolic", action="store_true",
                   help="no physics or vision: steps and disturbances act on the symbolic state")
    r.add_argument("--policy", choices=POLICY_CHOICES, default="learned",
                   help="how to choose an alternative (default: learned)")
    r.add_argument("--improve", type=non_negative_float, default=0.0, metavar="S",
                   help="after the run, improve the plan from the start by anytime search "
                   "for S seconds and file it in the plan base (default 0: no)")
    _common(r, "plan base file (default: plans.sqlite in the user's data directory)")
    r.set_defaults(func=cmd_run)

    x = sub.add_parser(
        "experiment", help="compare replanning policies under the same seeded disturbances",
        description="Run every policy (replan, repair, paper, learned, oracle) on the same seeded "
        "random scenarios and disturbances; report success, cost, travel, planning time and "
        "plan stability per policy.")
    x.add_argument("--episodes", type=int, default=10, metavar="N")
    x.add_argument("--symbolic", action="store_true", help="no physics or vision")
    x.add_argument("--domain", choices=("mixed", "port", "both"), default="both")
    x.add_argument("--policies", default=",".join(POLICY_CHOICES), metavar="P,P",
                   help="comma-separated subset of " + ", ".join(POLICY_CHOICES))
    x.add_argument("--scenarios", type=int, default=5, metavar="K",
                   help="distinct scenarios per domain, cycled over the episodes (default 5)")
    x.add_argument("--rows", type=int, default=5)
    x.add_argument("--cols", type=int, default=5)
    x.add_argument("--blocks", type=int, default=8)
    x.add_argument("--labels", type=int, default=3)
    x.add_argument("--plot", metavar="OUT.png", help="threshold and costs over episodes")
    x.add_argument("--improve", type=non_negative_float, default=1.0, metavar="S",
                   help="offline anytime improvement of each scenario's plan for the plan-base "
                   "policies, seconds, untimed (default 1; 0: none)")
    _common(x, "plan base file (default: a temporary one, so each experiment starts afresh)")
    x.set_defaults(func=cmd_experiment, events=0.1)

    s = sub.add_parser("stats", help="the plan base's learned values and their history")
    s.add_argument("--db", metavar="PATH", help="plan base file (default: the user's)")
    s.add_argument("--history", type=positive_int, default=5, metavar="N",
                   help="changes shown per value (default 5; 0: all)")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_stats)


def _open_base(path: str | None, *, must_exist: bool = False) -> Any:
    from vgp.replan.planbase import PlanBase

    p = Path(path) if path else PlanBase.default_path()
    if must_exist and not p.exists():
        raise InputError("no plan base here (run vgp run or vgp experiment first)", p)
    return PlanBase(p)


# ---- vgp run -----------------------------------------------------------------------------------


def cmd_run(args: argparse.Namespace) -> int:
    from vgp.replan.disturb import Schedule, load_events
    from vgp.replan.domain import adapter_for
    from vgp.replan.learning import TIME_WEIGHT_MM_PER_S, Learner
    from vgp.replan.loop import StepLine, run_episode
    from vgp.replan.replanner import Replanner
    from vgp.solve import load_scenario

    if args.symbolic and args.video:
        raise InputError("--video needs the simulation: drop --symbolic")
    scenario = load_scenario(args.scenario)
    events = load_events(args.scenario, scenario)
    adapter = adapter_for(scenario)
    schedule = Schedule(adapter.domain, events, args.events, args.seed)
    weight = TIME_WEIGHT_MM_PER_S if args.time_weight is None else args.time_weight
    world: Any
    if args.symbolic:
        from vgp.replan.symbolic import SymbolicWorld

        world = SymbolicWorld(adapter, schedule)
    else:
        try:
            from vgp.replan.sim_world import SimWorld
        except ImportError as e:
            raise InputError(f"the simulated world is not available ({e}); use --symbolic"
                             ) from None
        world = SimWorld(adapter.scenario, events, args.seed, args.events, args.video)
    with _open_base(args.db) as base:
        prefix = "paper." if args.policy == "paper" else ""
        learner = Learner.load(base, adapter.domain, args.seed, weight, prefix,
                               "crossing" if args.policy == "paper" else "wins")
        episode = learner.episodes
        replanner = Replanner(adapter, args.policy, base, learner, time_limit=args.time_limit,
                              decision_budget_s=args.decision_budget or None,
                              time_weight=weight, episode=episode, seed=args.seed)
        out = sys.stderr

        def monitor(line: StepLine) -> None:
            out.write(line.text() + "\n")
            out.flush()

        try:
            report = run_episode(adapter, world, replanner, monitor=monitor)
        finally:
            world.close()
        if args.improve > 0:
            replanner.improve(adapter.initial(), args.improve)
        if args.policy in ("learned", "paper"):
            learner.end_episode()
            learner.save(base, episode, f"vgp run {Path(args.scenario).name}")
        data = report.to_json()
        data.update(policy=args.policy, threshold=round(learner.thr, 4),
                    total_cost=round(report.total_cost(weight), 1), db=str(base.path))
    if args.json:
        print(json.dumps(data))
    else:
        replans = ", ".join(f"{a} {n}" for a, n in report.replans.items())
        print(f"{'success' if report.success else 'FAILED'}: {report.reason}; "
              f"{report.steps} steps, travel {report.travel_mm:.0f} mm "
              f"({'tool path, lifts included' if not args.symbolic else 'cell to cell'}; "
              f"the original plan: {report.initial_travel_mm:.0f} mm cell to cell), "
              f"planning {report.planning_time_s:.3f} s"
              f", replans: {replans}; plan stability {report.plan_stability:.2f}; "
              f"thr {learner.thr:.2f}")
    return 0 if report.success else 1


# ---- vgp experiment ----------------------------------------------------------------------------


def cmd_experiment(args: argparse.Namespace) -> int:
    from vgp.replan.experiment import (
        DOMAINS,
        Config,
        run_experiment,
        sim_world,
        symbolic_world,
    )
    from vgp.replan.learning import TIME_WEIGHT_MM_PER_S

    if args.episodes < 1:
        raise InputError("--episodes must be at least 1")
    policies = [p.strip() for p in args.policies.split(",") if p.strip()]
    for p in policies:
        if p not in POLICY_CHOICES:
            raise InputError(f"--policies: unknown policy '{p}' "
                             f"(known: {', '.join(POLICY_CHOICES)})")
    if args.rows < 1 or args.cols < 1 or not 1 <= args.blocks <= args.rows * args.cols:
        raise InputError("--rows/--cols/--blocks: a board needs 1..rows*cols blocks")
    domains = list(DOMAINS.values()) if args.domain == "both" else [DOMAINS[args.domain]]
    cfg = Config(
        episodes=args.episodes, domains=domains, seed=args.seed, events=args.events,
        policies=policies, scenarios=args.scenarios, time_limit=args.time_limit,
        time_weight=TIME_WEIGHT_MM_PER_S if args.time_weight is None else args.time_weight,
        rows=args.rows, cols=args.cols, blocks=args.blocks, labels=args.labels,
        improve_s=args.improve, decision_budget_s=args.decision_budget or None)
    factory = symbolic_world if args.symbolic else sim_world
    if not args.symbolic:
        try:  # fail before the first episode, cleanly
            import vgp.replan.sim_world  # noqa: F401
        except ImportError as e:
            raise InputError(f"the simulated world is not available ({e}); use --symbolic"
                             ) from None

    def progress(text: str) -> None:
        sys.stderr.write(text + "\n")
        sys.stderr.flush()

    with tempfile.TemporaryDirectory(prefix="vgp-exp-") as tmp:
        from vgp.replan.planbase import PlanBase

        path = Path(args.db) if args.db else Path(tmp) / "plans.sqlite"
        with PlanBase(path) as base:
            result = run_experiment(cfg, base, factory, progress)
    table = result.to_json()
    if args.plot:
        from vgp.replan.experiment import plot

        plot(result, args.plot)
    if args.json:
        print(json.dumps(table))
    else:
        print(_table(table, cfg.time_weight))
    return 0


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
            med = t["decision_ms_median"]
            lines.append(
                f"{policy:<8s} {domain:<12s} {t['successes']:>4d}/{t['episodes']:<4d} "
                f"{t['total_cost']:>11.0f} {t['travel_mm']:>10.0f} {t['planning_time_s']:>8.2f} "
                f"{t['plan_stability'] or 0:>9.3f} {'-' if med is None else f'{med:.1f}':>9s}  "
                f"{r['planbase']}/{r['repair']}/{r['replan']}")
    lines.append(f"(total cost = travel mm + {weight:g} mm/s x planning s)")
    return "\n".join(lines)


# ---- vgp stats ---------------------------------------------------------------------------------


def cmd_stats(args: argparse.Namespace) -> int:
    with _open_base(args.db, must_exist=True) as base:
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
        with _open_base(args.db) as base:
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
