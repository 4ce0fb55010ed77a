"""The planning-effort model: planner counts to seconds at fixed rates, no clock."""

from __future__ import annotations

import pytest

from vgp.model.mixed_pieces import generate
from vgp.replan import effort
from vgp.replan.domain import MixedAdapter


def test_counts_and_rates() -> None:
    assert effort.decisions({"goal": 3, "operator": 4, "bindings": 5}, 99) == 12
    assert effort.decisions(7, 99) == 7
    assert effort.decisions(None, 9) == 9 and effort.decisions(None, None) == 0
    assert effort.planning_s("mixed_pieces", 100) == pytest.approx(0.010 + 100 * 1.2e-4)
    assert effort.planning_s("port", 0, calls=2) == pytest.approx(0.020)
    assert effort.planning_s("elsewhere", 4) == pytest.approx(0.010 + 4 * 2.5e-4)
    assert effort.improve_budget("mixed_pieces", 1.0) == 6_000
    assert effort.improve_budget("port", 0.01) == 1  # never an empty budget
    assert effort.improve_clock(0.1) == 60.0 and effort.improve_clock(10.0) == 300.0


def test_a_plans_time_is_its_modelled_effort_not_the_clock() -> None:
    ad = MixedAdapter(generate(4, 4, 5, 2, 3))
    first, again = ad.plan(ad.initial()), ad.plan(ad.initial())  # the second: grounding cached
    assert first.solved and first.decisions > 0
    assert first.time_s == effort.planning_s("mixed_pieces", first.decisions)
    assert (again.plan, again.time_s) == (first.plan, first.time_s)
    assert first.wall_s > 0  # measured, and reported apart
