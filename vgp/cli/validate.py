"""``vgp validate``: check a plan by vgp's replay (default) or unified-planning's validator."""

from __future__ import annotations

import argparse
import json
from typing import Any

from vgp.cli.common import EXIT_NO_PLAN, EXIT_OK
from vgp.planning.options import VALIDATORS


def cmd_validate(args: argparse.Namespace) -> int:
    from vgp.files import check_file

    for path in (args.domain, args.problem, args.plan):  # refused before the PDDL is read
        check_file(path)
    verdict, by = _verdict(args)
    if args.json:
        print(json.dumps({"valid": verdict.valid, "cost": verdict.cost,
                          "failing_step": verdict.failing_step, "reason": verdict.reason,
                          "validated_by": by}))
    else:
        print(verdict.describe())
    return EXIT_OK if verdict.valid else EXIT_NO_PLAN


def _verdict(args: argparse.Namespace) -> tuple[Any, str]:
    """The verdict and who gave it. vgp's replay needs only vgp's reader (no unified-planning
    import, 2 s of start-up); PDDL outside the engine's subset goes to unified-planning."""
    from vgp.model.plan import read_plan
    from vgp.planning.inputs import load

    problem = load([args.domain, args.problem])
    plan = read_plan(args.plan)
    if args.validate == "vgp" and problem.engine_reads:
        from vgp.planning.plan import replay_verdict

        return replay_verdict(problem.task, plan), "vgp replay"
    from vgp.planning.validate import validate

    return validate(problem.up_problem(), plan), "unified-planning"


def add_parser(sub: Any) -> None:
    v = sub.add_parser("validate", help="check a plan against a PDDL domain and problem",
                       description="Replay PLAN on the PDDL problem; print whether it is "
                       "valid, its cost or the first failing step and why. Exit 0 valid, "
                       "1 invalid, 2 bad input.")
    v.add_argument("domain", metavar="DOMAIN.pddl", help="the PDDL domain")
    v.add_argument("problem", metavar="PROBLEM.pddl", help="the PDDL problem")
    v.add_argument("plan", metavar="PLAN", help="the plan, one (action args) a line (IPC)")
    v.add_argument("--validate", choices=VALIDATORS, default="vgp",
                   help="who checks the plan: vgp (replay of every action on vgp's reading "
                   "of the task, differentially tested against unified-planning's "
                   "validator) or up (unified-planning's validator; also used where the "
                   "PDDL is outside vgp's reader's subset) (default: vgp)")
    v.add_argument("--json", action="store_true",
                   help="print one JSON object: valid, cost, failing_step, reason, "
                   "validated_by")
    v.set_defaults(func=cmd_validate)
