"""vgp's engine in unified-planning: ``OneshotPlanner(name="vgp")`` and
``AnytimePlanner(name="vgp")`` work after ``import vgp`` (see :mod:`vgp.up_registration`).

Parameters (``params={...}``; strings are read too, as unified-planning passes them):
``strategy`` (``gbfs``, ``dfs``; by default dfs with rules, gbfs without), ``rules`` (a
control-rule file, checked against the problem's own domain), ``anytime`` (keep improving the
plan until the timeout or the budget), ``anytime_budget`` (plan rewrites: the same plan on any
machine), ``seed`` (of the improvement's perturbations). Any other parameter is refused when
the engine is made.

Statuses, vgp's on the left:

=================  =========================  ==========================================
solved             ``SOLVED_SATISFICING``     vgp proves no optimality
unsolvable         ``UNSOLVABLE_PROVEN``      the whole search space was searched
gave-up            ``UNSOLVABLE_INCOMPLETELY``  an incomplete search ended without a plan
timeout            ``TIMEOUT``                the clock or a node budget
error              ``INTERNAL_ERROR``         an invalid plan, or planning failed
(not translated)   ``UNSUPPORTED_PROBLEM``    a kind or construct vgp does not plan with
=================  =========================  ==========================================

Every plan is checked by unified-planning's validator on the planning path before it is
returned; the cost reported is the validator's.
"""

from __future__ import annotations

import re
import time
import warnings
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import IO, Any

from unified_planning.engines import (
    Engine,
    LogLevel,
    LogMessage,
    PlanGenerationResult,
    PlanGenerationResultStatus,
)
from unified_planning.engines.mixins import AnytimePlannerMixin, OneshotPlannerMixin
from unified_planning.engines.mixins.anytime_planner import AnytimeGuarantee
from unified_planning.model import ProblemKind
from unified_planning.plans import ActionInstance, SequentialPlan

from vgp.errors import InputError, PlanningError, read_text
from vgp.gps.engine import STRATEGIES
from vgp.gps.from_up import UnsupportedProblem, task_from_up
from vgp.gps.task import Task
from vgp.rules import RuleSet, Signature, load_rules_text
from vgp.solve import Outcome

PARAMETERS = ("anytime", "anytime_budget", "rules", "seed", "strategy")
# The anytime mode's improvement rounds: rewrites of the first, doubled from round to round.
FIRST_ROUND_BUDGET = 100

_STATUS = {
    "solved": PlanGenerationResultStatus.SOLVED_SATISFICING,
    "unsolvable": PlanGenerationResultStatus.UNSOLVABLE_PROVEN,
    "gave-up": PlanGenerationResultStatus.UNSOLVABLE_INCOMPLETELY,
    "timeout": PlanGenerationResultStatus.TIMEOUT,
    "error": PlanGenerationResultStatus.INTERNAL_ERROR,
}


@dataclass(frozen=True)
class _Options:
    """The fields of the planning path's options this engine sets."""

    strategy: str | None = None
    rules: RuleSet | None = None
    time_limit: float | None = None
    anytime: bool = False
    anytime_budget: int | None = None
    seed: int = 0


def _plan(up_problem: Any, options: _Options) -> Outcome:
    """The planning path: plan for ``up_problem``, validate a plan found (a plan that fails
    is status error). Raises :class:`UnsupportedProblem` where the problem cannot be read."""
    from vgp.gps.engine import plan
    from vgp.gps.task import gc_paused
    from vgp.rules import RulePolicy
    from vgp.validate import validate

    task = task_from_up(up_problem)
    policy = RulePolicy(options.rules) if options.rules is not None else None
    strategy = options.strategy or ("dfs" if policy is not None else "gbfs")
    improving = options.anytime or options.anytime_budget is not None
    # A budget run without a clock still ends at its budget; the engine wants a deadline.
    limit = options.time_limit if options.time_limit is not None or not improving else 3600.0
    with gc_paused():
        res = plan(task, strategy, limit, policy=policy, anytime=improving,
                   anytime_budget=options.anytime_budget, seed=options.seed)
    out = Outcome(res.status.value, "gps", res.plan, res.cost, False, res.time_s, res.nodes,
                  extra={"strategy": strategy, "decisions": res.decisions})
    if policy is not None:
        out.extra["rule_firings"] = dict(policy.firings)
    if out.status == "solved":
        verdict = validate(up_problem, out.plan)
        out.valid, out.cost = verdict.valid, verdict.cost
        if not verdict.valid:
            out.status, out.message = "error", verdict.describe()
    return out


def up_status(status: str) -> PlanGenerationResultStatus:
    """Unified-planning's status for one of vgp's."""
    return _STATUS[str(status)]


class VgpEngine(Engine, OneshotPlannerMixin, AnytimePlannerMixin):  # type: ignore[misc]
    """The means-ends engine on classical problems, oneshot or anytime."""

    def __init__(self, **params: Any) -> None:
        Engine.__init__(self)
        OneshotPlannerMixin.__init__(self)
        AnytimePlannerMixin.__init__(self)
        unknown = sorted(set(params) - set(PARAMETERS))
        if unknown:
            raise InputError(f"vgp engine: unknown parameter {', '.join(map(repr, unknown))} "
                             f"(known: {', '.join(PARAMETERS)})")
        strategy = params.get("strategy")
        if strategy is not None and strategy not in STRATEGIES:
            raise InputError(f"vgp engine: unknown strategy {strategy!r} "
                             f"(known: {', '.join(STRATEGIES)})")
        self._strategy: str | None = strategy
        rules = params.get("rules")
        self._rules_path = None if rules is None else Path(rules)
        # Read now, so that a missing file is said at once; checked against each problem.
        self._rules_text = None if self._rules_path is None else read_text(self._rules_path)
        self._anytime = _flag("anytime", params.get("anytime", False))
        budget = params.get("anytime_budget")
        self._budget = None if budget is None else _integer("anytime_budget", budget, 1)
        self._seed = _integer("seed", params.get("seed", 0), 0)

    @property
    def name(self) -> str:
        return "vgp"

    @staticmethod
    def supported_kind() -> ProblemKind:
        kind = ProblemKind()
        kind.set_problem_class("ACTION_BASED")
        kind.set_typing("FLAT_TYPING")
        kind.set_typing("HIERARCHICAL_TYPING")
        kind.set_conditions_kind("NEGATIVE_CONDITIONS")
        kind.set_conditions_kind("EQUALITIES")
        kind.set_quality_metrics("ACTIONS_COST")
        kind.set_quality_metrics("PLAN_LENGTH")
        kind.set_actions_cost_kind("INT_NUMBERS_IN_ACTIONS_COST")
        kind.set_actions_cost_kind("REAL_NUMBERS_IN_ACTIONS_COST")  # integral values only
        kind.set_actions_cost_kind("STATIC_FLUENTS_IN_ACTIONS_COST")
        kind.set_initial_state("UNDEFINED_INITIAL_NUMERIC")
        return kind

    @staticmethod
    def supports(problem_kind: ProblemKind) -> bool:
        return bool(problem_kind <= VgpEngine.supported_kind())

    @staticmethod
    def ensures(anytime_guarantee: AnytimeGuarantee) -> bool:
        return bool(anytime_guarantee == AnytimeGuarantee.INCREASING_QUALITY)

    def _solve(
        self, problem: Any, heuristic: Callable[..., Any] | None = None,
        timeout: float | None = None, output_stream: IO[str] | None = None,
    ) -> PlanGenerationResult:
        _warn_ignored(heuristic, output_stream)
        options = _Options(time_limit=timeout, anytime=self._anytime,
                           anytime_budget=self._budget)
        return self._result(problem, *self._run(problem, options))

    def _get_solutions(
        self, problem: Any, timeout: float | None = None, output_stream: IO[str] | None = None,
    ) -> Iterator[PlanGenerationResult]:
        """The first plan, then each strictly cheaper one: improvement rounds of doubling
        rewrite budgets (up to ``anytime_budget``), each from the start, so that a round's
        plan does not depend on the load; they end at the timeout, at the budget, or when a
        round ends before its budget (the improvement has nothing left to try)."""
        _warn_ignored(None, output_stream)
        deadline = None if timeout is None else time.monotonic() + timeout
        out, failure = self._run(problem, _Options(time_limit=timeout))
        yield self._result(problem, out, failure)
        if out is None or out.status != "solved" or out.cost is None:
            return
        best = out.cost
        budget = FIRST_ROUND_BUDGET
        while True:
            if self._budget is not None:
                budget = min(budget, self._budget)
            left = None if deadline is None else deadline - time.monotonic()
            if left is not None and left <= 0:
                return
            out, failure = self._run(problem, _Options(time_limit=left, anytime_budget=budget))
            if out is not None and out.status == "solved" and out.cost is not None \
                    and out.cost < best:
                best = out.cost
                yield self._result(problem, out, failure)
            spent = 0 if out is None else out.extra.get("decisions", {}).get(
                "anytime-rewrites", 0)
            if budget == self._budget or spent < budget:
                return
            budget *= 2

    def _run(self, problem: Any, options: _Options
             ) -> tuple[Outcome | None, tuple[PlanGenerationResultStatus, str] | None]:
        """The planning path's outcome, or the status and message that stand for it."""
        if not self.supports(problem.kind):
            return None, (PlanGenerationResultStatus.UNSUPPORTED_PROBLEM,
                          "vgp does not support this kind of problem")
        options = replace(options, strategy=self._strategy, seed=self._seed)
        try:
            if self._rules_text is not None:
                options = replace(options, rules=self._rules(problem))
            return _plan(problem, options), None
        except UnsupportedProblem as e:
            return None, (PlanGenerationResultStatus.UNSUPPORTED_PROBLEM, str(e))
        except InputError:
            raise  # the user's rule file does not fit the problem: said as such
        except PlanningError as e:  # e.g. too large to ground, a cost left undefined
            return None, (PlanGenerationResultStatus.INTERNAL_ERROR, str(e))

    def _rules(self, problem: Any) -> RuleSet:
        assert self._rules_text is not None
        # A unified-planning problem keeps no domain name: the rule file's is taken, and every
        # name its rules use is still checked against the problem.
        m = re.search(r"\(\s*control-rules\s+([^\s()]+)", self._rules_text)
        domain = m.group(1).lower() if m else str(problem.name)
        sig = _signature(domain, problem, task_from_up(problem))
        return load_rules_text(self._rules_text, sig, self._rules_path)

    def _result(self, problem: Any, out: Outcome | None,
                failure: tuple[PlanGenerationResultStatus, str] | None
                ) -> PlanGenerationResult:
        if out is None:
            assert failure is not None
            status, message = failure
            return PlanGenerationResult(status, None, self.name,
                                        log_messages=[LogMessage(LogLevel.INFO, message)])
        metrics = {"time_s": f"{out.time_s:.4f}", "nodes": str(out.nodes)}
        if "strategy" in out.extra:
            metrics["strategy"] = str(out.extra["strategy"])
        if "rule_firings" in out.extra:
            metrics["rule_firings"] = str(sum(out.extra["rule_firings"].values()))
        logs = [LogMessage(LogLevel.INFO, out.message)] if out.message else []
        plan = None
        if out.status == "solved":
            if not out.valid:  # never a plan the validator has not passed
                return PlanGenerationResult(
                    PlanGenerationResultStatus.INTERNAL_ERROR, None, self.name, metrics,
                    [LogMessage(LogLevel.ERROR, out.message or "the plan was not validated")])
            plan = _up_plan(problem, out)
            metrics["cost"] = str(out.cost)
        return PlanGenerationResult(up_status(out.status), plan, self.name, metrics, logs)


def _up_plan(problem: Any, out: Outcome) -> SequentialPlan:
    actions = {a.name: a for a in problem.actions}
    objects = {str(o.name): o for o in problem.all_objects}
    return SequentialPlan([ActionInstance(actions[a.name], tuple(objects[x] for x in a.args))
                           for a in out.plan])


def _signature(domain: str, problem: Any, task: Task) -> Signature:
    """What a rule file may name, from the problem itself (it may come from no file)."""

    def type_name(t: Any) -> str | None:
        return str(t.name) if t.is_user_type() else None

    predicates: dict[str, tuple[str | None, ...]] = {}
    functions: dict[str, tuple[str | None, ...]] = {}
    for fl in problem.fluents:
        params = tuple(type_name(p.type) for p in fl.signature)
        if fl.type.is_bool_type():
            predicates[fl.name] = params
        elif fl.name != "total-cost":
            functions[fl.name] = params
    constants = {str(o.name): type_name(o.type) for o in problem.all_objects}
    return Signature(domain, task.type_parents, predicates, functions,
                     {op.name: op for op in task.operators}, constants)


def _warn_ignored(heuristic: object, output_stream: object) -> None:
    for what, value in (("heuristic", heuristic), ("output_stream", output_stream)):
        if value is not None:
            warnings.warn(f"the vgp engine ignores {what}", stacklevel=3)


def _flag(name: str, value: object) -> bool:
    if isinstance(value, bool):
        return value
    words: Mapping[str, bool] = {"true": True, "false": False, "1": True, "0": False}
    if isinstance(value, str) and value.strip().lower() in words:
        return words[value.strip().lower()]
    raise InputError(f"vgp engine: {name} must be true or false, not {value!r}")


def _integer(name: str, value: object, least: int) -> int:
    n = None
    if isinstance(value, int) and not isinstance(value, bool):
        n = value
    elif isinstance(value, str) and value.strip().lstrip("-").isdigit():
        n = int(value)
    if n is None or n < least:
        raise InputError(f"vgp engine: {name} must be an integer of at least {least}, "
                         f"not {value!r}")
    return n
