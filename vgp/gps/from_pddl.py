"""The engine's :class:`~vgp.gps.task.Task` from vgp's own PDDL reader (:mod:`vgp.pddl.reader`):
the same task unified-planning's reader and :mod:`vgp.gps.from_up` give (checked on every
shipped and benchmark file), without importing unified-planning."""

from __future__ import annotations

import functools
from collections.abc import Mapping
from pathlib import Path

from vgp.gps.from_up import UnsupportedProblem, integral_cost
from vgp.gps.task import Operator, Pattern, Task
from vgp.pddl import read_pddl
from vgp.pddl.reader import Domain, ProblemFile, either_facts, read_domain, read_problem


def _operators(domain: Domain, has_costs: bool) -> tuple[Operator, ...]:
    ops = []
    for a in domain.actions:
        cost: int | Pattern
        if a.cost is None:
            cost = 0 if has_costs else 1
        elif isinstance(a.cost, float):
            cost = integral_cost(a.cost, f"action {a.name}")
        else:
            cost = a.cost
        ops.append(Operator(a.name, a.params, a.pre, a.neg, a.eq, a.neq, a.add, a.delete, cost))
    return tuple(ops)


def _type_parents(domain: Domain, objects: Mapping[str, str | None]
                  ) -> dict[str, str | None]:
    if "object" in domain.type_parents or "object" not in objects.values():
        return dict(domain.type_parents)
    # An untyped object of a typed domain: 'object' becomes the root the others hang from.
    return {"object": None, **{t: p or "object" for t, p in domain.type_parents.items()}}


def task_from_pddl(domain: Domain, problem: ProblemFile | None = None) -> Task:
    """The task of a domain and problem; a domain alone gives an object-less task."""
    has_costs = domain.increases_cost or (problem is not None and problem.minimize_cost)
    if problem is None:
        objects: dict[str, str | None] = dict(domain.constants)
        return Task(domain.name, "domain", _operators(domain, has_costs), objects,
                    _type_parents(domain, objects), frozenset(), (), (), {}, has_costs)
    cost_functions = {a.cost[0] for a in domain.actions if isinstance(a.cost, tuple)}
    for (fname, args), value in problem.functions.items():
        if fname in cost_functions:
            integral_cost(value, f"{fname}{args}")
    init = frozenset((*problem.init, *either_facts(domain, problem.objects)))
    typed: dict[str, str | None] = dict(problem.objects)
    return Task(problem.name or "problem", "domain", _operators(domain, has_costs), typed,
                _type_parents(domain, typed), init,
                tuple(problem.goal), tuple(problem.goal_neg), dict(problem.functions),
                has_costs)


@functools.cache
def _domain_cached(path: str, text: str) -> Domain:
    return read_domain(text, Path(path))


def read_domain_file(path: str | Path) -> Domain:
    """A domain file read and checked (once per process and content)."""
    p = Path(path)
    text, _ = read_pddl(p, "domain")
    return _domain_cached(str(p), text)


def domain_task(path: str | Path) -> Task:
    """The domain's operators and types as an object-less task."""
    return task_from_pddl(read_domain_file(path))


def load_pddl(domain: str | Path, problem: str | Path) -> Task:
    """The task of a domain and a problem file (each error located in its file)."""
    from vgp.pddl import check_domain_name

    d, p = Path(domain), Path(problem)
    domain_text, domain_name = read_pddl(d, "domain")
    problem_text, _ = read_pddl(p, "problem")
    _domain_cached(str(d), domain_text)  # the domain's errors first, against it
    check_domain_name(d, domain_name, problem_text, p)
    dom, prob = read_problem(domain_text, d, problem_text, p)
    return task_from_pddl(dom, prob)


__all__ = ["UnsupportedProblem", "domain_task", "load_pddl", "read_domain_file",
           "task_from_pddl"]
