"""Caserta block relocation instances as port scenarios, solved by Fast Downward to the optimum."""

from __future__ import annotations

from pathlib import Path

import pytest
import unified_planning.shortcuts as up
from unified_planning.engines import ValidationResultStatus
from unified_planning.io import PDDLReader

from vgp.errors import InputError
from vgp.model.brp import parse_caserta, port_scenario_to_yaml, read_caserta
from vgp.model.port import Cell, CostModel, load_port
from vgp.model.yamlio import load_yaml

pytestmark = pytest.mark.filterwarnings("ignore:We cannot establish")
up.get_environment().credits_stream = None
ROOT = Path(__file__).resolve().parent.parent
CASERTA = ROOT / "benchmarks" / "caserta"
FIRST = CASERTA / "3x3" / "data3-3-1.dat"
FD_TIMEOUT = 600  # [s] per Fast Downward call: a safety net (up to 5 s at load 6 on 2 cores)


@pytest.fixture(autouse=True)
def _own_working_directory(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Fast Downward writes ``output.sas`` into the working directory: a test session running
    beside another one in the same tree would read the other's task."""
    monkeypatch.chdir(tmp_path)


def optima() -> dict[str, int]:
    rows = (CASERTA / "optima.tsv").read_text(encoding="utf-8").splitlines()[1:]
    return {name: int(value) for name, value in (row.split("\t") for row in rows)}


def test_instance_reads_as_a_restricted_one_bay_port() -> None:
    scn = read_caserta(FIRST)  # 3 9 / 3 3 7 1 / 3 2 6 5 / 3 8 9 4
    assert (scn.name, scn.depth, scn.width, scn.max_height) == ("data3-3-1", 1, 3, 5)
    assert scn.cost is CostModel.RELOCATIONS and scn.restricted
    assert scn.retrievals == tuple(f"c{k}" for k in range(1, 10))
    pos = scn.initial.positions
    assert (pos["c3"], pos["c7"], pos["c1"]) == (Cell(1, 1, 1), Cell(1, 2, 1), Cell(1, 3, 1))
    assert pos["c4"] == Cell(1, 3, 3) and not scn.initial.ship
    assert read_caserta(FIRST, max_height=3).max_height == 3


def test_every_stored_instance_reads() -> None:
    classes = sorted(p.name for p in CASERTA.iterdir() if p.is_dir())
    assert classes == ["10x10", "3x3", "3x5", "4x4", "4x6", "5x4", "5x6", "5x8", "6x6"]
    for name in classes:
        tiers, stacks = map(int, name.split("x"))
        files = sorted((CASERTA / name).glob("*.dat"))
        assert len(files) == 40
        scn = read_caserta(files[-1])  # T from the file is the class's T
        assert (scn.width, scn.max_height, len(scn.containers)) == (
            stacks,
            tiers + 2,
            tiers * stacks,
        )
    assert len(optima()) == 200


def test_yaml_form_round_trips_and_matches_the_example(tmp_path: Path) -> None:
    scn = read_caserta(FIRST)
    path = tmp_path / "brp.yaml"
    path.write_text(port_scenario_to_yaml(scn), encoding="utf-8")
    assert load_port(load_yaml(path)) == scn
    assert load_port(load_yaml(ROOT / "problems" / "port" / "brp_3x3.yaml")) == scn


@pytest.mark.parametrize(
    ("text", "where", "message"),
    [
        ("", "1:1", "empty file"),
        ("3 9 1\n", "1:1", "the first line must be 'S N'"),
        ("2 4\n2 1 2\n2 3 x\n", "3:5", "expected a whole number, not 'x'"),
        ("2 4\n2 1 2\n3 3 4\n", "3:1", "stack height 3, but 2 containers follow"),
        ("2 4\n2 1 2\n2 3 5\n", "3:5", "priority 5 outside 1..4"),
        ("2 4\n2 1 2\n2 2 4\n", "3:3", "priority 2 appears twice (first on line 2)"),
        ("3 4\n2 1 2\n2 3 4\n", "3:1", "3 stacks announced, 2 stack lines found"),
        ("2 4\n2 1 2\n2 3 4\n1 5\n", "4:1", "2 stacks announced, 3 stack lines found"),
        ("2 5\n2 1 2\n2 3 4\n", "1:3", "5 containers announced, 4 found"),
    ],
)
def test_bad_files_name_file_line_and_column(
    tmp_path: Path, text: str, where: str, message: str
) -> None:
    path = tmp_path / "bad.dat"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as info:
        read_caserta(path)
    assert str(info.value).startswith(f"{path}:{where}: {message}")


def test_missing_file_and_low_max_height(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"nope\.dat: no such file"):
        read_caserta(tmp_path / "nope.dat")
    with pytest.raises(
        InputError, match=r"data3-3-1\.dat: max_height 2 is below the tallest stack"
    ):
        read_caserta(FIRST, max_height=2)
    assert parse_caserta("2 3\n1 2\n2 3 1\n") == [[2], [3, 1]]


@pytest.mark.parametrize("instance", ["data3-3-1.dat", "data3-3-9.dat"])
def test_fast_downward_finds_the_optimum(tmp_path: Path, instance: str) -> None:
    scn = read_caserta(CASERTA / "3x3" / instance)
    problem_file = tmp_path / "brp.pddl"
    problem_file.write_text(scn.problem_pddl(), encoding="utf-8")
    reader = PDDLReader()
    problem = reader.parse_problem(str(ROOT / "domains" / "port.pddl"), str(problem_file))
    with up.OneshotPlanner(name="fast-downward-opt") as planner:
        result = planner.solve(problem, timeout=FD_TIMEOUT)
    assert result.status.name == "SOLVED_OPTIMALLY"
    steps = [(a.action.name, [str(p) for p in a.actual_parameters]) for a in result.plan.actions]
    states, cost = scn.replay(steps)  # the oracle checks every restricted relocation
    assert scn.goal_reached(states[-1])
    assert cost == optima()[instance] == sum(n.startswith("relocate") for n, _ in steps)
    with up.PlanValidator(name="sequential_plan_validator") as validator:
        checked = validator.validate(problem, result.plan)
    assert checked.status is ValidationResultStatus.VALID
    assert list(checked.metric_evaluations.values()) == [cost]
