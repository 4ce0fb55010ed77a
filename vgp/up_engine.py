"""vgp's engine in unified-planning: ``OneshotPlanner(name="vgp")`` and
``AnytimePlanner(name="vgp")`` work after ``import vgp`` (see :mod:`vgp.up_registration`).
It plans through the planning path, :func:`vgp.planning.plan`, as every door of vgp does.

Parameters (``params={...}``; strings are read too, as unified-planning passes them):
``domain`` (the PDDL domain file the problem was read from: its own rule file, beside it,
steers, as in ``vgp solve``), ``rules`` (a control-rule file for that domain), ``strategy``
(``dfs``, ``gbfs``, ``lifted``; by default vgp chooses), ``anytime`` (keep improving the plan
until the timeout or the budget), ``anytime_budget`` (the improvement's rewrites or
expansions: the same plan on any machine), ``seed`` (of the improvement's perturbations).
Any other parameter is refused when the engine is made.

Statuses, vgp's on the left:

================  ===========================  ========================================
solved            ``SOLVED_SATISFICING``       vgp proves no optimality
unsolvable        ``UNSOLVABLE_PROVEN``        the whole search space was searched
gave-up           ``UNSOLVABLE_INCOMPLETELY``  an incomplete search ended without a plan
timeout           ``TIMEOUT``                  the clock or a node budget
error             ``INTERNAL_ERROR``           an invalid plan, or planning failed
(not read)        ``UNSUPPORTED_PROBLEM``      a kind or construct vgp does not plan with
================  ===========================  ========================================

No plan is returned that unified-planning's validator has not passed (the planning path's
validation, or the engine's own where the path replayed a lifted plan instead); the cost
reported is the validator's. ``AnytimePlanner`` yields the first plan, then each strictly
cheaper one (:meth:`VgpEngine._get_solutions`).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable, Iterator, Mapping
from dataclasses import replace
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

from vgp.errors import InputError, PlanningError
from vgp.gps.from_up import UnsupportedProblem
from vgp.planning import Outcome, PlanOptions, Problem, Status, plan, validate

PARAMETERS = ("anytime", "anytime_budget", "domain", "rules", "seed", "strategy")
# The anytime mode's improvement rounds: rewrites of the first, doubled from round to round.
FIRST_ROUND_BUDGET = 100

_STATUS = {
    Status.SOLVED: PlanGenerationResultStatus.SOLVED_SATISFICING,
    Status.UNSOLVABLE: PlanGenerationResultStatus.UNSOLVABLE_PROVEN,
    Status.GAVE_UP: PlanGenerationResultStatus.UNSOLVABLE_INCOMPLETELY,
    Status.TIMEOUT: PlanGenerationResultStatus.TIMEOUT,
    Status.ERROR: PlanGenerationResultStatus.INTERNAL_ERROR,
}


def up_status(status: Status) -> PlanGenerationResultStatus:
    """Unified-planning's status for one of vgp's."""
    return _STATUS[status]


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
        self._domain = _file("domain", params.get("domain"))
        rules = _file("rules", params.get("rules"))
        if rules is not None and self._domain is None:
            raise InputError("vgp engine: rules need domain, the PDDL domain file they are "
                             "written for", rules)
        budget = params.get("anytime_budget")
        # Checked as the planning path checks them, now rather than at the first problem.
        self._options = PlanOptions(
            strategy=params.get("strategy"), rules="default" if rules is None else rules,
            time_limit=None, anytime=_flag("anytime", params.get("anytime", False)),
            anytime_budget=None if budget is None else _integer("anytime_budget", budget, 1),
            seed=_integer("seed", params.get("seed", 0), 0))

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
        options = replace(self._options, time_limit=timeout)
        return self._result(problem, *self._run(problem, options))

    def _get_solutions(
        self, problem: Any, timeout: float | None = None, output_stream: IO[str] | None = None,
    ) -> Iterator[PlanGenerationResult]:
        """The first plan, then each strictly cheaper one: improvement rounds of doubling
        budgets (up to ``anytime_budget``), each from the start, so that a round's plan does
        not depend on the load; they end at the timeout, at the budget, or when a round ends
        before its budget (the improvement has nothing left to try)."""
        _warn_ignored(None, output_stream)
        deadline = None if timeout is None else time.monotonic() + timeout
        first = replace(self._options, time_limit=timeout, anytime=False, anytime_budget=None)
        out, failure = self._run(problem, first)
        yield self._result(problem, out, failure)
        if out is None or not out.solved or out.cost is None:
            return
        best = out.cost
        cap = self._options.anytime_budget
        budget = FIRST_ROUND_BUDGET if cap is None else min(FIRST_ROUND_BUDGET, cap)
        while deadline is None or deadline > time.monotonic():
            left = None if deadline is None else deadline - time.monotonic()
            out, failure = self._run(problem, replace(first, time_limit=left,
                                                      anytime_budget=budget))
            if out is not None and out.solved and out.cost is not None and out.cost < best:
                best = out.cost
                yield self._result(problem, out, failure)
            if out is None or budget == cap or not _spent(out, budget):
                return
            budget = 2 * budget if cap is None else min(2 * budget, cap)

    def _run(self, up_problem: Any, options: PlanOptions
             ) -> tuple[Outcome | None, tuple[PlanGenerationResultStatus, str] | None]:
        """The planning path's outcome, or the status and message that stand for it."""
        if not self.supports(up_problem.kind):
            return None, (PlanGenerationResultStatus.UNSUPPORTED_PROBLEM,
                          "vgp does not support this kind of problem")
        try:
            problem = Problem.from_up(up_problem)
        except UnsupportedProblem as e:
            return None, (PlanGenerationResultStatus.UNSUPPORTED_PROBLEM, str(e))
        problem.domain_path = self._domain
        try:
            out = plan(problem, options)
        except InputError:
            raise  # the user's files (a rule file that does not fit its domain): said as such
        except PlanningError as e:  # e.g. too large to ground, a cost left undefined
            return None, (PlanGenerationResultStatus.INTERNAL_ERROR, str(e))
        if out.solved and out.extra.get("validated_by") != "unified-planning":
            verdict = validate(up_problem, out.plan)  # the path replayed a lifted plan
            out.valid, out.cost = verdict.valid, verdict.cost
            if not verdict.valid:
                out.status, out.message = Status.ERROR, verdict.describe()
        return out, None

    def _result(self, problem: Any, out: Outcome | None,
                failure: tuple[PlanGenerationResultStatus, str] | None
                ) -> PlanGenerationResult:
        if out is None:
            assert failure is not None
            status, message = failure
            return PlanGenerationResult(status, None, self.name,
                                        log_messages=[LogMessage(LogLevel.INFO, message)])
        metrics = {"time_s": f"{out.time_s:.4f}", "nodes": str(out.nodes)}
        for key in ("strategy", "rules"):
            if key in out.extra:
                metrics[key] = str(out.extra[key])
        if "rule_firings" in out.extra:
            metrics["rule_firings"] = str(sum(out.extra["rule_firings"].values()))
        logs = [LogMessage(LogLevel.INFO, out.message)] if out.message else []
        up_plan = None
        if out.solved:
            if not out.valid:  # never a plan the validator has not passed
                return PlanGenerationResult(
                    PlanGenerationResultStatus.INTERNAL_ERROR, None, self.name, metrics,
                    [LogMessage(LogLevel.ERROR, out.message or "the plan was not validated")])
            up_plan = _up_plan(problem, out)
            metrics["cost"] = str(out.cost)
        return PlanGenerationResult(up_status(out.status), up_plan, self.name, metrics, logs)


def _spent(out: Outcome, budget: int) -> bool:
    """Whether an improvement round used its whole budget; one that did not has nothing left
    to try, and a larger budget gives the same plan."""
    search = out.extra.get("search")
    if search:  # the lifted branch and bound: expansions, and whether it searched them all
        return not search.get("exhausted") and search.get("nodes", 0) >= budget
    rewrites: int = out.extra.get("decisions", {}).get("anytime-rewrites", 0)
    return rewrites >= budget


def _up_plan(problem: Any, out: Outcome) -> SequentialPlan:
    actions = {a.name: a for a in problem.actions}
    objects = {str(o.name): o for o in problem.all_objects}
    return SequentialPlan([ActionInstance(actions[a.name], tuple(objects[x] for x in a.args))
                           for a in out.plan])


def _warn_ignored(heuristic: object, output_stream: object) -> None:
    for what, value in (("heuristic", heuristic), ("output_stream", output_stream)):
        if value is not None:
            warnings.warn(f"the vgp engine ignores {what}", stacklevel=3)


def _file(name: str, value: object) -> Path | None:
    if value is None:
        return None
    path = Path(str(value))
    if not path.is_file():
        raise InputError(f"vgp engine: {name}: no such file", path)
    return path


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
