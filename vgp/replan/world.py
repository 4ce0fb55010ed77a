"""What the monitoring loop talks to: a world that executes plan steps and is observed.

Two worlds implement :class:`World`: the symbolic one (actions applied to the state, seeded
disturbances on the state; ``vgp experiment --symbolic``) and the simulated one (MuJoCo arm,
top camera and the letter network; ``vgp run``). The loop, the replanner and the plan base see
only these types, so they never import MuJoCo.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from vgp.model.mixed_pieces import Cell, Grid
from vgp.model.plan import Action
from vgp.model.port import PortState


@dataclass(frozen=True)
class MixedState:
    """A mixed-pieces world model: the board, where the arm is, what it holds (a letter)."""

    grid: Grid
    arm: Cell
    held: str | None = None


State = MixedState | PortState


@dataclass(frozen=True)
class StepReport:
    """How one executed step went: ``travel_mm`` is what the arm actually travelled."""

    ok: bool
    travel_mm: float
    message: str = ""
    contacts: int = 0  # unintended contacts of the arm or the carried body (simulator)


class World(Protocol):
    """The world a plan runs in. Calls come in the order disturb, execute, observe per step.

    A world that knows the truth beyond what the monitor observes (the simulator's poses)
    may also offer ``goal_reached() -> bool``; the loop's report is then judged by it.
    """

    def disturb(self, index: int, action: Action) -> list[str]:
        """Apply the scheduled and random disturbances due before step ``index``; describe them."""
        ...

    def execute(self, index: int, action: Action) -> StepReport:
        """Run one plan step."""
        ...

    def observe(self) -> State:
        """The world model as the monitor perceives it now (vision in simulation)."""
        ...

    def close(self) -> None: ...
