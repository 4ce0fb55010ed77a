"""Plan validation by unified-planning's ``SequentialPlanValidator``: no plan is reported valid
without it."""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from vgp.model.plan import Action
from vgp.pddl import quiet_up


@dataclass(frozen=True)
class Verdict:
    valid: bool
    cost: int | None  # the metric value unified-planning computed, when valid
    failing_step: int | None = None  # 1-based index of the first bad action
    reason: str = ""

    def describe(self) -> str:
        if self.valid:
            return f"valid plan, cost {self.cost}"
        where = f"step {self.failing_step}: " if self.failing_step else ""
        return f"invalid plan: {where}{self.reason}"


def to_up_plan(problem: Any, plan: Sequence[Action]) -> tuple[Any, Verdict | None]:
    """The unified-planning plan, or a verdict naming the step that does not exist."""
    from unified_planning.plans import ActionInstance, SequentialPlan

    actions = {a.name.lower(): a for a in problem.actions}
    objects = {str(o.name).lower(): o for o in problem.all_objects}
    instances = []
    for i, step in enumerate(plan, start=1):
        act = actions.get(step.name.lower())
        if act is None:
            return None, Verdict(False, None, i, f"unknown action {step}")
        if len(step.args) != len(act.parameters):
            return None, Verdict(
                False, None, i,
                f"{step} has {len(step.args)} arguments, {act.name} takes {len(act.parameters)}",
            )
        args = []
        for name, param in zip(step.args, act.parameters, strict=True):
            obj = objects.get(name.lower())
            if obj is None:
                return None, Verdict(False, None, i, f"unknown object {name!r} in {step}")
            if not obj.type.is_subtype(param.type):
                return None, Verdict(
                    False, None, i, f"{name!r} is not of type {param.type} in {step}"
                )
            args.append(obj)
        instances.append(ActionInstance(act, tuple(args)))
    return SequentialPlan(instances), None


def validate(problem: Any, plan: Sequence[Action]) -> Verdict:
    """Check ``plan`` against a unified-planning problem."""
    shortcuts = quiet_up()
    up_plan, bad = to_up_plan(problem, plan)
    if bad is not None:
        return bad
    with shortcuts.PlanValidator(name="sequential_plan_validator") as validator:
        res = validator.validate(problem, up_plan)
    if res.status.name == "VALID":
        values = list((res.metric_evaluations or {}).values())
        cost = round(float(values[0].constant_value() if hasattr(values[0], "constant_value")
                           else values[0])) if values else len(plan)
        return Verdict(True, cost)
    message = " ".join(m.message for m in res.log_messages or [])
    step = None
    m = re.search(r"(\d+)-th action instance", message)
    if m:
        step = int(m.group(1))
    if res.reason is not None and res.reason.name == "UNSATISFIED_GOALS":
        message = message or "the goals do not hold after the last step"
    return Verdict(False, None, step, _shorten(message) or "rejected by the validator")


def _shorten(message: str) -> str:
    return re.sub(r"\s+", " ", message).strip()
