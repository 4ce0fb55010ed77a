"""``vgp validate``: check a plan with unified-planning's validator."""

from __future__ import annotations

import argparse
import json
from typing import Any

from vgp.cli.common import EXIT_NO_PLAN, EXIT_OK


def cmd_validate(args: argparse.Namespace) -> int:
    from vgp.files import check_file
    from vgp.model.plan import read_plan
    from vgp.pddl import parse_problem
    from vgp.planning.validate import validate

    for path in (args.domain, args.problem, args.plan):  # refused before the slow PDDL parse
        check_file(path)
    problem = parse_problem(args.domain, args.problem)
    plan = read_plan(args.plan)
    verdict = validate(problem, plan)
    if args.json:
        print(json.dumps({"valid": verdict.valid, "cost": verdict.cost,
                          "failing_step": verdict.failing_step, "reason": verdict.reason}))
    else:
        print(verdict.describe())
    return EXIT_OK if verdict.valid else EXIT_NO_PLAN




def add_parser(sub: Any) -> None:
    v = sub.add_parser("validate", help="check a plan with unified-planning's validator",
                       description="Replay PLAN on the PDDL problem with unified-planning's "
                       "validator; print whether it is valid, its cost or the first failing "
                       "step and why. Exit 0 valid, 1 invalid, 2 bad input.")
    v.add_argument("domain", metavar="DOMAIN.pddl", help="the PDDL domain")
    v.add_argument("problem", metavar="PROBLEM.pddl", help="the PDDL problem")
    v.add_argument("plan", metavar="PLAN", help="the plan, one (action args) a line (IPC)")
    v.add_argument("--json", action="store_true",
                   help="print one JSON object: valid, cost, failing_step, reason")
    v.set_defaults(func=cmd_validate)

