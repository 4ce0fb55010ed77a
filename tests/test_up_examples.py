"""unified-planning's own problems through the vgp engine: its examples
(``unified_planning.test.examples``) and its test cases (``up_test_cases``, which its wheel
ships; there is no such package on PyPI). A problem of a kind vgp supports is solved with a
plan unified-planning's validator passes, or proven unsolvable where it is; any other is
refused (``supports()`` False, UNSUPPORTED_PROBLEM); never a wrong plan, never a traceback."""

from __future__ import annotations

import contextlib
import importlib
import os
import pkgutil
import sys
from itertools import pairwise
from pathlib import Path
from typing import Any

import pytest
from unified_planning.engines import PlanGenerationResultStatus as ST

from vgp.pddl import quiet_up
from vgp.up_engine import VgpEngine

S = quiet_up()
TIME_LIMIT_S = 10.0  # per problem, a safety net: the supported ones take well under a second


def up_test_cases() -> tuple[dict[str, Any], dict[str, str]]:
    """The test cases of ``up_test_cases``, and the modules that give none, with why. Its
    modules import their helpers as the top-level module ``utils``, as when run from their
    own folder: so the folder is on the path while they are imported, and no longer after."""
    import up_test_cases as package

    folder = str(Path(package.__file__).parent)
    before = set(sys.modules)
    sys.path.insert(0, folder)
    cases: dict[str, Any] = {}
    missing: dict[str, str] = {}
    try:
        for root in ("builtin", "performance"):
            for info in pkgutil.walk_packages(importlib.import_module(root).__path__,
                                              root + "."):
                module = importlib.import_module(info.name)
                pddl_dir = getattr(module, "PDDL_FILES_DIR", None)
                if pddl_dir is not None and not os.path.isdir(pddl_dir):
                    missing[info.name] = "its PDDL files are not in unified-planning's wheel"
                elif not info.ispkg:  # a package's get_test_cases gathers its modules'
                    try:
                        got = module.get_test_cases()
                    except Exception as e:  # a shipped module out of date with its library
                        missing[info.name] = f"does not build on this unified-planning: {e}"
                        continue
                    cases.update({f"{info.name}:{k}": v for k, v in got.items()})
    finally:
        sys.path.remove(folder)
        for name in set(sys.modules) - before:
            if name.split(".")[0] in ("utils", "builtin", "performance"):
                del sys.modules[name]
    return cases, missing


def all_cases() -> tuple[dict[str, Any], dict[str, str]]:
    from unified_planning.test.examples import get_example_problems

    cases, missing = up_test_cases()
    cases.update({f"examples:{k}": v for k, v in get_example_problems().items()})
    return cases, missing


CASES, MISSING = all_cases()


def metric(problem: Any, plan: Any) -> tuple[str, list[float]]:
    with S.PlanValidator(name="sequential_plan_validator") as validator:
        res = validator.validate(problem, plan)
    return res.status.name, [float(v.constant_value()) if hasattr(v, "constant_value")
                             else float(v) for v in (res.metric_evaluations or {}).values()]


@pytest.mark.parametrize("name", sorted(CASES))
def test_solved_and_valid_proven_unsolvable_or_refused(name: str) -> None:
    case = CASES[name]
    problem = case.problem
    supported = VgpEngine.supports(problem.kind)
    # Asked by name, unified-planning only warns of an unsupported kind; the engine refuses.
    refusal = pytest.warns(UserWarning, match="cannot establish") if not supported \
        else contextlib.nullcontext()
    with refusal, S.OneshotPlanner(name="vgp") as planner:
        res = planner.solve(problem, timeout=TIME_LIMIT_S)
    if not supported:
        assert res.status is ST.UNSUPPORTED_PROBLEM and res.plan is None
        return
    if not case.solvable:
        assert res.status is ST.UNSOLVABLE_PROVEN and res.plan is None
        return
    assert res.status is ST.SOLVED_SATISFICING, res
    verdict, values = metric(problem, res.plan)
    assert verdict == "VALID"
    if case.optimum is not None:
        assert values[0] >= case.optimum


@pytest.mark.parametrize("name", sorted(n for n, c in CASES.items()
                                        if c.solvable and VgpEngine.supports(c.problem.kind)))
def test_anytime_plans_valid_and_strictly_cheaper(name: str) -> None:
    problem = CASES[name].problem
    with S.AnytimePlanner(name="vgp", params={"anytime_budget": 400}) as planner:
        results = list(planner.get_solutions(problem, timeout=TIME_LIMIT_S))
    assert results and all(r.status is ST.SOLVED_SATISFICING for r in results)
    checked = [metric(problem, r.plan) for r in results]
    assert all(verdict == "VALID" for verdict, _ in checked)
    costs = [values[0] if values else len(r.plan.actions)
             for (_, values), r in zip(checked, results, strict=True)]
    assert all(a > b for a, b in pairwise(costs))


def test_cases_unified_planning_does_not_ship_whole() -> None:
    if MISSING:
        pytest.skip(f"{len(MISSING)} modules of up_test_cases give no problems: "
                    + "; ".join(f"{m}: {why}" for m, why in sorted(MISSING.items())))


def test_the_corpus_is_there() -> None:
    # Guards against a loader that silently finds nothing (unified-planning 1.3.0: 109).
    assert len(CASES) >= 100
    assert sum(VgpEngine.supports(c.problem.kind) for c in CASES.values()) >= 15

