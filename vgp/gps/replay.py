"""The task-level check of a plan found without grounding: every step's preconditions and
the goal, on a plain set of facts (unified-planning's validator takes minutes to read a
200x200 board)."""

from __future__ import annotations

from vgp.gps.task import Atom, Task, substitute
from vgp.model.plan import Action


def replay(task: Task, plan: list[Action]) -> tuple[bool, int | None, str]:
    """Apply ``plan`` to the task's initial state, checking every precondition (positive,
    negative, equality), then the goal. (valid, cost, reason if not)."""
    ops = {op.name: op for op in task.operators}
    state = set(task.init)
    cost = 0
    for n, a in enumerate(plan, start=1):
        op = ops.get(a.name)
        if op is None or len(a.args) != len(op.params):
            return False, None, f"step {n}: unknown action {a}"
        b = dict(zip(op.variables, a.args, strict=True))
        for (v, t), x in zip(op.params, a.args, strict=True):
            if t is not None and not task.is_a(task.objects.get(x), t):
                return False, None, f"step {n}: {a}: {x} is not a {t} ({v})"
        if any(b.get(x, x) != b.get(y, y) for x, y in op.eq) or any(
                b.get(x, x) == b.get(y, y) for x, y in op.neq):
            return False, None, f"step {n}: {a}: equality precondition fails"
        for p in op.pre:
            if (fact := substitute(p, b)) not in state:
                return False, None, f"step {n}: {a}: precondition {_atom(fact)} is false"
        for p in op.neg:
            if (fact := substitute(p, b)) in state:
                return False, None, f"step {n}: {a}: {_atom(fact)} must be false"
        cost += task.action_cost(op, b) if task.has_costs else 1
        for p in op.delete:
            state.discard(substitute(p, b))
        for p in op.add:
            state.add(substitute(p, b))
    for g in task.goal:
        if g not in state:
            return False, None, f"goal {_atom(g)} is false at the end"
    for g in task.goal_neg:
        if g in state:
            return False, None, f"goal (not {_atom(g)}) is true at the end"
    return True, cost, ""


def _atom(fact: Atom) -> str:
    """A fact as PDDL writes it, for messages: ``(on a b)``."""
    return f"({' '.join(fact)})"
