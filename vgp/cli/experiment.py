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
    from vgp.planning.budget import start_clock
    from vgp.planning.inputs import import_scenario_readers
    from vgp.replan.experiment import DOMAINS, Config, sim_world, symbolic_world
    from vgp.replan.learning import TIME_WEIGHT_MM_PER_S
    from vgp.replan.planbase import PlanBase  # noqa: F401  (numpy: start-up, before the clock)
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
    parallel = args.workers > 1 or bool(args.ray_address)
    if args.db and (args.replicates > 1 or parallel):
        raise InputError("--db keeps one campaign's plan base: it takes --replicates 1 and "
                         "no --workers or --ray-address")
    if parallel:
        from vgp.replan.campaign import check_ray

        check_ray(args.workers, args.ray_address)

    if args.replicates == 1 and not parallel:
        result = _in_process(args, cfg, factory, deadline)
    else:
        result = _campaign(args, cfg, parallel, started)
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


def _in_process(args: argparse.Namespace, cfg: Any, factory: Any, deadline: float | None
                ) -> Any:
    """One replicate here, with a line per episode and policy; ``--db`` if given."""
    from vgp.cli.progress import Bar
    from vgp.replan.experiment import run_experiment
    from vgp.replan.planbase import PlanBase

    runs = cfg.episodes * len(cfg.domains) * len(cfg.policies)
    with Bar(args, runs, "episodes") as bar:

        def progress(text: str) -> None:
            bar.log(text)
            bar.advance()

        with tempfile.TemporaryDirectory(prefix="vgp-exp-") as tmp:
            path = Path(args.db) if args.db else Path(tmp) / "plans.sqlite"
            with PlanBase(path) as base:
                return run_experiment(cfg, base, factory, progress, deadline)


def _campaign(args: argparse.Namespace, cfg: Any, parallel: bool, started: float) -> Any:
    """Seeds ``--seed .. --seed + --replicates - 1`` as campaign tasks (one per seed here, one
    per seed and domain on Ray), merged in seed order."""
    import time

    from vgp.cli.progress import Bar
    from vgp.replan.campaign import run_tasks
    from vgp.replan.experiment import merge, run_replicate, tasks_for

    stop_at = (None if args.time_limit is None
               else time.time() + args.time_limit - (time.monotonic() - started))
    configs = tasks_for(cfg, args.replicates, split_domains=parallel)
    specs = [(c, bool(args.symbolic), stop_at) for c in configs]
    if parallel:
        with Bar(args, len(specs), f"tasks on Ray ({args.ray_address or args.workers})") as bar:

            def done(i: int, r: Any) -> None:
                ok = sum(t.successes for by in r.totals.values() for t in by.values())
                n = sum(t.episodes for by in r.totals.values() for t in by.values())
                bar.log(f"seed {configs[i].seed} {'+'.join(configs[i].domains)}: "
                        f"{ok}/{n} episode runs succeeded")
                bar.advance()

            parts = run_tasks(run_replicate, specs, args.workers, args.ray_address, done)
    else:
        runs = len(specs) * cfg.episodes * len(cfg.domains) * len(cfg.policies)
        with Bar(args, runs, "episodes") as bar:

            def one(spec: Any) -> Any:
                def progress(text: str) -> None:
                    bar.log(f"seed {spec[0].seed} {text}")
                    bar.advance()

                return run_replicate(spec, progress)

            parts = run_tasks(one, specs)
    return merge(parts, cfg)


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
    stats = {p: e["replicates"] for p, e in table.items() if "replicates" in e}
    if stats:
        n = len(next(iter(stats.values()))["seeds"])
        lines.append(f"over {n} replicates (seeds), mean [95% confidence interval]:")
        lines.append(f"{'policy':<8s} {'cost per episode':>30s} {'success ratio':>26s}")
        for p, r in stats.items():
            lo, hi = r["cost_per_episode_ci95"]
            slo, shi = r["success_ratio_ci95"]
            lines.append(f"{p:<8s} {r['cost_per_episode_mean']:>9.0f} [{lo:>8.0f}, {hi:>8.0f}]"
                         f" {r['success_ratio_mean']:>9.3f} [{slo:>6.3f}, {shi:>6.3f}]")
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
    x.add_argument("--replicates", type=positive_int, default=1, metavar="R",
                   help="independent replicates of the campaign, seeds --seed .. --seed+R-1; "
                   "the report gives each policy's mean with its 95%% confidence interval "
                   "(default 1)")
    x.add_argument("--workers", type=positive_int, default=1, metavar="N",
                   help="run the replicates and domains as tasks on a local Ray of N CPUs, "
                   "started for this command (needs pip install 'vgp[ray]'; the result is the "
                   "sequential one; default 1: in this process, no Ray)")
    x.add_argument("--ray-address", metavar="ADDR",
                   help="run the tasks on the existing Ray cluster at ADDR (e.g. auto or "
                   "ray://host:10001) instead of a local one (default: none)")
    add_common(x, "plan base file (default: a temporary one, so each experiment starts afresh)",
               events=0.1)
    add_quiet(x, "the line per episode and policy")
    x.set_defaults(func=cmd_experiment)
