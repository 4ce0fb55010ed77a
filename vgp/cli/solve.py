"""``vgp solve``: plan for a scenario or a PDDL domain and problem, print the validated plan."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from vgp.cli.argtypes import positive_float, positive_int
from vgp.cli.common import EXIT_NO_PLAN, EXIT_OK, write
from vgp.cli.progress import CostLines, add_quiet, on_terminal
from vgp.planning.options import PLANNERS, STRATEGIES, VALIDATORS, PlanOptions


def options_from(args: argparse.Namespace, started: float | None = None) -> PlanOptions:
    """The planning options a command's arguments ask for (with ``started``: an anytime run
    on a terminal prints a line per better plan)."""
    rules: Any = None if args.no_rules else (Path(args.rules) if args.rules else "default")
    on_better = CostLines(started) if started is not None and on_terminal(args) else None
    return PlanOptions(planner=args.planner, strategy=args.strategy, rules=rules,
                       time_limit=args.time_limit, anytime=args.anytime,
                       anytime_budget=args.anytime_budget, trace=args.trace,
                       validator=getattr(args, "validate", "vgp"), on_better=on_better,
                       rollout_k=getattr(args, "rollout_k", 3),
                       beam_width=getattr(args, "beam_width", 10))


def cmd_solve(args: argparse.Namespace) -> int:
    from vgp.model.plan import format_plan
    from vgp.planning import load, plan
    from vgp.planning.budget import start_clock
    from vgp.planning.inputs import import_scenario_readers
    from vgp.planning.plan import check_fits

    if len(args.inputs) == 1:
        import_scenario_readers(rules=args.planner == "gps" and not args.no_rules)
    # the limit and time_s: all but start-up (unified-planning's import where it is used)
    started = start_clock(up=args.planner != "gps" or args.validate == "up")
    problem, options = load(args.inputs, args.time_limit), options_from(args, started)
    check_fits(problem, options, started)
    out = plan(problem, options, started=started)
    if args.trace and out.trace is not None:
        from vgp.rules import format_trace

        sys.stderr.write(format_trace(out.trace, only_fired=False) + "\n")
    if args.json:
        print(json.dumps(out.to_json()))
    elif args.quiet:
        pass
    elif out.solved:
        rules = f", rules {out.extra['rules']}" if "rules" in out.extra else ""
        sys.stderr.write(f"; {out.planner}: {len(out.plan)} steps, valid, {out.time_s:.3f} s, "
                         f"{out.nodes} nodes{rules}\n")
    else:
        sys.stderr.write(f"{out.planner}: {out.status}: {out.message}\n")
    if not out.solved:
        return EXIT_NO_PLAN
    text = format_plan(out.plan, out.cost, bound_note(out.extra))
    if args.output:
        write(text, args.output)
    elif not args.json:
        sys.stdout.write(text)
    return EXIT_OK


def bound_note(extra: dict[str, Any]) -> str | None:
    """The cost footer's comment where a lower bound is known: ``lower bound 20, gap 9.1%``."""
    if "lower_bound" not in extra:
        return None
    return f"lower bound {extra['lower_bound']}, gap {100 * extra['gap']:.1f}%"


def add_parser(sub: Any) -> None:
    s = sub.add_parser("solve", help="plan for a scenario or a PDDL domain and problem",
                       description="Plan for SCENARIO.yaml, or DOMAIN.pddl PROBLEM.pddl; the plan "
                       "is validated before it is printed (IPC form; --validate says by whom); "
                       "lifted plans (large boards) by vgp's replay of every action.")
    s.add_argument("inputs", nargs="+", metavar="FILE",
                   help="SCENARIO.yaml, or DOMAIN.pddl PROBLEM.pddl")
    s.add_argument("--planner", choices=PLANNERS, default="gps",
                   help="gps: vgp's means-ends engine (default); fd: Fast Downward lama-first; "
                   "fd-opt: Fast Downward A* with LM-cut")
    s.add_argument("--strategy", choices=STRATEGIES, default=None,
                   help="gps search: dfs (backtracking in the rules' order; default with rules) "
                   "or gbfs (greedy best-first; default without rules); lifted: rule-guided "
                   "means-ends without grounding (default with rules when grounding would "
                   "exceed 100,000 actions: boards of 18x18 and up; no --trace; --anytime: "
                   "branch and bound over the rules' choices, cut by the rule file's "
                   "lower bound); rollout: the pilot method over the rules' choices (each of "
                   "the top --rollout-k children completed by the rules' first choices, the "
                   "cheapest taken); beam: the best --beam-width states per depth by cost so "
                   "far plus the rule file's lower bound (both need rules, never ground; "
                   "--anytime widens them); lifted, rollout and beam have "
                   "their plan checked by replaying it on the task instead of by "
                   "unified-planning (JSON: validated_by)")
    s.add_argument("--rollout-k", type=positive_int, default=3, metavar="K",
                   help="--strategy rollout: the children of each state that are completed "
                   "(default 3)")
    s.add_argument("--beam-width", type=positive_int, default=10, metavar="W",
                   help="--strategy beam: the states kept per depth, each expanded into its "
                   "top W children (default 10)")
    rules = s.add_mutually_exclusive_group()
    rules.add_argument("--rules", metavar="FILE",
                       help="control rules (default: the domain's .rules file beside it)")
    rules.add_argument("--no-rules", action="store_true", help="plan without control rules")
    s.add_argument("--trace", action="store_true",
                   help="print every decision: candidates and the rules that fired")
    s.add_argument("--time-limit", type=positive_float, default=60.0, metavar="S",
                   help="seconds for the whole command after start-up (the interpreter "
                   "and library imports): loading, grounding, search, improvement, "
                   "validation (unified-planning where its estimate fits, else vgp's "
                   "replay) and writing; an input that cannot load in time is refused up "
                   "front, exit 2 (default 60)")
    s.add_argument("--anytime", action="store_true",
                   help="gps: start from the plan the same command without --anytime "
                   "gives, and keep improving it until the time limit: with rules that "
                   "declare a (:lower-bound ...) (the port's) or a lifted plan, by branch and "
                   "bound over the rules' choices; otherwise by local search on the plan, "
                   "probes at the rules' 2nd/3rd choices and weighted A*. Never above the "
                   "plain command's plan")
    s.add_argument("--anytime-budget", type=positive_int, metavar="N",
                   help="gps: --anytime that stops after N plan rewrites (no weighted A*; "
                   "the branch and bound: N expansions), so the plan does not depend on "
                   "the machine's load when the time limit is not reached first")
    s.add_argument("--validate", choices=VALIDATORS, default="vgp",
                   help="who checks the plan before it is printed: vgp (replay of every "
                   "action on the task, differentially tested against unified-planning's "
                   "validator) or up (unified-planning's validator, where its estimate fits "
                   "in the time left; JSON: validated_by) (default: vgp)")
    s.add_argument("-o", "--output", metavar="PLAN", help="write the plan to PLAN")
    s.add_argument("--json", action="store_true",
                   help="print one JSON object (time_s: the whole command's seconds after "
                   "start-up, loading and validation included; lower_bound and gap = "
                   "(cost - lower_bound) / cost where a bound is known: the rule file's "
                   "(:lower-bound ...) on the start state, h-max on a ground task, or the "
                   "cost of an optimal search)")
    add_quiet(s, "the summary line (planner, steps, time, rule file)")
    s.set_defaults(func=cmd_solve)

