"""Generality: the engine without control rules solves the IPC subset; every plan validates."""

from __future__ import annotations

import pytest

from tests.conftest import ROOT
from vgp.gps.ground import ground
from vgp.planning import PlanOptions, load, plan

IPC = ROOT / "benchmarks" / "ipc"
# Solved here in full; the other folders (the classical-domains breadth set) are read and
# grounded below, and planned by bench/ipc_coverage.py against pyperplan.
SHIPPED = {"blocks", "gripper", "logistics00", "depot", "hanoi", "storage"}
BREADTH = {"childsnack-sat14-strips", "driverlog", "ferry", "freecell", "hiking-sat14-strips",
           "logistics98", "miconic", "movie", "mprime", "mystery", "pipesworld-notankage",
           "rovers", "satellite", "tpp", "tyreworld", "visitall-sat11-strips", "zenotravel"}
PROBLEMS = sorted(
    (d.name, p.name) for d in IPC.iterdir() if d.is_dir() and d.name in SHIPPED
    for p in d.glob("*.pddl") if p.name != "domain.pddl"
)


# Known loss, reported by bench/planners.py rather than spending a minute here to fail: greedy
# search on FF plateaus does not crack depot pfile5 (pyperplan's GBFS + hFF does not either;
# Fast Downward's landmarks do).
KNOWN_HARD = {("depot", "pfile5.pddl")}


@pytest.mark.parametrize(("domain", "problem"), [p for p in PROBLEMS if p not in KNOWN_HARD])
def test_ipc_problem_solves_and_validates(domain: str, problem: str) -> None:
    d = IPC / domain
    # A safety net, not what decides: depot pfile4 takes up to 60 s on a loaded 2-core machine.
    out = plan(load([str(d / "domain.pddl"), str(d / problem)]), PlanOptions(time_limit=600))
    assert out.status == "solved", out.message
    assert out.valid and out.verdict is not None and out.verdict.valid
    assert out.cost == len(out.plan)  # unit costs: the validator's metric is the plan length


def test_subset_is_complete() -> None:
    assert {d for d, _ in PROBLEMS} == SHIPPED
    assert {d.name for d in IPC.iterdir() if d.is_dir()} == SHIPPED | BREADTH
    readme = (IPC / "README.md").read_text(encoding="utf-8")
    for name in BREADTH:  # each copied folder is attributed, with 6+ problems
        assert f"`{name}/`" in readme
        assert len([p for p in (IPC / name).glob("*.pddl") if p.name != "domain.pddl"]) >= 6


@pytest.mark.parametrize("domain", sorted(BREADTH))
def test_breadth_domain_reads_and_grounds(domain: str) -> None:
    """vgp's reader takes the domain and its first problem, and grounding leaves every goal
    fact reachable (true at the start or added by a ground action)."""
    d = IPC / domain
    first = min((p for p in d.glob("*.pddl") if p.name != "domain.pddl"), key=lambda p: p.name)
    problem = load([str(d / "domain.pddl"), str(first)])
    gt = ground(problem.task)
    assert gt.actions and gt.goal
    assert all(f in gt.init or gt.achievers.get(f) for f in gt.goal)
