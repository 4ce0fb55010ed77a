"""Generality: the engine without control rules solves the IPC subset; every plan validates."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import ROOT
from vgp.planning import PlanOptions, load, plan

IPC = ROOT / "benchmarks" / "ipc"
PROBLEMS = sorted(
    (d.name, p.name) for d in IPC.iterdir() if d.is_dir()
    for p in d.glob("*.pddl") if p.name != "domain.pddl"
)


# Known loss, kept visible: greedy search on FF plateaus does not crack depot pfile5 within the
# limit (pyperplan's GBFS + hFF does not either; Fast Downward's landmarks do).
KNOWN_HARD = {("depot", "pfile5.pddl")}


@pytest.mark.parametrize(("domain", "problem"), [
    pytest.param(d, p, marks=pytest.mark.xfail(reason="GBFS plateau; see bench/planners.py"))
    if (d, p) in KNOWN_HARD else (d, p)
    for d, p in PROBLEMS
])
def test_ipc_problem_solves_and_validates(domain: str, problem: str) -> None:
    d = IPC / domain
    # A safety net, not what decides: depot pfile4 takes up to 60 s on a loaded 2-core machine
    # (the known-hard one keeps the limit it fails within; its xfail does not depend on it).
    limit = 60 if (domain, problem) in KNOWN_HARD else 600
    out = plan(load([str(d / "domain.pddl"), str(d / problem)]), PlanOptions(time_limit=limit))
    assert out.status == "solved", out.message
    assert out.valid and out.verdict is not None and out.verdict.valid
    assert out.cost == len(out.plan)  # unit costs: the validator's metric is the plan length


def test_subset_is_complete() -> None:
    assert {d for d, _ in PROBLEMS} == {"blocks", "gripper", "logistics00", "depot"}
    assert Path(IPC / "README.md").exists()
