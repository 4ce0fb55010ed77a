"""``vgp run`` loads, reads and grounds before the first step (Adapter.prepare): a start from
the plan base makes no planner call, so its first replanning decision used to pay for the
planner's imports, the domain, the rule file and the first grounding (0.12-0.16 s against
the 0.05 s decision budget on demo_run.yaml, under load; 0.02 s after)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from vgp.cli import main
from vgp.planning import PlanningSession, load_scenario
from vgp.replan import domain
from vgp.replan.domain import adapter_for

ROOT = Path(__file__).resolve().parents[2]
DEMO_RUN = ROOT / "problems/mixed_pieces/demo_run.yaml"


def test_prepare_leaves_the_rules_and_a_grounding_to_the_first_decision(
        monkeypatch: pytest.MonkeyPatch) -> None:
    session = PlanningSession(cache_groundings=True)  # this test's own, whatever ran before
    monkeypatch.setattr(domain, "_session", lambda: session)
    adapter = adapter_for(load_scenario(DEMO_RUN))
    grounded = session.grounded
    adapter.prepare()
    assert session.has_rules(ROOT / "domains/mixed_pieces.rules", adapter.domain_path)
    assert session.grounded == grounded + 1
    reused = session.reused
    start = adapter.initial()
    first = adapter.plan(start, None, 10.0)  # what the first decision's replan calls
    assert first.solved and session.grounded == grounded + 1 and session.reused > reused


def test_run_prepares_before_the_first_step(monkeypatch: pytest.MonkeyPatch,
                                            tmp_path: Path) -> None:
    calls: list[str] = []
    real_prepare = domain.Adapter.prepare

    def prepare(self: Any, *args: Any) -> None:
        calls.append("prepare")
        real_prepare(self, *args)

    import vgp.replan.loop as loop

    real_run = loop.run_episode

    def run_episode(*args: Any, **kw: Any) -> Any:
        calls.append("episode")
        return real_run(*args, **kw)

    monkeypatch.setattr(domain.Adapter, "prepare", prepare)
    monkeypatch.setattr(loop, "run_episode", run_episode)
    assert main(["run", str(DEMO_RUN), "--symbolic", "--db", str(tmp_path / "b.sqlite")]) == 0
    assert calls == ["prepare", "episode"]
