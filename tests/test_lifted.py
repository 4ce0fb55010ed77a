"""The lifted engine: same decisions as the ground one on small boards, plans that replay,
nearest-first search that agrees with a full scan, and the CLI's honest validation note."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from vgp.cli import main
from vgp.gps.engine import plan
from vgp.gps.lifted import LiftedPlanner, LiftedState, plan_lifted, replay
from vgp.gps.lifted_solve import ground_size, prefer_lifted
from vgp.model.mixed_pieces import CellDistances, cell_name, generate
from vgp.model.plan import Action
from vgp.rules import RulePolicy, load_rules
from vgp.rules.ast import RuleSet
from vgp.solve import load, task_from_data

ROOT = Path(__file__).resolve().parent.parent
MIXED = ROOT / "domains/mixed_pieces.pddl"
RULES = ROOT / "domains/mixed_pieces.rules"
DEMO = str(ROOT / "problems/mixed_pieces/demo.yaml")


@pytest.fixture(scope="module")
def rules() -> RuleSet:
    return load_rules(RULES, MIXED)


def test_demo_plan_is_the_ground_engines(rules: RuleSet) -> None:
    task = load([DEMO]).task
    ground = plan(task, "dfs", 30, policy=RulePolicy(rules))
    lifted = plan_lifted(task, rules)
    assert lifted.status == "solved" and lifted.valid
    assert lifted.plan == ground.plan and lifted.cost == ground.cost
    assert lifted.firings["nearest-block-first"] > 0


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_8x8_plans_replay_and_cost_like_the_ground_engine(rules: RuleSet, seed: int) -> None:
    task = task_from_data(MIXED, generate(8, 8, 30, 6, seed).problem())
    ground = plan(task, "dfs", 30, policy=RulePolicy(rules), improve=False)
    lifted = plan_lifted(task, rules)
    assert lifted.status == "solved" and lifted.valid
    assert replay(task, lifted.plan) == (True, lifted.cost, "")
    # Ties the rules leave are broken differently (no h_add estimate), nothing else.
    assert ground.cost is not None and lifted.cost is not None
    assert abs(lifted.cost - ground.cost) <= 0.12 * ground.cost


def test_nearest_first_agrees_with_a_full_scan(rules: RuleSet) -> None:
    task = task_from_data(MIXED, generate(12, 12, 50, 6, seed=7).problem())
    fast = LiftedPlanner(task, rules)
    slow = LiftedPlanner(task, rules)
    slow.nearest = None  # every argmin by scanning its solutions
    a, b = fast.solve(), slow.solve()
    assert a.valid and b.valid
    assert "nearest-probes" in a.decisions and "nearest-probes" not in b.decisions
    assert a.cost == b.cost


def test_replay_rejects_broken_plans(rules: RuleSet) -> None:
    task = load([DEMO]).task
    good = plan_lifted(task, rules).plan
    assert replay(task, good)[0]
    ok, _, why = replay(task, good[:-1])
    assert not ok and "goal" in why
    ok, _, why = replay(task, good[1:])
    assert not ok and "step 1" in why and "precondition" in why
    ok, _, why = replay(task, [Action("fly", ("c-0-0",))])
    assert not ok and "unknown action" in why


def test_state_indexes_follow_adds_and_removes() -> None:
    s = LiftedState([("on", "a", "c-0-0"), ("on", "a", "c-0-1"), ("empty", "c-0-2")])
    assert sorted(s.lookup("on", 0, "a")) == [("a", "c-0-0"), ("a", "c-0-1")]
    s.remove(("on", "a", "c-0-0"))
    s.add(("on", "x", "c-0-0"))
    assert list(s.lookup("on", 0, "a")) == [("a", "c-0-1")]
    assert list(s.lookup("on", 1, "c-0-0")) == [("x", "c-0-0")]
    assert ("on", "x", "c-0-0") in s and ("on", "a", "c-0-0") not in s
    assert list(s.by_pred["on"]) == [("a", "c-0-1"), ("x", "c-0-0")]


def test_cells_nearest_first_cover_the_board_in_distance_order() -> None:
    sc = generate(5, 7, 3, 2, seed=1)
    table = CellDistances(sc)
    origin = cell_name((1, 5))
    got = list(table.nearest("dist", origin))
    assert len(got) == 5 * 7 - 1 and origin not in {c for c, _ in got}
    values = [d for _, d in got]
    assert values == sorted(values)
    assert all(table[("dist", (origin, c))] == d for c, d in got)
    assert list(table.nearest("other", origin)) == []


def test_time_limit_stops_the_descent(rules: RuleSet) -> None:
    task = task_from_data(MIXED, generate(30, 30, 200, 12, seed=2).problem())
    res = plan_lifted(task, rules, time_limit=0.0)
    assert res.status == "timeout" and res.plan == []


def test_ground_size_picks_lifted_for_large_boards() -> None:
    small = task_from_data(MIXED, generate(8, 8, 20, 4, 1).problem())
    large = task_from_data(MIXED, generate(20, 20, 50, 4, 1).problem())
    assert ground_size(small) == 64 * 64 + 2 * 64 * 4
    assert not prefer_lifted(small) and prefer_lifted(large)
    assert math.isclose(ground_size(large), 400 * 400 + 2 * 400 * 4)
    port = load([str(ROOT / "problems/port/small.yaml")]).task
    assert not prefer_lifted(port)  # static stack geometry: grounding prunes, stays ground


def test_cli_lifted_says_how_it_validated(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve", DEMO, "--strategy", "lifted", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["status"] == "solved" and d["valid"] is True
    assert d["strategy"] == "lifted" and d["validated_by"] == "vgp replay"
    assert d["cost"] == 953
    assert main(["solve", DEMO, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["strategy"] == "dfs" and d["validated_by"] == "unified-planning"
    assert d["cost"] == 953


def test_cli_goes_lifted_on_a_large_board(capsys: pytest.CaptureFixture[str],
                                          tmp_path: Path) -> None:
    big = str(tmp_path / "big.yaml")
    assert main(["generate", "mixed-pieces", "--rows", "24", "--cols", "24", "--blocks", "60",
                 "--labels", "6", "--seed", "3", "-o", big]) == 0
    capsys.readouterr()
    assert main(["solve", big, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["strategy"] == "lifted" and d["valid"] is True and d["validated_by"] == "vgp replay"


def test_commit_mode_keeps_to_its_goal_and_replays(rules: RuleSet) -> None:
    task = task_from_data(MIXED, generate(10, 10, 40, 6, seed=4).problem())
    fresh = plan_lifted(task, rules)
    commit = plan_lifted(task, rules, commit=True)
    assert fresh.valid and commit.valid
    # Committed, the occupant of a goal cell is set down near it rather than re-planned for.
    assert commit.plan != fresh.plan
    assert commit.decisions["goal"] < fresh.decisions["goal"]


def test_the_time_limit_holds_inside_a_descent() -> None:
    """A port whose rules send the lifted descent enumerating: it stops at the limit (it
    used to check the clock between descents only, and ran for minutes)."""
    import time

    from vgp.model.port import generate_port
    from vgp.solve import domain_file

    port = domain_file("port")
    task = task_from_data(port, generate_port(2, large=2).problem())
    start = time.monotonic()
    got = plan_lifted(task, load_rules(port.with_suffix(".rules"), port), time_limit=0.5)
    assert got.status in ("timeout", "unsolvable")
    assert time.monotonic() - start < 3.0
