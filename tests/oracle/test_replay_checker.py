"""The independent replay checker (tests/oracle/replay_checker.py) and the soundness sweep
(bench/soundness.py) at a small budget; the full sweep (200 + 200) is the bench."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from bench import soundness
from tests.oracle import replay_checker
from tests.oracle.replay_checker import Rejected, check

ROOT = Path(__file__).resolve().parent.parent.parent
DATA = ROOT / "tests/data/fuzz"
SEEDS = [("problems/mixed_pieces/tiny.yaml", "tiny.plan"),
         ("tests/data/fuzz/port_tiny.yaml", "port_tiny.plan")]


def _plan(name: str) -> tuple[list[str], int]:
    text = (DATA / name).read_text()
    cost = re.search(r"; cost = (\d+)", text)
    assert cost
    return [ln for ln in text.splitlines() if ln.startswith("(")], int(cost[1])


@pytest.mark.parametrize(("scenario", "plan"), SEEDS)
def test_vgp_plans_replay_at_their_cost(scenario: str, plan: str) -> None:
    steps, cost = _plan(plan)
    assert check((ROOT / scenario).read_text(), steps) == cost


@pytest.mark.parametrize(("scenario", "plan"), SEEDS)
def test_a_plan_missing_any_step_is_rejected(scenario: str, plan: str) -> None:
    steps, _ = _plan(plan)
    for i in range(len(steps)):
        with pytest.raises(Rejected):
            check((ROOT / scenario).read_text(), steps[:i] + steps[i + 1:])


def test_port_rules_the_checker_enforces() -> None:
    text = (DATA / "port_tiny.yaml").read_text()
    steps, _ = _plan("port_tiny.plan")
    out_of_turn = ["(retrieve-large b b1t1c1 b1t1c2 b1t2c1 b1t2c2 b1c1 b1c2 r1 r2)"]
    with pytest.raises(Rejected, match="covered"):  # C stands on B
        check(text, out_of_turn)
    onto_itself = ["(relocate-small c b1t2c2 b1t3c2 b1t3c2 b1t2c2)"]
    with pytest.raises(Rejected, match="cannot stand"):
        check(text, onto_itself)
    restricted = text.replace("relocations: free", "relocations: restricted")
    with pytest.raises(Rejected, match="wrong relocation kind"):
        check(restricted, steps)
    relocations = text.replace("cost: travel", "cost: relocations")
    assert check(relocations, steps) == 1  # one port-to-port move; ship legs are free


def test_the_checker_imports_no_planner() -> None:
    source = Path(replay_checker.__file__).read_text()
    assert not re.search(r"^\s*(from|import)\s+vgp", source, re.M)


def test_small_sweep_finds_no_disagreement(tmp_path: Path) -> None:
    """One mixed-pieces board and a port of each cost model x relocation rule."""
    result = soundness.sweep(1, 4, seed=7, time_limit=20, out=tmp_path)
    assert not result.disagreements, result.disagreements
    assert sum(n for k, n in result.counts.items() if k.endswith("solved")) >= 4
