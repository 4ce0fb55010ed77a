"""The one planning path: from a loaded problem and options to a validated plan.

Every entry point — ``vgp solve``, ``vgp execute``, ``vgp run`` and its replanner, the
unified-planning engine and the Python API — calls :func:`plan`. The engine choice:

========================================  ================================================
input                                     engine
========================================  ================================================
``--planner fd`` / ``fd-opt``             Fast Downward through unified-planning
``--strategy lifted``                     the rules' lifted descent (no grounding)
``--strategy rollout`` / ``beam``         the pilot method / beam search over the lifted
                                          descent's choices (no grounding; rules needed);
                                          ``anytime``: widened until the limit
rules, no strategy, grounding estimated   the lifted descent; where it gives up, the ground
above ``LIFTED_ABOVE`` actions            search with the time left
otherwise                                 ground, then dfs (with rules) or gbfs (without),
                                          then shortcuts; with rules, where the clock ends
                                          the ground side, the lifted descent gets the
                                          reserve it was kept
``anytime`` / ``anytime_budget``          the plan above, then improved: the lifted branch
                                          and bound where the rules declare a lower bound
                                          (or the plan is lifted), else the ground engine's
                                          local search and probes. Never above the plan
                                          above, on any machine and any load
========================================  ================================================

Every solved outcome carries ``lower_bound`` and ``gap`` = (cost - lower_bound) / cost (0 for
a zero-cost plan) where a bound is known: the best of the rule file's ``(:lower-bound E)`` on
the start state, h-max on the ground task where it was grounded, and the cost itself where
the search was optimal (``fd-opt``).
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

from vgp.errors import InputError, PlanningError
from vgp.gps.engine import improve_plan
from vgp.gps.engine import plan as search
from vgp.gps.from_up import UnsupportedProblem
from vgp.gps.ground import GroundTask
from vgp.gps.heuristics import h_max
from vgp.gps.replay import replay
from vgp.gps.search import SearchResult
from vgp.gps.task import Task, gc_paused
from vgp.model.plan import Action
from vgp.planning import budget, lifted
from vgp.planning.fd import plan_fd
from vgp.planning.inputs import Problem
from vgp.planning.options import WIDE, PlanOptions
from vgp.planning.outcome import Outcome, Status
from vgp.planning.session import PlanningSession
from vgp.planning.validate import Verdict, validate
from vgp.rules.ast import RuleSet

if TYPE_CHECKING:  # the policy loads with a rule file (vgp.planning.session)
    from vgp.rules.policy import RulePolicy

# With rules and a clock, this share of the time limit is kept for the lifted descent, should
# grounding or search not finish by then (a 3x4 bay under load: grounding took the whole
# second, the descent has a plan in milliseconds).
RESCUE_SHARE = 0.1
# Before a plan is found, validation's reserve assumes this many steps a goal (boards: pick,
# move, place, move; ports: a few relocations a retrieval).
PLAN_STEPS_PER_GOAL = 4
# A budget run without a time limit still ends: the clock it is given [s].
BUDGET_CLOCK_S = 3600.0

_SESSION = PlanningSession()


def default_session() -> PlanningSession:
    """The process's session: rule files read once, no grounding cache."""
    return _SESSION


@dataclass
class _Found:
    """An outcome with what improving it needs: the ground task and search result it came
    from (None for lifted plans)."""

    outcome: Outcome
    grounded: GroundTask | None = None
    result: SearchResult | None = None


def plan(problem: Problem, options: PlanOptions | None = None,
         session: PlanningSession | None = None, *, started: float | None = None) -> Outcome:
    """Plan for ``problem``; ``time_s`` and the time limit count from ``started`` (a
    ``time.monotonic()`` value: a command's start, loading included) or from this call."""
    options = options or PlanOptions()
    session = session or _SESSION
    start = time.monotonic() if started is None else started
    deadline = None if options.time_limit is None else start + options.time_limit
    # Validation fits in the limit: its estimate is kept back from search and improvement.
    # (PDDL outside the engine's subset has no task: Fast Downward plans with it, and
    # unified-planning, which reads it for Fast Downward, validates)
    validator = options.validator if problem.engine_reads else "up"
    goals = len(problem.task.goal) if problem.engine_reads else len(problem.up_problem().goals)
    reserve = 0.0 if not options.validate or validator != "up" else budget.validation_reserve(
        _validation_estimate(problem, PLAN_STEPS_PER_GOAL * goals + 10), options.time_limit)
    search_deadline = None if deadline is None else deadline - reserve
    if options.planner != "gps":
        out = plan_fd(problem, _left(search_deadline), options.planner)
    else:
        try:
            out = _plan_gps(problem, options, session, search_deadline)
        except UnsupportedProblem as e:
            raise UnsupportedProblem(f"{e} (Fast Downward plans with it: --planner fd)"
                                     ) from None
    if options.validate:
        _validate(problem, out, deadline, validator)
    if out.solved and options.planner == "fd-opt" and options.bound:
        set_bound(out, out.cost)  # A* with an admissible heuristic: the cost is optimal
    elif out.solved and "lower_bound" in out.extra:
        set_bound(out, out.extra["lower_bound"])  # the gap to the validator's cost
    out.time_s = time.monotonic() - start
    return out


def check_fits(problem: Problem, options: PlanOptions, started: float,
               session: PlanningSession | None = None) -> None:
    """Refuse (InputError) a command whose rule file, not read yet, cannot be read in the
    time its limit leaves after ``started``: the commands' check before :func:`plan`."""
    session = session or _SESSION
    path = session.rules_path(options.rules, problem.domain_path)
    if path is not None and options.time_limit is not None and not session.has_rules(
            path, problem.domain_path):
        budget.check_rules(path, options.time_limit, time.monotonic() - started)


def _plan_gps(problem: Problem, options: PlanOptions, session: PlanningSession,
              deadline: float | None) -> Outcome:
    rules = session.rule_set(options.rules, problem.domain_path)
    policy = session.policy(rules, options.trace) if rules is not None else None
    strategy = options.strategy or ("dfs" if rules is not None else "gbfs")
    chosen = (options.strategy is None and rules is not None
              and session.prefer_lifted(problem.task))
    if strategy in WIDE:
        if rules is None:
            raise InputError(f"--strategy {strategy} searches the rules' choices: it needs "
                             "a rule file (--rules, or the domain's own)")
        width = options.rollout_k if strategy == "rollout" else options.beam_width
        found = _Found(lifted.wide(problem, rules, strategy, width, _left(deadline),
                                   options.anytime_budget, options.improving))
    elif strategy == "lifted" or chosen:
        found = _Found(lifted.descend(problem, rules, _left(deadline)))
        if chosen and not found.outcome.solved and _left(deadline, 0.0) > 0:
            # The descent is incomplete (it gives up on some general ports the ground search
            # solves): where vgp chose it, the ground search gets the time left.
            found = _ground_fallback(problem, found.outcome, policy, deadline, session)
    else:
        reserve = 0.0 if rules is None or options.time_limit is None else (
            RESCUE_SHARE * options.time_limit)
        found = _ground(problem, strategy, policy, rules, deadline, session, reserve)
    if options.improving and found.outcome.solved and strategy not in WIDE:
        found = _improve(problem, found, rules, policy, options, deadline)
    out = found.outcome
    if out.solved and options.bound:
        _bound(problem, found, rules, session, deadline)
    if rules is not None:
        path = session.rules_path(options.rules, problem.domain_path)
        if path is not None:
            out.extra["rules"] = str(path)
        if policy is not None:
            out.extra.setdefault("rule_firings", dict(policy.firings))
            out.trace = policy.trace
    return out


def _bound(problem: Problem, found: _Found, rules: RuleSet | None, session: PlanningSession,
           deadline: float | None) -> None:
    """``lower_bound`` and ``gap`` on a solved outcome, from what is known (the module); a
    lifted plan of a task small enough to ground is grounded for h-max in the time left."""
    bounds = []
    if "lower_bound" in found.outcome.extra:  # the search had it: the rules' on the start
        bounds.append(found.outcome.extra["lower_bound"])
    elif rules is not None and rules.lower_bound is not None:
        b = lifted.start_bound(problem, rules, deadline)
        if b is not None:
            bounds.append(b)
    gt = found.grounded
    if gt is None and not bounds and _left(deadline, 1.0) > 0 \
            and not session.prefer_lifted(problem.task):
        try:
            gt = session.ground(problem.task, deadline)
        except (TimeoutError, PlanningError):
            gt = None  # no bound in the time left: none reported
    if gt is not None:
        b = h_max(gt, gt.init)
        if b < math.inf:
            bounds.append(b)
    set_bound(found.outcome, max(bounds) if bounds else None)


def set_bound(out: Outcome, lower_bound: float | None) -> None:
    """Record ``lower_bound`` (integral costs: rounded up) and the gap it leaves."""
    if lower_bound is None or out.cost is None:
        return
    lb = math.ceil(lower_bound - 1e-9) if float(out.cost).is_integer() else lower_bound
    out.extra["lower_bound"] = lb
    out.extra["gap"] = round((out.cost - lb) / out.cost, 4) if out.cost else 0.0


def _ground(problem: Problem, strategy: str, policy: RulePolicy | None,
            rules: RuleSet | None, deadline: float | None, session: PlanningSession,
            reserve: float = 0.0) -> _Found:
    """The ground engine's plan, ending ``reserve`` seconds before the deadline; with rules,
    the lifted descent in that reserve where the clock (or the grounding cap) ends the ground
    side."""
    ground_deadline = None if deadline is None else deadline - reserve
    t0 = time.monotonic()
    why = ""
    try:
        with gc_paused():  # grounding, search and shortcutting allocate much, free little
            gt = session.ground(problem.task, ground_deadline)
            res = search(problem.task, strategy, _left(ground_deadline), policy=policy,
                         grounded=gt)
    except TimeoutError:
        gt, res, why = None, SearchResult(Status.TIMEOUT), "gave up while grounding"
    except PlanningError as e:  # beyond the grounding cap
        if rules is None:
            raise
        gt, res, why = None, SearchResult(Status.TIMEOUT), str(e)
    res.time_s = time.monotonic() - t0
    out = _search_outcome(res, strategy, why)
    if res.status is Status.TIMEOUT and rules is not None:
        rescued = lifted.descend(problem, rules, _left(deadline, 0.0))
        if rescued.solved:
            rescued.extra["ground"] = out.message
            rescued.extra["ground_wall_s"] = round(res.time_s, 4)
            return _Found(rescued)
    return _Found(out, gt, res)


def _ground_fallback(problem: Problem, lifted_out: Outcome, policy: RulePolicy | None,
                     deadline: float | None, session: PlanningSession) -> _Found:
    """The ground search's outcome with the time left, after the lifted one's; the lifted
    outcome where the task is too large to ground."""
    try:
        found = _ground(problem, "dfs", policy, None, deadline, session)  # no reserve left
    except PlanningError as e:  # beyond the grounding cap
        lifted_out.message += f"; no ground search: {e}"
        return _Found(lifted_out)
    found.outcome.extra["lifted"] = lifted_out.message
    found.outcome.extra["lifted_wall_s"] = round(lifted_out.time_s, 4)
    return found


def _search_outcome(res: SearchResult, strategy: str, why: str = "") -> Outcome:
    extra: dict[str, Any] = {"strategy": strategy, "generated": res.generated,
                             "decisions": res.decisions}
    if res.status is Status.SOLVED:
        extra["first_cost"] = res.first_cost
        if res.first_time_s is not None:
            extra["first_plan_wall_s"] = round(res.first_time_s, 4)
        return Outcome(Status.SOLVED, "gps", res.plan, res.cost, False, res.time_s, res.nodes,
                       extra=extra)
    if res.status is Status.UNSOLVABLE:
        return Outcome(Status.UNSOLVABLE, "gps", [], None, False, res.time_s, res.nodes,
                       message="search space exhausted: no plan exists", extra=extra)
    return Outcome(Status.TIMEOUT, "gps", [], None, False, res.time_s, res.nodes,
                   message=why or "gave up at the time or node limit", extra=extra)


def _improve(problem: Problem, found: _Found, rules: RuleSet | None,
             policy: RulePolicy | None, options: PlanOptions, deadline: float | None
             ) -> _Found:
    """``found``'s plan improved until the deadline or the budget; never above it."""
    first = found.outcome
    if deadline is None:
        if options.anytime_budget is None:
            return found  # no end to an unbounded improvement
        deadline = time.monotonic() + BUDGET_CLOCK_S
    t0 = time.monotonic()
    bounded = rules is not None and rules.lower_bound is not None
    if options.on_better is not None and first.cost is not None:
        options.on_better(first.cost)  # the first plan's, before any improvement
    if bounded or found.grounded is None:
        better = lifted.branch_and_bound(problem, rules, _left(deadline, 0.0),
                                         options.anytime_budget, first.plan, options.on_better)
        first.extra["search"] = better.extra.get("search", {})
        if better.solved and better.cost is not None and first.cost is not None \
                and better.cost < first.cost:
            better.extra["first_cost"] = first.extra.get("first_cost", first.cost)
            better.extra["improved_from"] = first.extra.get("strategy")
            better.nodes = (first.nodes or 0) + (better.nodes or 0)
            first = better
    else:
        assert found.result is not None
        res = replace(found.result, decisions=dict(found.result.decisions))
        improve_plan(found.grounded, res, deadline, options.anytime_budget, options.seed,
                     policy, on_better=options.on_better)
        first.plan, first.cost, first.extra["decisions"] = res.plan, res.cost, res.decisions
        found = _Found(first, found.grounded, res)
    first.extra["improve_wall_s"] = round(time.monotonic() - t0, 4)
    found.outcome = first
    return found


def _validate(problem: Problem, out: Outcome, deadline: float | None = None,
              validator: str = "vgp") -> None:
    """The validator's verdict on a ground plan (lifted plans carry the replay's); the
    reported cost is the validator's. ``"vgp"``: the task-level replay; ``"up"``:
    unified-planning's, unless its estimate does not fit in the time left, where the replay
    checks the plan instead and ``validation`` says why."""
    if not out.solved or out.extra.get("validated_by") == "vgp replay":
        return
    if validator == "vgp":
        _replay(problem, out)
        return
    estimate = _validation_estimate(problem, len(out.plan))
    left = _left(deadline, math.inf)
    if estimate > left and problem.engine_reads:
        _replay(problem, out)
        out.extra["validation"] = (f"unified-planning's estimated {estimate:.2g} s did not fit "
                                   f"in the {left:.2g} s left")
        return
    verdict = validate(problem.validation_problem(out.plan), out.plan)
    out.verdict, out.valid = verdict, verdict.valid
    if verdict.valid:
        out.cost = verdict.cost
        out.extra["validated_by"] = "unified-planning"
    else:
        out.status, out.message = Status.ERROR, verdict.describe()


def replay_verdict(task: Task, plan: list[Action]) -> Verdict:
    """vgp's replay of ``plan`` on ``task`` as a validator's verdict."""
    ok, cost, why = replay(task, plan)
    step = re.match(r"step (\d+): (.*)", why)
    return Verdict(ok, cost if ok else None, int(step[1]) if step else None,
                   step[2] if step else why)


def _replay(problem: Problem, out: Outcome) -> None:
    out.verdict = replay_verdict(problem.task, out.plan)
    out.valid = out.verdict.valid
    out.extra["validated_by"] = "vgp replay"
    if out.valid:
        out.cost = out.verdict.cost
    else:
        out.status, out.message = Status.ERROR, out.verdict.describe()


def _validation_estimate(problem: Problem, steps: int) -> float:
    """unified-planning's estimated seconds to validate ``steps`` actions on ``problem``: a
    problem it read already costs the steps; PDDL files are read first (their bytes); one
    from data is written and read again."""
    if problem.read_by_up:
        files = [] if problem.up_read else [problem.domain_path, problem.problem_path]
        return budget.validation_s(sum(p.stat().st_size for p in files if p is not None), 0,
                                   steps)
    domain = problem.domain_path.stat().st_size if problem.domain_path else 0
    task = problem.task
    return budget.validation_s(domain, len(task.objects) + len(task.init) + len(task.goal)
                               + steps, steps)


def _left(deadline: float | None, default: float | None = None) -> Any:
    """Seconds until ``deadline`` (never negative); ``default`` where there is none."""
    if deadline is None:
        return default
    return max(0.0, deadline - time.monotonic())
