"""Translate a unified-planning problem into the engine's :class:`~vgp.gps.task.Task`.

Only what the engine supports is accepted; anything else raises :class:`UnsupportedProblem`
naming the construct, so ``supported_kind`` and this module stay honest together.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from vgp.errors import PlanningError
from vgp.gps.task import Atom, Operator, Pattern, Task


class UnsupportedProblem(PlanningError):
    """The problem uses a construct the engine does not plan with."""


def _term(node: Any) -> str:
    if node.is_parameter_exp():
        return "?" + str(node.parameter().name)
    if node.is_object_exp():
        return str(node.object().name)
    raise UnsupportedProblem(f"unsupported term {node}")


def _pattern(node: Any) -> Pattern:
    if not node.is_fluent_exp():
        raise UnsupportedProblem(f"unsupported expression {node}")
    return (node.fluent().name, *(_term(a) for a in node.args))


def _atom(node: Any) -> Atom:
    pat = _pattern(node)
    if any(t.startswith("?") for t in pat[1:]):
        raise UnsupportedProblem(f"unexpected variable in {node}")
    return pat


def _conjuncts(node: Any) -> list[Any]:
    if node.is_and():
        return [c for a in node.args for c in _conjuncts(a)]
    if node.is_true():
        return []
    return [node]


def _operator(action: Any, cost_expr: Any, default_cost: int) -> Operator:
    pre: list[Pattern] = []
    neg: list[Pattern] = []
    eq: list[tuple[str, str]] = []
    neq: list[tuple[str, str]] = []
    for cond in action.preconditions:
        for c in _conjuncts(cond):
            positive = not c.is_not()
            inner = c.arg(0) if c.is_not() else c
            if inner.is_equals():
                pair = (_term(inner.arg(0)), _term(inner.arg(1)))
                (eq if positive else neq).append(pair)
            elif inner.is_fluent_exp() and inner.fluent().type.is_bool_type():
                (pre if positive else neg).append(_pattern(inner))
            else:
                raise UnsupportedProblem(f"action {action.name}: unsupported precondition {c}")
    add: list[Pattern] = []
    delete: list[Pattern] = []
    for eff in action.effects:
        if eff.is_increase() and eff.fluent.fluent().name == "total-cost" and cost_expr is None:
            cost_expr = eff.value
            continue
        if eff.is_conditional() or not eff.is_assignment():
            raise UnsupportedProblem(f"action {action.name}: unsupported effect {eff}")
        if eff.value.is_true():
            add.append(_pattern(eff.fluent))
        elif eff.value.is_false():
            delete.append(_pattern(eff.fluent))
        else:
            raise UnsupportedProblem(f"action {action.name}: unsupported effect {eff}")
    cost: int | Pattern
    if cost_expr is None:
        cost = default_cost
    elif cost_expr.is_int_constant() or cost_expr.is_real_constant():
        cost = integral_cost(float(cost_expr.constant_value()), f"action {action.name}")
    elif cost_expr.is_fluent_exp():
        cost = _pattern(cost_expr)
    else:
        raise UnsupportedProblem(f"action {action.name}: unsupported cost expression {cost_expr}")
    params = tuple(
        ("?" + p.name, p.type.name if p.type.is_user_type() else None) for p in action.parameters
    )
    return Operator(
        action.name, params, tuple(pre), tuple(neg), tuple(eq), tuple(neq),
        tuple(add), tuple(delete), cost,
    )


def integral_cost(value: float, what: str) -> int:
    """The engine adds costs as integers: a fractional one is refused, not rounded (a PDDL
    ``number`` is real-typed, so integral values of a real type are taken)."""
    if not value.is_integer():
        raise UnsupportedProblem(f"{what}: action cost {value} is not an integer")
    return int(value)


def _initial_values(problem: Any) -> Iterator[tuple[Any, Any]]:
    """Every initial value, the fluents' defaults included (a fluent true by default is true
    wherever the problem does not say otherwise). Not ``problem.initial_values``: that grounds
    every fluent, and PDDL's predicates all default to false, which is what absence means here
    anyway (and it writes the defaults into the problem's explicit values)."""
    from unified_planning.model.fluent import get_all_fluent_exp

    explicit = problem.explicit_initial_values
    yield from explicit.items()
    for fluent, default in problem.fluents_defaults.items():
        if default.is_false():
            continue
        for f_exp in get_all_fluent_exp(problem, fluent):
            if f_exp not in explicit:
                yield f_exp, default


def task_from_up(problem: Any) -> Task:
    """Convert a parsed unified-planning ``Problem``."""
    from unified_planning.model.metrics import MinimizeActionCosts, MinimizeSequentialPlanLength

    costs: dict[str, Any] = {}
    has_costs = False
    for metric in problem.quality_metrics:
        if isinstance(metric, MinimizeActionCosts):
            has_costs = True
            costs = {a.name: metric.get_action_cost(a) for a in problem.actions}
        elif not isinstance(metric, MinimizeSequentialPlanLength):
            raise UnsupportedProblem(f"unsupported quality metric {metric}")
    # A domain read without its problem keeps (increase (total-cost) x) as an effect.
    has_costs = has_costs or any(
        e.is_increase() and e.fluent.fluent().name == "total-cost"
        for a in problem.actions for e in a.effects
    )
    operators = []
    for action in problem.actions:
        if type(action).__name__ != "InstantaneousAction":
            raise UnsupportedProblem(
                f"action {action.name}: only instantaneous actions are supported")
        metric_cost = costs.get(action.name)
        operators.append(_operator(action, metric_cost, 0 if has_costs else 1))
    type_parents: dict[str, str | None] = {}
    for t in problem.user_types:
        type_parents[t.name] = t.father.name if t.father is not None else None
    objects = {
        str(o.name): (o.type.name if o.type.is_user_type() else None) for o in problem.all_objects
    }
    init: set[Atom] = set()
    functions: dict[tuple[str, tuple[str, ...]], float] = {}
    for fl, value in _initial_values(problem):
        if fl.fluent().type.is_bool_type():
            if value.is_true():
                init.add(_atom(fl))
        elif value.is_int_constant() or value.is_real_constant():
            a = _atom(fl)
            functions[(a[0], a[1:])] = float(value.constant_value())
        else:
            raise UnsupportedProblem(f"unsupported initial value {fl} = {value}")
    cost_functions = {op.cost[0] for op in operators if not isinstance(op.cost, int)}
    for (fname, args), value in functions.items():
        if fname in cost_functions:
            integral_cost(value, f"{fname}{args}")
    goal: list[Atom] = []
    goal_neg: list[Atom] = []
    for g in problem.goals:
        for c in _conjuncts(g):
            if c.is_not() and c.arg(0).is_fluent_exp():
                goal_neg.append(_atom(c.arg(0)))
            elif c.is_fluent_exp():
                goal.append(_atom(c))
            else:
                raise UnsupportedProblem(f"unsupported goal {c}")
    return Task(
        problem.name or "problem", "domain", tuple(operators), objects, type_parents,
        frozenset(init), tuple(goal), tuple(goal_neg), functions, has_costs,
    )
