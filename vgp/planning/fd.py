"""Fast Downward through unified-planning: the peer planners ``fd`` (lama-first) and
``fd-opt`` (A* with LM-cut)."""

from __future__ import annotations

import contextlib
import os
import re
import tempfile
import time
from collections.abc import Iterator

from vgp.model.plan import Action
from vgp.pddl import quiet_up
from vgp.planning.inputs import Problem
from vgp.planning.outcome import Outcome, Status

ENGINE_NAMES = {"fd": "fast-downward", "fd-opt": "fast-downward-opt"}
_STATUS = {"UNSOLVABLE_PROVEN": Status.UNSOLVABLE, "UNSOLVABLE_INCOMPLETELY": Status.GAVE_UP,
           "TIMEOUT": Status.TIMEOUT}


@contextlib.contextmanager
def _private_cwd() -> Iterator[None]:
    """Fast Downward writes ``output.sas`` into the working directory: two runs from one
    folder read each other's files (false "unsolvable" seen), so each runs in its own."""
    old = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="vgp-fd-") as tmp:
        os.chdir(tmp)
        try:
            yield
        finally:
            os.chdir(old)


def plan_fd(problem: Problem, time_limit: float | None, planner: str) -> Outcome:
    """Fast Downward's plan (unvalidated; ``cost`` is left to the validator)."""
    shortcuts = quiet_up()
    up = problem.up_problem()
    start = time.monotonic()
    with _private_cwd(), shortcuts.OneshotPlanner(name=ENGINE_NAMES[planner]) as engine:
        res = engine.solve(up, timeout=time_limit)
    elapsed = time.monotonic() - start
    name = res.status.name
    logs = " ".join(m.message for m in res.log_messages or [])
    found = re.findall(r"Expanded (\d+) state", logs)
    nodes = int(found[-1]) if found else None
    if name.startswith("SOLVED") and res.plan is not None:
        plan = [
            Action(ai.action.name, tuple(str(p) for p in ai.actual_parameters))
            for ai in res.plan.actions
        ]
        return Outcome(Status.SOLVED, planner, plan, None, False, elapsed, nodes)
    return Outcome(_STATUS.get(name, Status.ERROR), planner, [], None, False, elapsed, nodes,
                   message=name.lower())
