"""The monitoring loop (paper §2, ``execute()``): execute a step, update the expected world
model, observe, compare; on a discrepancy ask the replanner and go on with its plan.

Per executed step: ``world.disturb`` (what happens behind the plan's back), ``world.execute``,
the expected model advanced by the step, ``world.observe``, ``dm = adapter.dm(expected,
observed)``; when ``dm > 0`` the replanner decides and the observed state becomes the expected
one. The episode ends at the goal, when no alternative has a plan, or at ``max_steps``.

Afterwards the path actually walked is filed in the plan base: the executed steps from the
last discrepancy on reach the goal undisturbed, so each of their states is stored with the
rest of that path (quality ``executed``); every plan made during the episode is stored as it
was planned (quality ``planned``) when it is made.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from vgp.model.plan import Action
from vgp.replan.domain import ActionError, Adapter
from vgp.replan.learning import total_cost
from vgp.replan.replanner import ALTERNATIVES, Decision, Replanner
from vgp.replan.world import State, World


@dataclass
class StepLine:
    """One step of the monitoring output."""

    step: int  # counted from 1, as the video, the events ("before step N") and the report
    action: str
    events: list[str]
    ok: bool
    travel_mm: float
    dm: float
    decision: str | None = None  # the alternative taken, when dm > 0
    why: str = ""
    planning_s: float = 0.0  # modelled (vgp.replan.effort): the same on every run
    decision_wall_s: float = 0.0  # measured; not in the text, which a seed must reproduce
    message: str = ""
    remaining: int = 0  # steps the plan has left after this one (after a decision: the new)
    choice: Decision | None = field(default=None, repr=False)  # the decision, for reports
    contacts: int = 0  # unintended contacts the step reported (vgp.exec.physics.Contact)

    def text(self) -> str:
        head = (f"step {self.step:3d} [{self.remaining:3d} left] {self.action:<28s} "
                f"dm {self.dm:5.2f}")
        bits = [f"event: {e}" for e in self.events]
        if not self.ok and self.message:
            bits.append(self.message)
        if self.decision:
            bits.append(f"-> {self.decision} ({self.why}; planning "
                        f"{1000 * self.planning_s:.0f} ms)")
        elif self.dm > 0:
            bits.append(f"-> failed: {self.why}")
        return head + ("  " + "; ".join(bits) if bits else "")


@dataclass
class EpisodeReport:
    success: bool
    steps: int
    travel_mm: float
    planning_time_s: float  # initial plan and every decision's planner time (modelled)
    decision_wall_s: float  # the replanning decisions on the clock
    replans: dict[str, int]
    final_state_matches_goal: bool
    original_plan: list[str]
    executed: list[str]
    plan_changes: int  # edit distance between the original plan and the steps executed
    plan_stability: float  # 1 - plan_changes / the longer of the two
    initial_travel_mm: float  # what the original plan would have travelled
    lines: list[StepLine] = field(default_factory=list)
    decisions: list[Decision] = field(default_factory=list, repr=False)
    reason: str = ""
    wall_s: float = 0.0
    planning_wall_s: float = 0.0  # every planner call of the episode on the clock
    final_state: State | None = field(default=None, repr=False)  # as last observed

    def total_cost(self, weight: float) -> float:
        return total_cost(self.travel_mm, self.planning_time_s, weight)

    def to_json(self) -> dict[str, Any]:
        return {
            "success": self.success, "steps": self.steps,
            "travel_mm": round(self.travel_mm, 1),
            "planning_time_s": round(self.planning_time_s, 4),
            "planning_wall_s": round(self.planning_wall_s, 4),
            "decision_wall_s": round(self.decision_wall_s, 4),
            "replans": self.replans,
            "final_state_matches_goal": self.final_state_matches_goal,
            "plan_changes": self.plan_changes, "plan_stability": round(self.plan_stability, 4),
            "initial_travel_mm": round(self.initial_travel_mm, 1),
            "reason": self.reason, "wall_s": round(self.wall_s, 3),
            "monitor": [line.text() for line in self.lines],
            "contacts": sum(line.contacts for line in self.lines),
        }


def edit_distance(a: Sequence[str], b: Sequence[str]) -> int:
    """Levenshtein distance between two action sequences (insert, delete, substitute: 1)."""
    prev = list(range(len(b) + 1))
    for i, x in enumerate(a, start=1):
        cur = [i]
        for j, y in enumerate(b, start=1):
            cur.append(min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (x != y)))
        prev = cur
    return prev[-1]


def run_episode(
    adapter: Adapter, world: World, replanner: Replanner, *,
    max_steps: int | None = None, monitor: Callable[[StepLine], None] | None = None,
    store: bool = True, deadline: float | None = None,
) -> EpisodeReport:
    """Plan from the initial state, then execute and monitor until the goal (module doc);
    stop unsuccessful at ``deadline`` (``time.monotonic()``), planner calls cut to it."""
    start_wall, planned_wall = time.monotonic(), replanner.planning_wall_s
    if deadline is not None:
        replanner.deadline = deadline
    expected: State = adapter.initial()
    first = replanner.initial_plan(expected)
    planning = first.time_s
    replans: Counter[str] = Counter({alt: 0 for alt in ALTERNATIVES})

    def report(success: bool, reason: str, travel: float, executed: list[Action],
               lines: list[StepLine], decisions: list[Decision], final: State,
               initial_mm: float) -> EpisodeReport:
        orig = [str(a) for a in first.plan]
        done = [str(a) for a in executed]
        changes = edit_distance(orig, done)
        longest = max(len(orig), len(done), 1)
        # A simulated world can judge the goal on the true poses, not on what vision saw.
        judge = getattr(world, "goal_reached", None)
        matches = bool(judge()) if callable(judge) else adapter.goal_reached(final)
        return EpisodeReport(
            success and matches, len(executed), travel, planning,
            sum(d.decision_wall_s for d in decisions),
            dict(replans), matches, orig, done, changes,
            1.0 - changes / longest, initial_mm, lines, decisions, reason,
            time.monotonic() - start_wall, replanner.planning_wall_s - planned_wall, final)

    if not first.solved:
        return report(False, f"no initial plan: {first.message or first.status}", 0.0, [], [],
                      [], world.observe(), 0.0)
    plan = list(first.plan)
    states, initial_mm = adapter.run(expected, plan)
    if store:
        replanner.store(states, plan, "planned")
    limit = max_steps if max_steps is not None else 10 * len(plan) + 100
    travel = 0.0
    executed: list[Action] = []
    walked: list[State] = [world.observe()]  # observed states, before each executed step
    clean_from = 0  # executed[clean_from:] ran with no discrepancy
    lines: list[StepLine] = []
    decisions: list[Decision] = []
    i, step, dm = 0, 0, 0.0
    observed = walked[0]
    while True:
        if i >= len(plan):
            if adapter.goal_reached(observed):
                break
            # The plan ran out off the goal (a step failed unseen): replan from what is seen.
            d = replanner.decide(observed, expected, [], max(dm, 1e-9), step)
            planning += d.spent_s
            if not d.ok:
                return report(False, f"stuck off the goal: {d.why}", travel, executed, lines,
                              decisions, observed, initial_mm)
            decisions.append(d)
            replans[d.alternative or ""] += 1
            plan, i, expected, clean_from = d.plan, 0, observed, len(executed)
            continue
        if step >= limit:
            return report(False, f"step limit {limit} reached", travel, executed, lines,
                          decisions, observed, initial_mm)
        if deadline is not None and time.monotonic() >= deadline:
            return report(False, f"time limit reached after {step} steps", travel, executed,
                          lines, decisions, observed, initial_mm)
        action = plan[i]
        events = world.disturb(step, action)
        rep = world.execute(step, action)
        travel += rep.travel_mm
        try:
            expected = adapter.apply(expected, action)
        except ActionError as e:  # cannot happen with checked plans; say so if it does
            return report(False, f"plan step {action} inapplicable in the model: {e}", travel,
                          executed, lines, decisions, observed, initial_mm)
        observed = world.observe()
        executed.append(action)
        walked.append(observed)
        i += 1
        step += 1
        dm = adapter.dm(expected, observed)
        line = StepLine(step, str(action), events, rep.ok, rep.travel_mm, dm,
                        message=rep.message, remaining=len(plan) - i, contacts=rep.contacts)
        if dm > 0:
            d = replanner.decide(observed, expected, plan[i:], dm, step)
            planning += d.spent_s
            line.why, line.decision_wall_s, line.planning_s = d.why, d.decision_wall_s, d.spent_s
            line.choice = d
            if not d.ok:
                lines.append(line)
                if monitor:
                    monitor(line)
                return report(False, f"no plan after a discrepancy: {d.why}", travel,
                              executed, lines, decisions, observed, initial_mm)
            decisions.append(d)
            line.decision = d.alternative
            replans[d.alternative or ""] += 1
            plan, i, expected, clean_from = d.plan, 0, observed, len(executed)
            line.remaining = len(plan)
            if store and d.alternative != "planbase":
                replanner.store(adapter.run(observed, plan)[0], plan, "planned")
        lines.append(line)
        if monitor:
            monitor(line)
    rep_ok = report(True, "goal reached", travel, executed, lines, decisions, observed,
                    initial_mm)
    if store:
        tail = executed[clean_from:]
        replanner.store(walked[clean_from:], tail, "executed")
    return rep_ok
