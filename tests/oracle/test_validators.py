"""vgp's replay (the default validator) against unified-planning's, differentially: the same
verdict, the same cost when valid and the same failing step where both name one, on a few
hundred plans over IPC problems read by vgp's own reader (unified-planning reads them from
the files) and on scenarios (unified-planning reads their exported PDDL). The same with
thousands of plans: bench/validate_differential.py."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.oracle.plan_mutants import compare, plans
from vgp.planning import load

ROOT = Path(__file__).resolve().parents[2]
IPC = ROOT / "benchmarks" / "ipc"
INPUTS = [
    [IPC / "blocks/domain.pddl", IPC / "blocks/probBLOCKS-4-0.pddl"],
    [IPC / "gripper/domain.pddl", IPC / "gripper/prob01.pddl"],
    [IPC / "depot/domain.pddl", IPC / "depot/pfile1.pddl"],
    [IPC / "logistics00/domain.pddl", IPC / "logistics00/problogistics-4-0.pddl"],
    [IPC / "hanoi/domain.pddl", IPC / "hanoi/pfile3.pddl"],
    [ROOT / "problems/mixed_pieces/tiny.yaml"],
    [ROOT / "tests/data/fuzz/port_tiny.yaml"],
]
PLANS = 40  # per input: 280 in all


@pytest.mark.parametrize("inputs", INPUTS, ids=lambda i: i[-1].stem)
def test_replay_agrees_with_unified_planning(inputs: list[Path]) -> None:
    problem = load(inputs)
    found = [compare(problem, p) for p in plans(problem, 7, PLANS)]
    wrong = [c for c in found if not c.agree]
    assert not wrong, "\n".join(f"{[str(a) for a in c.plan]}: vgp {c.ours}, up {c.theirs}"
                                for c in wrong[:5])
    valid = sum(c.ours[0] for c in found)
    assert 1 <= valid < len(found)  # both kinds were checked: the test can fail either way
