"""What a planning call returns: one status vocabulary and the outcome every entry point gives."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from vgp.model.plan import Action
from vgp.planning.validate import Verdict


class Status(StrEnum):
    """How a planning call ended. ``unsolvable`` is a proof (the whole search space was
    searched); ``gave-up`` is an incomplete search that ended without a plan, which proves
    nothing; ``timeout`` is the clock or a node budget; ``error`` an invalid plan or a failed
    peer."""

    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"
    GAVE_UP = "gave-up"
    TIMEOUT = "timeout"
    ERROR = "error"


@dataclass
class Outcome:
    status: Status
    planner: str
    plan: list[Action]
    cost: int | None
    valid: bool
    time_s: float
    nodes: int | None
    verdict: Verdict | None = None
    message: str = ""
    extra: dict[str, Any] = field(default_factory=dict)
    trace: list[Any] | None = field(default=None, repr=False)  # the rules' decisions (--trace)

    @property
    def solved(self) -> bool:
        return self.status is Status.SOLVED

    def to_json(self) -> dict[str, Any]:
        return {
            "status": str(self.status), "planner": self.planner,
            "plan": [str(a) for a in self.plan], "cost": self.cost, "valid": self.valid,
            "time_s": round(self.time_s, 4), "nodes": self.nodes,
            **({"message": self.message} if self.message else {}), **self.extra,
        }
