"""Every door plans through :func:`vgp.planning.plan`: the command line, ``vgp execute``, the
replanner, the unified-planning engine and the Python API give the same plan and cost for the
same input (the same rules, strategy and options)."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import pytest

from vgp.cli import main
from vgp.cli.execute import _solve as execute_plan
from vgp.planning import PlanOptions, load, load_scenario, plan
from vgp.replan.domain import adapter_for

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted([*(ROOT / "problems").glob("*/*.yaml"),
                    *(ROOT / "tests" / "data" / "port").glob("*.yaml")])


@pytest.fixture(params=SCENARIOS, ids=lambda p: f"{p.parent.name}/{p.name}")
def scenario(request: pytest.FixtureRequest) -> Path:
    path: Path = request.param
    return path


def test_every_door_gives_the_same_plan(scenario: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    api = plan(load([str(scenario)]), PlanOptions())
    assert api.solved and api.valid, api.message
    want = ([str(a) for a in api.plan], api.cost)

    assert main(["solve", str(scenario), "--json"]) == 0
    cli = json.loads(capsys.readouterr().out)
    assert (cli["plan"], cli["cost"]) == want
    assert cli["rules"] == api.extra["rules"]

    sc = load_scenario(scenario)
    executed = execute_plan(sc, 60.0)  # what `vgp execute` runs without --plan
    assert ([str(a) for a in executed.plan], executed.cost) == want

    adapter = adapter_for(sc)  # the replanner's planner, with its grounding cache
    replanned = adapter.plan(adapter.initial(), None, 60.0)
    assert replanned.solved and [str(a) for a in replanned.plan] == want[0]
    assert replanned.cost == want[1]


def test_the_unified_planning_engine_gives_the_same_plan(scenario: Path) -> None:
    import vgp  # noqa: F401  (registers the engine)

    warnings.filterwarnings("ignore", module="unified_planning")
    from unified_planning.shortcuts import OneshotPlanner, get_environment

    get_environment().credits_stream = None
    problem = load([str(scenario)])
    api = plan(problem, PlanOptions())
    rules = api.extra["rules"]
    with OneshotPlanner(name="vgp", params={"rules": rules,
                                            "domain": str(problem.domain_path)}) as engine:
        res = engine.solve(problem.up_problem())
    assert res.status.name == "SOLVED_SATISFICING" and res.plan is not None
    got = [f"({a.action.name} {' '.join(str(p) for p in a.actual_parameters)})"
           for a in res.plan.actions]
    assert got == [str(a) for a in api.plan]
