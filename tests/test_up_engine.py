"""vgp as a unified-planning engine: OneshotPlanner(name="vgp") after importing vgp."""

from __future__ import annotations

import subprocess
import sys

from tests.conftest import ROOT

SCRIPT = f"""
import vgp
import unified_planning.shortcuts as S
from unified_planning.io import PDDLReader
S.get_environment().credits_stream = None
p = PDDLReader().parse_problem("{ROOT}/benchmarks/ipc/gripper/domain.pddl",
                               "{ROOT}/benchmarks/ipc/gripper/prob02.pddl")
with S.OneshotPlanner(name="vgp") as planner:
    assert planner.supports(p.kind)
    res = planner.solve(p, timeout=30)
print(res.status.name, len(res.plan.actions))
with S.PlanValidator(name="sequential_plan_validator") as v:
    print(v.validate(p, res.plan).status.name)
"""


def test_oneshot_planner_by_name_after_import() -> None:
    # A fresh interpreter: registration must not depend on import order in this process.
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                         timeout=600, check=True).stdout.split()
    assert out == ["SOLVED_SATISFICING", "21", "VALID"] or (
        out[0] == "SOLVED_SATISFICING" and out[-1] == "VALID"
    )


def test_import_vgp_stays_light() -> None:
    code = "import sys, vgp; print('unified_planning' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "False"


def test_supported_kind_is_honest() -> None:
    from unified_planning.model import ProblemKind

    from vgp.up_engine import VgpEngine

    kind = ProblemKind()
    kind.set_problem_class("ACTION_BASED")
    kind.set_effects_kind("CONDITIONAL_EFFECTS")
    assert not VgpEngine.supports(kind)
