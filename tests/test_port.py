"""The port domain: scenario format, checks, PDDL problems, and plans by UP and Fast Downward."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path
from typing import Any

import pytest
import unified_planning.shortcuts as up
from unified_planning.engines import FailedValidationReason, ValidationResultStatus
from unified_planning.exceptions import UPTypeError
from unified_planning.io import PDDLReader

from vgp.errors import InputError, PlanningError
from vgp.model.port import (
    Cell,
    Container,
    CostModel,
    Insert,
    PortScenario,
    PortState,
    Size,
    generate_port,
    load_port,
    port_scenario_to_yaml,
)
from vgp.model.yamlio import load_yaml

# UP reads every PDDL function as a real, a kind Fast Downward does not declare, hence a warning
pytestmark = pytest.mark.filterwarnings("ignore:We cannot establish")
up.get_environment().credits_stream = None
ROOT = Path(__file__).resolve().parent.parent
DOMAIN = ROOT / "domains" / "port.pddl"
SMALL = ROOT / "problems" / "port" / "small.yaml"
FD_TIMEOUT = 600  # [s] per Fast Downward call, so no test hangs (up to 16 s at load 6)


@pytest.fixture(autouse=True)
def _own_working_directory(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Fast Downward writes ``output.sas`` into the working directory: a test session running
    beside another one in the same tree would read the other's task."""
    monkeypatch.chdir(tmp_path)


def up_problem(scn: PortScenario, tmp_path: Path, state: PortState | None = None) -> Any:
    problem_file = tmp_path / f"{scn.name}.pddl"
    problem_file.write_text(scn.problem_pddl(state), encoding="utf-8")
    return PDDLReader().parse_problem(str(DOMAIN), str(problem_file))


def solve(problem: Any, planner: str) -> list[tuple[str, list[str]]]:
    with up.OneshotPlanner(name=planner) as engine:
        result = engine.solve(problem, timeout=FD_TIMEOUT)
    assert result.plan is not None, result.status
    return [(a.action.name, [str(p) for p in a.actual_parameters]) for a in result.plan.actions]


def validate(problem: Any, plan_text: str) -> Any:
    plan = PDDLReader().parse_plan_string(problem, plan_text)
    with up.PlanValidator(name="sequential_plan_validator") as validator:
        return validator.validate(problem, plan)


def plan_text(steps: list[tuple[str, list[str]]]) -> str:
    return "".join(f"({name} {' '.join(args)})\n" for name, args in steps)


@pytest.fixture(scope="module")
def small() -> PortScenario:
    return load_port(load_yaml(SMALL))


@pytest.fixture(scope="module")
def small_problem(small: PortScenario, tmp_path_factory: pytest.TempPathFactory) -> Any:
    return up_problem(small, tmp_path_factory.mktemp("small"))


# ---- the format ---------------------------------------------------------------------------


def test_small_example_reads(small: PortScenario) -> None:
    assert (small.depth, small.width, small.max_height, small.cell_size) == (2, 4, 3, 0.1)
    assert small.cost is CostModel.TRAVEL and not small.restricted
    assert small.container("L") == Container("L", Size.LARGE)
    pos = small.initial.positions
    assert pos["A"] == Cell(1, 1, 1) and pos["B"] == Cell(1, 2, 1) and pos["L"] == Cell(1, 1, 3)
    assert pos["D"] == Cell(2, 1, 2) and pos["E"] == Cell(2, 2, 2)
    assert small.initial.ship == ("M",)
    assert small.inserts == (Insert("M"),)
    assert (small.returns, small.retrievals) == (("C",), ("D", "A"))


def test_state_text_is_a_side_view(small: PortScenario) -> None:
    assert small.state_text() == (
        "# bay 1\n. . . .\nB . . .\nA C L L\n\n# bay 2\n. . . .\n. E . .\n. D . .\n\n# ship: M\n"
    )


def test_yaml_round_trip(small: PortScenario, tmp_path: Path) -> None:
    with_target = PortScenario(
        **{**_fields(small), "inserts": (Insert("M", Cell(2, 1, 3)),), "name": "Yes"}
    )
    for scn in (small, with_target, generate_port(3, large=2)):
        path = tmp_path / "again.yaml"
        path.write_text(port_scenario_to_yaml(scn, "round trip"), encoding="utf-8")
        assert load_port(load_yaml(path)) == scn


def _fields(scn: PortScenario) -> dict[str, Any]:
    """The constructor arguments that give ``scn`` back, to vary one of them."""
    return {f.name: getattr(scn, f.name) for f in dataclasses.fields(scn) if f.init}


BASE = """\
domain: port
cost: travel
cell_size: 0.1
depth: 1
width: 3
max_height: 3
containers: {A: small, B: small, L: large, S: small}
ship: [S]
bays: |
  .  .  .
  B  .  .
  A  L  L
insert: [S]
retrieve: [A]
"""


def _bad(tmp_path: Path, old: str, new: str) -> InputError:
    assert old in BASE
    path = tmp_path / "bad.yaml"
    path.write_text(BASE.replace(old, new), encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_port(load_yaml(path))
    return info.value


@pytest.mark.parametrize(
    ("old", "new", "line", "message"),
    [
        ("cost: travel", "cost: speed", 2, "cost must be one of travel, relocations, not 'speed'"),
        ("  B  .  .\n", "  B  .  X\n", 11, "unknown container 'X'"),
        (
            "  .  .  .\n  B",
            "  B  .  .\n  .",
            10,
            "container 'B' floats: nothing under it at bay 1 tier 3",
        ),
        ("  .  .  .\n", "  .  .  .\n  .  .  .\n", 10, "bay 1 has 4 tiers, max_height is 3"),
        ("  B  .  .\n", "  B  .\n", 11, "ragged bay 1: 2 cells in a row, width is 3"),
        ("  A  L  L\n", "  A  L  B\n", 11, "small container 'B' must fill one cell, not 2"),
        ("  A  L  L\n", "  A  L  .\n", 12, "large container 'L' must fill two neighbouring cells"),
        ("retrieve: [A]", "retrieve: [Q]", 14, "retrieve: unknown container 'Q'"),
        ("retrieve: [A]", "retrieve: [S]", 14, "retrieve: container 'S' has a task already"),
        ("insert: [S]", "insert: [B]", 13, "insert: container 'B' is not on the ship"),
        ("ship: [S]", "ship: [S, A]", 8, "container 'A' is both in the port and on the ship"),
        ("ship: [S]", "ship: []", 7, "container 'S' is neither in port nor on ship"),
        ("ship: [S]", "shipp: [S]", 8, "unknown key 'shipp'"),
        ("depth: 1", "depth: 0", 4, "depth must be a positive whole number, not 0"),
        ("L: large", "L: huge", 7, "container 'L': size must be small or large"),
        ("retrieve: [A]", "retrieve: [A]\nrelocations: any", 15, "relocations must be one of"),
    ],
)
def test_bad_scenarios_name_file_and_line(
    tmp_path: Path, old: str, new: str, line: int, message: str
) -> None:
    error = _bad(tmp_path, old, new)
    assert message in error.message
    assert str(error).startswith(f"{tmp_path / 'bad.yaml'}:{line}:"), str(error)


def test_bad_nested_items_point_at_their_line(tmp_path: Path) -> None:
    error = _bad(tmp_path, "retrieve: [A]", "retrieve:\n  - A\n  - B\n  - nope")
    assert (error.line, error.message) == (17, "retrieve: unknown container 'nope'")
    error = _bad(
        tmp_path,
        "insert: [S]",
        "containers2: 1\ninsert:\n  - {container: S, at: [1, 2, 3]}\n  - {container: S, at: 1}",
    )
    assert error.message.startswith("unknown key 'containers2'")
    error = _bad(tmp_path, "insert: [S]", "insert:\n  - S\n  - {container: S, at: [1, 2]}")
    assert (error.line, error.message) == (15, "insert: a cell is [bay, tier, column], not [1, 2]")


def test_insert_targets_may_not_overlap(tmp_path: Path) -> None:
    text = BASE.replace("S: small}", "S: small, M: large}").replace("ship: [S]", "ship: [S, M]")
    text = text.replace(
        "insert: [S]",
        "insert:\n  - {container: S, at: [1, 2, 3]}\n  - {container: M, at: [1, 2, 2]}",
    )
    path = tmp_path / "overlap.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(
        InputError, match=r"overlap.yaml:15:5: insert: 'M' at bay 1 tier 2 column 3"
    ):
        load_port(load_yaml(path))


def test_states_built_in_code_are_checked(small: PortScenario) -> None:
    def with_positions(**moved: Cell) -> PortState:
        return PortState.make({**small.initial.positions, **moved}, small.initial.ship)

    for state, message in [
        (with_positions(B=Cell(1, 3, 2)), "'B' floats"),
        (with_positions(B=Cell(1, 1, 4)), "'L' overlaps 'B' at bay 1 tier 1 column 4"),
        (with_positions(L=Cell(1, 1, 4)), "'L' at bay 1 tier 1 column 5 is outside the port"),
        (with_positions(B=Cell(1, 4, 1)), "'B' at tier 4 is above max_height 3"),
    ]:
        assert any(message in m for _, m in small.state_problems(state)), message
        with pytest.raises(InputError, match=message):
            PortScenario(**{**_fields(small), "initial": state})


# ---- the PDDL -----------------------------------------------------------------------------


def test_problem_parses_with_the_domain(small: PortScenario, small_problem: Any) -> None:
    assert small_problem.name == "small"
    names = {o.name for o in small_problem.all_objects}
    assert {"a", "l", "m", "b1t1c1", "b2t4c4", "b1t0c1", "r1", "r3"} <= names
    text = small.problem_pddl()
    assert "(large-at l b1t1c3)" in text and "(to-insert m)" in text
    assert "(= (move-cost b1t1c1 b1t1c2) 100)" in text  # one cell of 0.1 m
    assert "(= (ship-cost b1t1c2) 141)" in text
    assert "(restricted)" not in text
    assert "UNDEFINED_INITIAL_NUMERIC" not in str(small_problem.kind)  # every cost defined
    goals = {str(g) for g in small_problem.goals}
    assert goals == {"(in-port(m) and on-ship(c) and on-ship(d) and on-ship(a))"}


def test_move_costs_per_cost_model(small: PortScenario) -> None:
    a, b = Cell(1, 1, 1), Cell(1, 2, 2)
    assert small.move_cost(a, b) == round(100 * 2**0.5)
    assert small.move_cost(None, Cell(1, 1, 1)) == 100  # ship at [0, 1, 1]
    counting = PortScenario(**{**_fields(small), "cost": CostModel.RELOCATIONS})
    assert (counting.move_cost(a, b), counting.move_cost(a, None), counting.move_cost(None, a)) == (
        1, 0, 0,
    )  # fmt: skip


# UP simplifies static preconditions away when it grounds a step, so a step that breaks one is
# "not a valid action" without the precondition named; the oracle still names the rule.
STATIC = "does not create a valid action"
TYPE = "b1t4c1 can't be assigned to: slot"  # UP refuses the plan text itself


def test_illegal_steps_are_rejected_by_validator_and_oracle(
    small: PortScenario, small_problem: Any
) -> None:
    cases = [
        # B put where nothing is under it (b1t1c4 is full: L's right half, b1t2c4 is not)
        ("relocate-small b b1t2c1 b1t3c1 b1t3c4 b1t2c4", "not free(b1t2c4)", "'B' floats"),
        # B onto L's right half: two containers in a cell
        ("relocate-small b b1t2c1 b1t3c1 b1t1c4 b1t0c4", "free(b1t1c4)", "'L' overlaps 'B'"),
        # E on top of B, then D on E: one above max height (tier 4 is the ceiling, not a slot)
        (
            "relocate-small e b2t2c2 b2t3c2 b1t3c1 b1t2c1\n"
            "relocate-small d b2t1c2 b2t2c2 b1t4c1 b1t3c1",
            TYPE,
            "at tier 4 is above max_height 3",
        ),
        # M half on E, half on nothing
        ("insert-large m b2t3c2 b2t3c3 b2t2c2 b2t2c3", "not free(b2t2c3)", "'M' floats"),
        # B onto the cell above itself: its own support
        ("relocate-small b b1t2c1 b1t3c1 b1t3c1 b1t2c1", STATIC, "'B' floats"),
        # D is under E: removing it first needs E relocated
        ("retrieve-small d b2t1c2 b2t2c2 b2c2 r1 r2", "free(b2t2c2)", "'D' is covered"),
        # A before D: out of order
        ("relocate-small b b1t2c1 b1t3c1 b2t1c1 b2t0c1\n"
         "retrieve-small a b1t1c1 b1t2c1 b1c1 r2 r3", "turn(r2)", "out of order"),
    ]  # fmt: skip
    for steps, unsatisfied, oracle in cases:
        with pytest.raises(PlanningError, match=re.escape(oracle)):
            small.replay(_steps(steps))
        if unsatisfied is TYPE:
            with pytest.raises(UPTypeError, match=re.escape(TYPE)):
                validate(small_problem, plan_text(_steps(steps)))
            continue
        result = validate(small_problem, plan_text(_steps(steps)))
        assert result.status is ValidationResultStatus.INVALID, steps
        assert result.reason is FailedValidationReason.INAPPLICABLE_ACTION
        (log,) = result.log_messages
        assert unsatisfied in log.message, log.message


def _steps(text: str) -> list[tuple[str, list[str]]]:
    out = []
    for line in text.strip().split("\n"):
        name, *args = line.split()
        out.append((name, args))
    return out


def test_restricted_relocations_only_uncover_the_target(tmp_path: Path) -> None:
    scn = PortScenario(
        name="restricted",
        depth=1,
        width=3,
        max_height=3,
        cell_size=0.1,
        cost=CostModel.RELOCATIONS,
        containers=tuple(Container(n, Size.SMALL) for n in "ABCD"),
        initial=PortState.make(
            {"A": Cell(1, 1, 1), "B": Cell(1, 2, 1), "C": Cell(1, 1, 2), "D": Cell(1, 2, 2)}, ()
        ),
        retrievals=("A",),
        restricted=True,
    )
    problem = up_problem(scn, tmp_path)
    # D is not above the target A: it may not move, neither in PDDL nor in the oracle
    aim = "aim-small a b1t1c1 b1c1 r1"
    bad = f"{aim}\nrelocate-small-restricted d b1t2c2 b1t3c2 b1t1c3 b1t0c3 b1c2 b1c3"
    result = validate(problem, plan_text(_steps(bad)))
    assert result.status is ValidationResultStatus.INVALID
    assert "target-stack(b1c2)" in result.log_messages[0].message
    with pytest.raises(PlanningError, match="'D' is not above target 'A'"):
        scn.replay(_steps(bad))
    # the free relocation is switched off: UP finds it statically inapplicable
    result = validate(problem, plan_text(_steps("relocate-small b b1t2c1 b1t3c1 b1t1c3 b1t0c3")))
    assert result.status is ValidationResultStatus.INVALID
    assert "relocate-small(b, " in result.log_messages[0].message
    good = (
        f"{aim}\nrelocate-small-restricted b b1t2c1 b1t3c1 b1t1c3 b1t0c3 b1c1 b1c3\n"
        "retrieve-small a b1t1c1 b1t2c1 b1c1 r1 r2"
    )
    result = validate(problem, plan_text(_steps(good)))
    assert result.status is ValidationResultStatus.VALID
    states, cost = scn.replay(_steps(good))
    assert cost == 1 and scn.goal_reached(states[-1])


# ---- planners -----------------------------------------------------------------------------


@pytest.mark.parametrize("planner", ["fast-downward", "fast-downward-opt"])
def test_fast_downward_solves_the_small_example(
    small: PortScenario, small_problem: Any, planner: str
) -> None:
    steps = solve(small_problem, planner)
    result = validate(small_problem, plan_text(steps))
    assert result.status is ValidationResultStatus.VALID
    states, cost = small.replay(steps)  # the oracle agrees on every state and on the cost
    assert small.goal_reached(states[-1])
    assert [cost] == list(result.metric_evaluations.values())
    if planner == "fast-downward-opt":
        assert cost == 806  # measured; lama-first found 1252


def test_relocation_cost_counts_relocations(small: PortScenario, tmp_path: Path) -> None:
    counting = PortScenario(**{**_fields(small), "cost": CostModel.RELOCATIONS})
    steps = solve(up_problem(counting, tmp_path), "fast-downward-opt")
    states, cost = counting.replay(steps)
    assert cost == 2 == sum(name.startswith("relocate") for name, _ in steps)  # B and E
    assert counting.goal_reached(states[-1])


def test_generator_is_deterministic_and_solvable(tmp_path: Path) -> None:
    a, b = generate_port(7, large=2), generate_port(7, large=2)
    assert a == b and a != generate_port(8, large=2)
    assert sum(c.size is Size.LARGE for c in a.containers) == 2
    assert len(a.initial.ship) == 2 and len(a.retrievals) == 2 and len(a.returns) == 1
    steps = solve(up_problem(a, tmp_path), "fast-downward")
    states, _ = a.replay(steps)
    assert a.goal_reached(states[-1])
    with pytest.raises(InputError, match="do not fit"):
        generate_port(1, depth=1, width=2, max_height=2, in_port=5, on_ship=0, returns=0)


def test_insert_at_a_cell_builds_its_support(small: PortScenario, tmp_path: Path) -> None:
    # D, under the target cell's left half, leaves: the plan has to put something there first
    scn = PortScenario(**{**_fields(small), "inserts": (Insert("M", Cell(2, 2, 2)),)})
    steps = solve(up_problem(scn, tmp_path), "fast-downward-opt")
    states, cost = scn.replay(steps)
    assert scn.goal_reached(states[-1]) and states[-1].positions["M"] == Cell(2, 2, 2)
    assert cost == 1024  # measured: E and B become M's supports


def test_replanning_starts_from_an_observed_state(
    small: PortScenario, small_problem: Any, tmp_path: Path
) -> None:
    steps = solve(small_problem, "fast-downward-opt")
    states, cost = small.replay(steps)
    middle = states[4]  # D retrieved, A not yet
    assert "d" in {a[1] for a in small.problem(middle).init if a[0] == "on-ship"}
    assert ("turn", "r2") in small.problem(middle).init
    rest_steps = solve(up_problem(small, tmp_path, middle), "fast-downward-opt")
    assert small.replay(steps[:4] + rest_steps)[1] == cost  # the rest of an optimal plan
    end = states[-1]  # put D back on a free floor cell: A has left before it
    filled = {c for n, at in end.placed for c in small.container(n).cells(at)}
    floor = next(c for c in small.slots() if c.tier == 1 and c not in filled)
    back = PortState.make({**end.positions, "D": floor}, set(end.ship) - {"D"})
    with pytest.raises(PlanningError, match="retrievals left out of order"):
        small.problem(back)
    with pytest.raises(PlanningError, match="every container once"):
        small.problem(PortState.make(end.positions, ["M"]))


def test_generated_names_skip_those_the_pddl_problem_keeps() -> None:
    # the 44th label was R1, a rank of the PDDL problem, and the scenario was refused
    sc = generate_port(0, depth=3, width=6, max_height=6, in_port=100, on_ship=0, returns=0,
                       retrievals=1)
    names = [c.name for c in sc.containers]
    assert len(set(names)) == 100 and "R1" not in names and names[:3] == ["A", "B", "C"]
    assert not list(sc.problems())
