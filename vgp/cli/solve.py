"""``vgp solve``: plan for a scenario or a PDDL domain and problem, print the validated plan."""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from vgp.cli.argtypes import positive_float, positive_int
from vgp.cli.common import EXIT_NO_PLAN, EXIT_OK, write
from vgp.errors import PlanningError

if TYPE_CHECKING:
    from vgp.rules import RulePolicy
    from vgp.solve import Outcome, Problem


def cmd_solve(args: argparse.Namespace) -> int:
    from vgp.model.plan import format_plan
    from vgp.solve import load, solve

    problem = load(args.inputs)
    policy = None
    rules_path = None
    if args.planner == "gps" and not args.no_rules:
        from vgp.rules import RulePolicy, load_rules, rules_for_domain

        rules_path = Path(args.rules) if args.rules else rules_for_domain(problem.domain_path)
        if rules_path is not None:
            policy = RulePolicy(load_rules(rules_path, problem.domain_path), trace=args.trace)
    # Rules steer the depth-first regime; without them greedy best-first is the default.
    strategy = args.strategy or ("dfs" if policy is not None else "gbfs")
    anytime = args.anytime or args.anytime_budget is not None
    # Lifted: when asked, when grounding would be too large, or for an anytime run whose
    # rules declare a lower bound (the lifted branch and bound is what cuts with it).
    auto = args.planner == "gps" and args.strategy is None and policy is not None
    too_big = auto and _too_big_to_ground(problem)
    bounded = auto and not too_big and anytime and policy is not None \
        and policy.rules.lower_bound is not None
    if args.planner == "gps" and (args.strategy == "lifted" or too_big or bounded):
        out = _solve_lifted(problem, args, policy, strategy, anytime, too_big, bounded)
    else:
        out = solve(problem, args.planner, args.time_limit, strategy, anytime=anytime,
                    policy=policy, anytime_budget=args.anytime_budget)
    if out.valid:  # lifted plans say "vgp replay"; the others went through unified-planning
        out.extra.setdefault("validated_by", "unified-planning")
    if policy is not None:
        out.extra["rules"] = str(rules_path)
        out.extra.setdefault("rule_firings", policy.firings)
        if args.trace and policy.trace is not None:
            from vgp.rules import format_trace

            sys.stderr.write(format_trace(policy.trace, only_fired=False) + "\n")
    if args.json:
        print(json.dumps(out.to_json()))
    elif out.status == "solved":
        sys.stderr.write(f"; {out.planner}: {len(out.plan)} steps, valid, {out.time_s:.3f} s, "
                         f"{out.nodes} nodes\n")
    else:
        sys.stderr.write(f"{out.planner}: {out.status}: {out.message}\n")
    if out.status == "solved":
        text = format_plan(out.plan, out.cost)
        if args.output:
            write(text, args.output)
        elif not args.json:
            sys.stdout.write(text)
        return EXIT_OK
    return EXIT_NO_PLAN


def _solve_lifted(problem: Problem, args: argparse.Namespace, policy: RulePolicy | None,
                  strategy: str, anytime: bool, too_big: bool, bounded: bool) -> Outcome:
    """The lifted engine's outcome, asked for or chosen by vgp: ``too_big`` to ground, or
    ``bounded``: an anytime run with rules that declare a lower bound. Where vgp chose it,
    the ground engine helps where the lifted one is incomplete."""
    from vgp.gps.grounding_size import grounding_s
    from vgp.gps.lifted_solve import solve_lifted
    from vgp.solve import solve

    # A budget run must not depend on the clock: it waits for each first plan (the time
    # limit only ends it), where a run against the clock gives up on them in time.
    clocked = bounded and args.anytime_budget is None
    incumbent, spent = None, 0.0
    if bounded and grounding_s(problem.task) <= args.time_limit / 5:
        # Cheap to ground: the ground engine's first plan (its own tie-breaks, then its
        # shortcuts) is the incumbent, so that --anytime does not end above it.
        t0 = time.monotonic()
        with contextlib.suppress(PlanningError):  # beyond the grounding cap after all
            first = solve(problem, args.planner,
                          args.time_limit / 5 if clocked else args.time_limit, strategy,
                          policy=policy, check=False)
            if first.status == "unsolvable":  # proven: nothing to search for
                return first
            incumbent = first if first.status == "solved" else None
        spent = time.monotonic() - t0
    out = solve_lifted(problem, policy.rules if policy else None, args.time_limit - spent,
                       anytime=anytime, budget=args.anytime_budget,
                       first_within=args.time_limit / 4 if clocked else None,
                       incumbent=incumbent)
    left = args.time_limit - spent - out.time_s
    if (too_big or bounded) and out.status != "solved" and left > 0:
        # The lifted descent is incomplete (it gives up on some general ports the ground
        # search solves): where vgp chose it, the ground search gets the time left.
        out = _ground_fallback(out, left, lambda t: solve(
            problem, args.planner, t, strategy, anytime=anytime, policy=policy,
            anytime_budget=args.anytime_budget))
    if spent:
        out.time_s += spent
        out.extra["ground_first_s"] = round(spent, 4)
    if incumbent is not None and "first_cost" in incumbent.extra:  # the search began there
        out.extra["first_cost"] = incumbent.extra["first_cost"]
    return out


def _ground_fallback(lifted: Outcome, left: float, search: Callable[[float], Outcome]
                     ) -> Outcome:
    """The ground search's outcome with ``left`` seconds, after the lifted one's; the lifted
    outcome where the task is too large to ground."""
    try:
        out = search(left)
    except PlanningError as e:  # beyond the grounding cap
        lifted.message += f"; no ground search: {e}"
        return lifted
    out.time_s += lifted.time_s
    out.extra["lifted"] = lifted.message
    out.extra["lifted_s"] = round(lifted.time_s, 4)
    return out


def _too_big_to_ground(problem: Problem) -> bool:
    from vgp.gps.grounding_size import prefer_lifted

    return prefer_lifted(problem.task)




def add_parser(sub: Any) -> None:
    from vgp.gps.engine import STRATEGIES
    from vgp.solve import PLANNERS

    s = sub.add_parser("solve", help="plan for a scenario or a PDDL domain and problem",
                       description="Plan for SCENARIO.yaml, or DOMAIN.pddl PROBLEM.pddl; the plan "
                       "is validated by unified-planning before it is printed (IPC form); "
                       "lifted plans (large boards) by vgp's replay of every action.")
    s.add_argument("inputs", nargs="+", metavar="FILE",
                   help="SCENARIO.yaml, or DOMAIN.pddl PROBLEM.pddl")
    s.add_argument("--planner", choices=sorted(PLANNERS), default="gps",
                   help="gps: vgp's means-ends engine (default); fd: Fast Downward lama-first; "
                   "fd-opt: Fast Downward A* with LM-cut")
    s.add_argument("--strategy", choices=sorted([*STRATEGIES, "lifted"]), default=None,
                   help="gps search: dfs (backtracking in the rules' order; default with rules) "
                   "or gbfs (greedy best-first; default without rules); lifted: rule-guided "
                   "means-ends without grounding (default with rules when grounding would "
                   "exceed 100,000 actions: boards of 18x18 and up; no --trace; --anytime: "
                   "branch and bound over the rules' choices, cut by the rule file's "
                   "lower bound), "
                   "its plan checked by replaying it on the task instead of by "
                   "unified-planning (JSON: validated_by)")
    rules = s.add_mutually_exclusive_group()
    rules.add_argument("--rules", metavar="FILE",
                       help="control rules (default: the domain's .rules file beside it)")
    rules.add_argument("--no-rules", action="store_true", help="plan without control rules")
    s.add_argument("--trace", action="store_true",
                   help="print every decision: candidates and the rules that fired")
    s.add_argument("--time-limit", type=positive_float, default=60.0, metavar="S",
                   help="seconds (default 60)")
    s.add_argument("--anytime", action="store_true",
                   help="gps: keep improving the first plan until the time limit (local "
                   "search on the plan, probes at the rules' 2nd/3rd choices, weighted A*); "
                   "with rules, a first plan comes from the lifted descent before grounding "
                   "(first_plan_s in --json); with rules that declare a (:lower-bound ...) "
                   "(the port's), the lifted branch and bound instead (--strategy lifted), "
                   "from the ground engine's first plan where grounding is cheap")
    s.add_argument("--anytime-budget", type=positive_int, metavar="N",
                   help="gps: --anytime that stops after N plan rewrites (no weighted A*; "
                   "with --strategy lifted: N expansions), so the plan does not depend on "
                   "the machine's load when the time limit is not reached first")
    s.add_argument("-o", "--output", metavar="PLAN", help="write the plan to PLAN")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.set_defaults(func=cmd_solve)

