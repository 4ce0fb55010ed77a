"""The symbolic world: plan steps applied to the true state, disturbances applied to it too,
and a perfect observation (``vgp experiment --symbolic``, ``vgp run --symbolic``)."""

from __future__ import annotations

from vgp.model.plan import Action
from vgp.replan.disturb import Resolved, Schedule, apply_moves, resolve
from vgp.replan.domain import ActionError, Adapter
from vgp.replan.world import State, StepReport


class SymbolicWorld:
    """Implements :class:`vgp.replan.world.World` on the adapter's state.

    An inapplicable step (a pick where the block was moved away) fails and changes nothing,
    as a vacuum gripper closing on an empty cell would; the monitor then sees the difference.
    """

    def __init__(self, adapter: Adapter, schedule: Schedule | None = None,
                 start: State | None = None) -> None:
        self.adapter = adapter
        self.schedule = schedule or Schedule(adapter.domain)
        self.state: State = adapter.initial() if start is None else start
        self.events: list[Resolved] = []

    def disturb(self, index: int, action: Action) -> list[str]:
        notes = []
        for i, d in enumerate(self.schedule.due(index)):
            r = resolve(d, self.adapter.scenario, self.state, self.schedule.rng(index, i))
            self.state = apply_moves(self.state, r.moves)
            self.events.append(r)
            notes.append(r.note)
        return notes

    def execute(self, index: int, action: Action) -> StepReport:
        try:
            travel = self.adapter.travel_mm(self.state, action)
            self.state = self.adapter.apply(self.state, action)
        except ActionError as e:
            return StepReport(False, 0.0, f"{action} failed: {e}")
        return StepReport(True, travel)

    def observe(self) -> State:
        return self.state

    def close(self) -> None:
        pass
