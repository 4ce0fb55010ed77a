"""What a planning call returns: the outcome every entry point gives."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from vgp.gps.status import Status
from vgp.model.plan import Action
from vgp.planning.validate import Verdict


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
        # Clock readings are named *_wall_s (and time_s, the command's whole time, a name the
        # command-line contract fixes), so that what a seed or a budget reproduces (all the
        # rest) can be compared by dropping them by name.
        return {
            "status": str(self.status), "planner": self.planner,
            "plan": [str(a) for a in self.plan], "cost": self.cost, "valid": self.valid,
            "time_s": round(self.time_s, 4), "nodes": self.nodes,
            **({"message": self.message} if self.message else {}), **self.extra,
        }


__all__ = ["Outcome", "Status"]
