"""``vgp run``: execute a scenario with monitoring and replanning (paper §2).

Without ``--symbolic`` it builds ``vgp.replan.sim_world.SimWorld(scenario, disturbances, seed,
events_rate, video_path)``; the loop, the planner and the simulation load when it runs."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from vgp.cli.argtypes import non_negative_float
from vgp.cli.progress import add_quiet
from vgp.cli.replan_options import POLICY_CHOICES, add_common, open_base
from vgp.errors import InputError


def cmd_run(args: argparse.Namespace) -> int:
    from vgp.cli.labels import label_mapping
    from vgp.planning import load_scenario
    from vgp.planning.budget import check_file, cut_to, start_clock
    from vgp.planning.inputs import import_scenario_readers
    from vgp.replan.disturb import Schedule, load_events
    from vgp.replan.domain import adapter_for
    from vgp.replan.learning import TIME_WEIGHT_MM_PER_S, Learner
    from vgp.replan.loop import StepLine, run_episode
    from vgp.replan.replanner import Replanner

    if args.symbolic and args.video:
        raise InputError("--video needs the simulation: drop --symbolic")
    # the world's modules (the simulation's: MuJoCo, Pinocchio) are start-up, not the run's
    import_scenario_readers()
    import vgp.replan.planbase
    import vgp.vision.compare  # noqa: F401  (every step's dm: OpenCV)
    if args.symbolic:
        from vgp.replan.symbolic import SymbolicWorld
    else:
        try:
            from vgp.replan.sim_world import SimWorld
        except ImportError as e:
            raise InputError(f"the simulated world is not available ({e}); use --symbolic"
                             ) from None
    started = start_clock()
    check_file(args.scenario, args.time_limit)
    deadline = None if args.time_limit is None else started + args.time_limit
    if args.time_limit is not None and args.improve >= args.time_limit:
        raise InputError(f"--improve {args.improve:g} does not fit in --time-limit "
                         f"{args.time_limit:g}")
    if args.report:
        from vgp.replan.report import make_folder

        make_folder(args.report)  # before the run, not after
        if not args.video and not args.symbolic:  # the page shows the video
            args.video = str(Path(args.report) / "run.mp4")
    scenario = load_scenario(args.scenario)
    events = load_events(args.scenario, scenario)
    adapter = adapter_for(scenario)
    schedule = Schedule(adapter.domain, events, args.events, args.seed)
    weight = TIME_WEIGHT_MM_PER_S if args.time_weight is None else args.time_weight
    world: Any
    if args.symbolic:
        world = SymbolicWorld(adapter, schedule)
    else:
        world = SimWorld(adapter.scenario, events, args.seed, args.events, args.video)
    with open_base(args.db) as base:
        prefix = "paper." if args.policy == "paper" else ""
        learner = Learner.load(base, adapter.domain, args.seed, weight, prefix,
                               "crossing" if args.policy == "paper" else "wins")
        episode = learner.episodes
        replanner = Replanner(adapter, args.policy, base, learner,
                              time_limit=args.plan_time_limit,
                              decision_budget_s=args.decision_budget or None,
                              time_weight=weight, episode=episode, seed=args.seed)
        out = sys.stderr
        if args.video and (mapping := label_mapping(adapter.scenario)):
            out.write(mapping + "\n")

        def monitor(line: StepLine) -> None:
            if not args.quiet:
                out.write(line.text() + "\n")
                out.flush()

        # Imports, the domain, its rules and the first grounding before the first step: a
        # start from the plan base would otherwise pay for them in its first decision.
        # (a planner call like any other: its cap, cut to what the command's limit leaves)
        adapter.prepare(cut_to(args.plan_time_limit, deadline))
        try:
            report = run_episode(adapter, world, replanner, monitor=monitor, deadline=deadline)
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
        if args.video:
            data.update(video=args.video, video_frames=world.video_frames,
                        video_s=round(world.video_frames / world.options.fps, 1))
    if args.report:
        from vgp.replan.report import write_run_report

        page = write_run_report(args.report, adapter, report, data, args.video,
                                f"vgp run {Path(args.scenario).name} (policy {args.policy}, "
                                f"seed {args.seed})",
                                "cell to cell" if args.symbolic else "tool path, lifts included")
        data["report"] = str(page)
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
        print(f"plan base: {data['db']}")
        if args.video:
            print(f"video: {args.video} ({data['video_frames']} frames, {data['video_s']} s)")
        if args.report:
            print(f"report: {data['report']}")
    return 0 if report.success else 1


def add_parser(sub: Any) -> None:
    r = sub.add_parser(
        "run", help="execute a scenario with monitoring and replanning (paper §2)",
        description="Plan, execute step by step, observe after every step and replan on a "
        "discrepancy, choosing plan base, repair or replan; learned values persist in the "
        "plan base. In MuJoCo with vision unless --symbolic.")
    r.add_argument("scenario", metavar="SCENARIO.yaml",
                   help="a mixed_pieces or port scenario; its events: are the scheduled "
                   "disturbances")
    r.add_argument("--video", metavar="OUT.mp4",
                   help="record the simulation: both cameras and what vision read, H.264 "
                   "(default: none)")
    r.add_argument("--report", metavar="DIR",
                   help="write a run report into DIR: index.html with the video, boards, a "
                   "step timeline, plots and the JSON (default: none)")
    r.add_argument("--symbolic", action="store_true",
                   help="no physics or vision: steps and disturbances act on the symbolic state")
    r.add_argument("--policy", choices=POLICY_CHOICES, default="learned",
                   help="how to choose an alternative (default: learned)")
    r.add_argument("--improve", type=non_negative_float, default=0.0, metavar="S",
                   help="after the run, improve the plan from the start by anytime search "
                   "for the budget standing for S seconds (the same plan on any machine) and "
                   "file it in the plan base (default 0: no)")
    add_common(r, "plan base file (default: plans.sqlite in the user's data directory)")
    add_quiet(r, "the monitoring line per step")
    r.set_defaults(func=cmd_run)
