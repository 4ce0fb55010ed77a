"""Mixed-pieces scenarios: reading, PDDL, costs, and illegal states rejected by the validator."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import ROOT, write
from vgp.model.mixed_pieces import generate, grid_text, load_mixed_pieces, scenario_yaml
from vgp.model.plan import parse_plan_lines
from vgp.model.yamlio import load_yaml
from vgp.pddl import parse_problem
from vgp.planning import PlanOptions, load, plan
from vgp.planning.validate import validate

DOMAIN = ROOT / "domains" / "mixed_pieces.pddl"


def demo() -> Path:
    return ROOT / "problems" / "mixed_pieces" / "demo.yaml"


def test_reads_the_issue_form() -> None:
    sc = load_mixed_pieces(load_yaml(ROOT / "problems/mixed_pieces/tiny.yaml"))
    assert (sc.rows, sc.cols, sc.arm, sc.cell_size) == (2, 4, (0, 0), 0.05)
    assert grid_text(sc.initial) == "A . X .\n. V . .\n"
    assert sc.move_cost((0, 0), (1, 1)) == round(1000 * 0.05 * 2 ** 0.5) == 71


def test_generated_scenario_round_trips(tmp_path: Path) -> None:
    sc = generate(5, 6, 9, 4, seed=3)
    back = load_mixed_pieces(load_yaml(write(tmp_path / "s.yaml", scenario_yaml(sc))))
    assert (back.initial, back.goal, back.arm) == (sc.initial, sc.goal, sc.arm)


def test_pddl_is_read_by_unified_planning(tmp_path: Path) -> None:
    sc = load_mixed_pieces(load_yaml(demo()))
    prob = write(tmp_path / "p.pddl", sc.problem_pddl())
    up = parse_problem(DOMAIN, prob)
    assert len(up.goals[0].args) == 6  # one (on letter cell) per goal block, no disjunction


def _plan(text: str) -> list:  # type: ignore[type-arg]
    return parse_plan_lines(text.splitlines())


@pytest.mark.parametrize(("plan", "step", "why"), [
    ("(move-arm c-0-0 c-0-1)\n(place a c-0-1)", 2, "holding(a)"),  # place with empty hand
    ("(pick a c-0-0)\n(move-arm c-0-0 c-0-2)\n(place a c-0-2)", 3, "empty(c-0-2)"),  # 2 in a cell
    ("(pick a c-0-0)\n(move-arm c-0-0 c-1-0)\n(pick v c-1-1)", 3, "arm-at(c-1-1)"),
    ("(pick a c-0-0)\n(move-arm c-0-0 c-1-1)\n(pick v c-1-1)", 3, "hand-empty"),  # two blocks held
])
def test_validator_rejects_illegal_states(tmp_path: Path, plan: str, step: int, why: str) -> None:
    sc = load_mixed_pieces(load_yaml(demo()))
    up = parse_problem(DOMAIN, write(tmp_path / "p.pddl", sc.problem_pddl()))
    verdict = validate(up, _plan(plan))
    assert not verdict.valid and verdict.failing_step == step and why in verdict.reason


@pytest.mark.parametrize("path", sorted((ROOT / "problems").glob("*/*.yaml")),
                         ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_shipped_scenario_solves_and_validates(path: Path) -> None:
    out = plan(load([str(path)]), PlanOptions(time_limit=600))  # a safety net: 6 s loaded
    assert out.status == "solved" and out.valid, (path, out.message)


def test_fast_downward_solves_the_domain_through_unified_planning() -> None:
    problem = load([str(ROOT / "problems/mixed_pieces/tiny.yaml")])
    lama = plan(problem, PlanOptions(planner="fd", time_limit=60))
    opt = plan(problem, PlanOptions(planner="fd-opt", time_limit=120))
    gps = plan(problem, PlanOptions(time_limit=60))
    assert lama.valid and opt.valid and gps.valid
    assert opt.cost is not None and gps.cost is not None and lama.cost is not None
    assert opt.cost <= gps.cost and opt.cost <= lama.cost
