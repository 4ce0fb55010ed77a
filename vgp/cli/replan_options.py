"""Options and the plan base shared by ``vgp run``, ``vgp experiment`` and ``vgp stats``."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from vgp.cli.argtypes import add_time_limits, non_negative_float, probability, seed
from vgp.errors import InputError

DECISION_BUDGET_S = 0.05  # = vgp.replan.replanner.DECISION_BUDGET_S, not imported: kept light

POLICY_CHOICES = ("replan", "repair", "paper", "learned", "oracle")


def add_common(p: argparse.ArgumentParser, db_help: str, events: float = 0.0) -> None:
    p.add_argument("--events", type=probability, default=events, metavar="RATE",
                   help=f"probability per step of a random disturbance (default {events:g})")
    p.add_argument("--seed", type=seed, default=0, help="seeds disturbances and thr's start")
    p.add_argument("--db", metavar="PATH", help=db_help)
    add_time_limits(p, 10.0, "seconds per planner call, a safety net: decisions are bounded "
                    "by modelled planning time, see --decision-budget")
    p.add_argument("--time-weight", type=non_negative_float, default=None, metavar="MM_PER_S",
                   help="planning time's weight in the total cost (default 200 mm/s)")
    p.add_argument("--decision-budget", type=non_negative_float, default=DECISION_BUDGET_S,
                   metavar="S",
                   help="learned policy: plan a further alternative only while the decision "
                   f"is expected to stay within S seconds of modelled planning time, the same "
                   f"on any machine (default {DECISION_BUDGET_S}; 0: no cap)")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def open_base(path: str | None, *, must_exist: bool = False) -> Any:
    from vgp.replan.planbase import PlanBase

    p = Path(path) if path else PlanBase.default_path()
    if must_exist and not p.exists():
        raise InputError("no plan base here (run vgp run or vgp experiment first)", p)
    return PlanBase(p)


