"""The replanner (paper §2): on a discrepancy, choose among three alternatives.

In the paper's priority:

1. **plan base** — a stored state that matches the observed one: exactly (its stored plan is
   taken as it is) or within ``max_distance`` (a short plan bridges to it first);
2. **repair** — when ``0 < dm < thr``: plan from the observed state back to the expected one,
   then resume the rest of the old plan;
3. **replan** — otherwise: plan from the observed state to the goal.

Policies choose among them:

- ``replan``, ``repair``: always that alternative (repair falls back to replanning when no
  repair exists);
- ``paper``: the paper's rule as written — the plan base when its known cost is not above the
  learned estimates of the others, else repair when ``dm < thr`` and replan otherwise, ``thr``
  learned (:mod:`vgp.replan.learning`);
- ``learned``: the same alternatives in the same priority, worked out one after the other
  while the learned cost lines say that planning the next is expected to pay (the repair only
  below ``thr``); the cheapest found is executed (see :meth:`Replanner._learned` for why);
- ``oracle``: every alternative worked out and the cheapest taken in hindsight — symbolically
  each new plan's remaining travel is exact, so this is the best choice at that decision (it
  does not foresee later disturbances); only the chosen alternative's planning time is
  charged.

Every candidate plan is replayed on the observed state and must end at the goal before it is
taken: the plan base may hold plans for states that only look alike.
"""

from __future__ import annotations

import math
import random
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from vgp.model.plan import Action, parse_action
from vgp.planning.budget import cut_to
from vgp.replan.domain import ActionError, Adapter, PlanResult
from vgp.replan.effort import QUERY_S
from vgp.replan.learning import MIN_SAMPLES, TIME_WEIGHT_MM_PER_S, Learner, total_cost
from vgp.replan.world import State

if TYPE_CHECKING:
    from vgp.replan.planbase import PlanBase

POLICIES = ("replan", "repair", "paper", "learned", "oracle")
EXPLORE = 0.1  # learned: chance of planning a repair above thr
REPAIR_TIME_LIMIT_S = 2.0  # planner time for a repair or a bridge to a stored state
# learned: no further alternative planned past this much modelled planning time (issue 6's
# 50 ms, counted in vgp.replan.effort's machine-independent model, not on the clock)
DECISION_BUDGET_S = 0.05
ALTERNATIVES = ("planbase", "repair", "replan")


@dataclass
class Candidate:
    """One alternative worked out: its full remaining plan and what it costs."""

    alternative: str
    plan: list[Action]
    travel_mm: float  # of the whole new remaining plan, from the observed state
    planning_s: float
    note: str = ""


@dataclass
class Decision:
    """What the replanner chose, and why (one line of monitoring output)."""

    alternative: str | None  # None: no alternative gave a plan
    plan: list[Action]
    why: str
    dm: float
    est_costs: dict[str, float | None] = field(default_factory=dict)  # learned estimates
    travel_mm: float = 0.0  # planned remaining travel of the new plan
    extra_mm: float = 0.0  # that, minus what the old plan had left
    planning_s: float = 0.0  # modelled planner time of the chosen alternative
    decision_wall_s: float = 0.0  # measured time of the whole decision, for reports only
    spent_s: float = 0.0  # modelled planner time charged: every call made (oracle: the chosen)
    considered: dict[str, float] = field(default_factory=dict)  # planned: alt -> total cost
    spent_wall_s: float = 0.0  # every planner call of the decision on the clock, for reports

    @property
    def ok(self) -> bool:
        return self.alternative is not None

    def cost(self, weight: float = TIME_WEIGHT_MM_PER_S) -> float:
        return total_cost(self.extra_mm, self.planning_s, weight)


class Replanner:
    """Plans, and replans after discrepancies, for one adapter under one policy."""

    def __init__(
        self, adapter: Adapter, policy: str = "learned", base: PlanBase | None = None,
        learner: Learner | None = None, *, time_limit: float | None = 10.0,
        time_weight: float = TIME_WEIGHT_MM_PER_S, namespace: str = "",
        max_distance: float = 4.0, episode: int | None = None, seed: int = 0,
        decision_budget_s: float | None = DECISION_BUDGET_S,
    ) -> None:
        if policy not in POLICIES:
            raise ValueError(f"unknown policy {policy!r} (known: {', '.join(POLICIES)})")
        self.adapter = adapter
        self.policy = policy
        self.base = base
        self.learner = learner
        self.time_limit = time_limit
        # the command's end (time.monotonic()): planner calls are cut to what is left of it
        self.deadline: float | None = None
        self.time_weight = time_weight
        self.problem_key = namespace + adapter.problem_key
        self.max_distance = max_distance
        self.episode = episode
        self.seed = seed
        # The learned policy plans a further alternative only while the decision is expected
        # to stay within this (modelled planning so far + that alternative's last); None: no
        # cap. Modelled, not clocked (vgp.replan.effort): the same decisions on any machine.
        self.decision_budget_s = decision_budget_s
        self._last_plan_s: dict[str, float] = {}
        self.planning_s = 0.0  # every planner call, chosen or not (modelled)
        self.planning_wall_s = 0.0  # the same calls on the clock, for reports only
        self._decisions = 0
        self._computed: list[Candidate] | None = None  # alternatives the last decision planned

    @property
    def uses_planbase(self) -> bool:
        return self.base is not None and self.policy in ("paper", "learned", "oracle")

    def _plan(self, state: State, target: State | None) -> PlanResult:
        limit = self.time_limit
        if target is not None and limit is not None:
            # A repair or a bridge is meant to be short; a long search for one does not pay.
            limit = min(limit, REPAIR_TIME_LIMIT_S)
        limit = cut_to(limit, self.deadline)
        res = self.adapter.plan(state, target, limit)
        self.planning_s += res.time_s
        self.planning_wall_s += res.wall_s
        return res

    def initial_plan(self, state: State) -> PlanResult:
        """The plan base's plan for this start when it has one that reaches the goal (the
        policies that read the base), else a new plan."""
        if self.base is not None and self.uses_planbase:
            start = time.monotonic()
            hit = self.base.lookup(self.adapter.domain, self.problem_key, self.adapter.key(state))
            if hit is not None and hit.plan:
                plan = [parse_action(a) for a in hit.plan]
                travel = self.adapter.reaches_goal(state, plan)
                if travel is not None:
                    wall = time.monotonic() - start
                    self.planning_s += QUERY_S
                    self.planning_wall_s += wall
                    return PlanResult("solved", plan, travel, QUERY_S, wall_s=wall,
                                      message=f"from the plan base ({hit.quality})")
        return self._plan(state, None)

    def improve(self, state: State, time_s: float) -> bool:
        """Between episodes (untimed, as a robot between jobs): improve the plan from
        ``state`` by anytime search for ``time_s`` and file its path as ``improved``, once per
        state; the plan base then hands it out (paper: stored states "known to be on the path
        of an optimal plan"). The base keeps, per state, the cheaper of the stored plan and
        this one. True when a path was filed."""
        if self.base is None or not self.uses_planbase or time_s <= 0:
            return False
        if self.deadline is not None and time.monotonic() + time_s > self.deadline:
            return False  # it would not fit in what is left of the command's limit
        res = self.adapter.plan(state, None, time_s, anytime=True)
        if not res.solved or self.adapter.reaches_goal(state, res.plan) is None:
            return False
        return self.store(self.adapter.run(state, res.plan)[0], res.plan, "improved") > 0

    # ---- the alternatives

    def _checked(self, alt: str, state: State, plan: list[Action], planning_s: float,
                 note: str) -> Candidate | None:
        travel = self.adapter.reaches_goal(state, plan)
        return None if travel is None else Candidate(alt, plan, travel, planning_s, note)

    def _replan(self, observed: State) -> Candidate | None:
        res = self._plan(observed, None)
        if not res.solved:
            return None
        return self._checked("replan", observed, res.plan, res.time_s, "new plan to the goal")

    def _still_valid(self, observed: State, rest: Sequence[Action]) -> Candidate | None:
        """The old plan's rest as it is, when it still reaches the goal from the observed
        state (the difference does not matter to it: a container with no task moved, say) —
        the empty repair, found by replaying, no planning (nothing charged)."""
        travel = self.adapter.reaches_goal(observed, rest) if rest else None
        if travel is None:
            return None
        return Candidate("repair", list(rest), travel, 0.0,
                         "the old plan still reaches the goal from here")

    def _repair(self, observed: State, expected: State, rest: Sequence[Action]
                ) -> Candidate | None:
        same = self._still_valid(observed, rest)
        if same is not None:
            return same
        res = self._plan(observed, expected)
        if not res.solved:
            return None
        plan = self.adapter.join(res.plan, rest)
        return self._checked("repair", observed, plan, res.time_s,
                             f"{len(res.plan)} steps back to the expected state")

    def _planbase(self, observed: State, expected: State, near: bool = True
                  ) -> Candidate | None:
        """An exact match, else (``near``) a stored state within ``max_distance`` bridged to
        by a short plan."""
        base = self.base
        if base is None or not self.uses_planbase:
            return None
        ad, domain = self.adapter, self.adapter.domain
        key = ad.key(observed)
        hit = base.lookup(domain, self.problem_key, key)
        spent = QUERY_S  # modelled: the queries and the bridges' planning
        if hit is not None:
            found = self._checked("planbase", observed, [parse_action(a) for a in hit.plan],
                                  spent, "stored state matches exactly")
            if found is not None:
                return found
        if not near:
            return None
        skip = {key, ad.key(expected)}  # bridging to the expected state is the repair
        similar = base.nearest(domain, self.problem_key, key, ad.key_distance,
                               self.max_distance, limit=4,
                               candidates=64 if domain == "mixed_pieces" else None)
        spent += QUERY_S
        for stored in [s for s in similar if s.state_key not in skip][:2]:
            target = ad.decode(stored.state_key)
            res = self._plan(observed, target)
            spent += res.time_s
            if not res.solved:
                continue
            plan = ad.join(res.plan, [parse_action(a) for a in stored.plan])
            found = self._checked(
                "planbase", observed, plan, spent,
                f"stored state {stored.distance:g} away, bridged in {len(res.plan)} steps")
            if found is not None:
                return found
        return None

    # ---- the decision

    def decide(self, observed: State, expected: State, rest: Sequence[Action], dm: float,
               step: int | None = None) -> Decision:
        """Choose an alternative for the discrepancy between ``expected`` and ``observed``;
        ``rest`` is what the old plan had left from ``expected``."""
        start, planned_before, wall_before = time.monotonic(), self.planning_s, \
            self.planning_wall_s
        self._computed = None
        try:
            _, rest_mm = self.adapter.run(expected, rest)
        except ActionError:
            rest_mm = 0.0
        est = {alt: (self.learner.estimate(alt, dm) if self.learner else None)
               for alt in ALTERNATIVES}
        chosen, why, considered = self._choose(observed, expected, rest, rest_mm, dm, est)
        if chosen is None:
            self._decisions += 1
            return Decision(None, [], why, dm, est, decision_wall_s=time.monotonic() - start)
        spent = chosen.planning_s if self.policy == "oracle" else \
            self.planning_s - planned_before
        d = Decision(chosen.alternative, chosen.plan, f"{why}: {chosen.note}", dm, est,
                     chosen.travel_mm, chosen.travel_mm - rest_mm, chosen.planning_s,
                     time.monotonic() - start, spent, considered,
                     self.planning_wall_s - wall_before)
        self._record(d, step, rest_mm)
        return d

    def _choose(self, observed: State, expected: State, rest: Sequence[Action],
                rest_mm: float, dm: float, est: dict[str, float | None]
                ) -> tuple[Candidate | None, str, dict[str, float]]:
        w = self.time_weight
        if self.policy == "replan":
            return self._replan(observed), "policy replan", {}
        if self.policy == "repair":
            c = self._repair(observed, expected, rest)
            if c is not None:
                return c, "policy repair", {}
            return self._replan(observed), "policy repair, no repair found: replan", {}
        if self.policy == "oracle":
            cands = [c for c in (self._planbase(observed, expected),
                                 self._repair(observed, expected, rest),
                                 self._replan(observed)) if c is not None]
            if not cands:
                return None, "oracle: no alternative has a plan", {}
        # Hindsight: the cheapest in travel plus its own planning time.
            costs = {c.alternative: total_cost(c.travel_mm, c.planning_s, w) for c in cands}
            best = min(cands, key=lambda c: costs[c.alternative])
            text = ", ".join(f"{a} {v:.0f}" for a, v in costs.items())
            return best, f"oracle ({text})", costs
        if self.policy == "paper":
            return self._paper(observed, expected, rest, rest_mm, dm, est)
        return self._learned(observed, expected, rest, rest_mm, dm)

    def _paper(self, observed: State, expected: State, rest: Sequence[Action], rest_mm: float,
               dm: float, est: dict[str, float | None]
               ) -> tuple[Candidate | None, str, dict[str, float]]:
        """The paper's rule as written: the plan base first (when its known cost is not above
        the others' estimates), else repair below ``thr`` and replan above it."""
        w = self.time_weight
        others = [v for a, v in est.items() if a != "planbase" and v is not None]
        pb = self._planbase(observed, expected)
        if pb is not None:
            pb_cost = total_cost(pb.travel_mm - rest_mm, pb.planning_s, w)
            if not others or pb_cost <= min(others):
                return pb, "plan base", {}
        learner = self.learner
        if learner is not None and learner.samples("repair") < MIN_SAMPLES:
            alt, why = "repair", f"exploring repair ({learner.samples('repair')} samples)"
        elif learner is not None and learner.samples("replan") < MIN_SAMPLES:
            alt, why = "replan", f"exploring replan ({learner.samples('replan')} samples)"
        else:
            thr = learner.thr if learner is not None else 0.0
            alt = "repair" if dm < thr else "replan"
            why = f"dm {dm:.2f} {'<' if alt == 'repair' else '>='} thr {thr:.2f}"
        if alt == "repair":
            c = self._repair(observed, expected, rest)
            if c is not None:
                return c, why, {}
            why += ", no repair found"
        return self._replan(observed), why, {}

    def _learned(self, observed: State, expected: State, rest: Sequence[Action],
                 rest_mm: float, dm: float
                 ) -> tuple[Candidate | None, str, dict[str, float]]:
        """The alternatives worked out one after the other and the cheapest executed: an exact
        plan-base match (free), a new plan (the usual winner), a bridge to a similar stored
        state, the repair (only while ``dm < thr``, or with probability ``EXPLORE`` above it,
        so that ``thr`` can grow). Before each plan the learned cost lines decide whether it
        is expected to pay against the best candidate in hand
        (:meth:`~vgp.replan.learning.Learner.worth_planning`): where planning takes
        milliseconds and plans differ by hundreds of millimetres it always is; where planning
        is slow, a good candidate in hand ends the search. The decision budget counts modelled
        planning time (:mod:`vgp.replan.effort`), so the same alternatives are planned on any
        machine."""
        planned_before = self.planning_s
        w = self.time_weight
        learner = self.learner
        thr = learner.thr if learner is not None else math.inf
        rng = random.Random(f"vgp-explore:{self.seed}:{self.episode}:{self._decisions}")
        budget = self.decision_budget_s
        late: list[str] = []
        explore = dm >= thr and rng.random() < EXPLORE
        cands: list[Candidate] = []
        skipped: list[str] = []

        def best() -> float:
            return min((total_cost(c.travel_mm - rest_mm, c.planning_s, w) for c in cands),
                       default=math.inf)

        # Free first: an exact plan-base match, the old plan if it still works.
        exact = self._planbase(observed, expected, near=False)
        same = self._still_valid(observed, rest)
        cands += [c for c in (exact, same) if c is not None]
        # The usual winner first, then what may beat it: a bridge to a similar stored state,
        # the repair.
        for alt in ("replan", "planbase", "repair"):
            if alt == "planbase" and exact is not None:
                continue
            if alt == "repair" and (same is not None or not (dm < thr or explore)):
                continue
            if cands and learner is not None and not learner.worth_planning(alt, dm, best()):
                skipped.append(alt)
                continue
            if cands and budget is not None and (self.planning_s - planned_before
                                                 + self._last_plan_s.get(alt, 0.0) > budget):
                late.append(alt)
                continue
            if alt == "replan":
                c = self._replan(observed)
            elif alt == "planbase":
                c = self._planbase(observed, expected)
            else:
                c = self._repair(observed, expected, rest)
            if c is not None:
                cands.append(c)
                self._last_plan_s[alt] = c.planning_s
        if not cands and "replan" in skipped:
            c = self._replan(observed)
            cands += [c] if c is not None else []
        if not cands:
            return None, f"dm {dm:.2f}: no alternative has a plan", {}
        costs = {c.alternative: total_cost(c.travel_mm, c.planning_s, w) for c in cands}
        chosen = min(cands, key=lambda c: costs[c.alternative])
        rule = "<" if dm < thr else (">= (exploring)" if explore else ">=")
        text = ", ".join(f"{a} {v:.0f}" for a, v in costs.items())
        text += "".join(f", {a} not worth planning" for a in skipped)
        text += "".join(f", {a} over the decision budget" for a in late)
        self._computed = cands
        return chosen, f"dm {dm:.2f} {rule} thr {thr:.2f} ({text})", costs

    def _record(self, d: Decision, step: int | None, rest_mm: float) -> None:
        self._decisions += 1
        if self.learner is not None and self.policy in ("learned", "paper") and d.alternative:
            # Every alternative worked out is a sample of its cost, chosen or not.
            seen = self._computed or []
            if not any(c.alternative == d.alternative for c in seen):
                seen = [*seen, Candidate(d.alternative, d.plan, d.travel_mm, d.planning_s)]
            for c in seen:
                self.learner.observe(c.alternative, d.dm, c.travel_mm - rest_mm, c.planning_s)
            if d.alternative == "repair" and len(seen) > 1:
                self.learner.note_repair_win(d.dm)
        self._computed = None
        if self.base is not None and d.alternative:
            e = d.est_costs.get(d.alternative)
            self.base.record_outcome(
                episode=self.episode, step=step, domain=self.adapter.domain,
                problem_key=self.problem_key, policy=self.policy, dm=float(d.dm),
                alternative=d.alternative, est_cost=None if e is None else float(e),
                actual_cost=float(d.cost(self.time_weight)), travel_mm=float(d.travel_mm),
                planning_s=float(d.planning_s))

    # ---- the plan base

    def store(self, states: Sequence[State], plan: Sequence[Action], quality: str) -> int:
        """File the path ``plan`` walks from ``states[0]`` (``states`` along it): each state
        with its remaining plan and travel. Only the policies that read the base write it."""
        if self.base is None or not self.uses_planbase or not plan:
            return 0
        travel = [self.adapter.travel_mm(s, a) for s, a in zip(states, plan, strict=False)]
        rows, left = [], sum(travel)
        for i, s in enumerate(states[: len(plan)]):
            rows.append((self.adapter.key(s), [str(a) for a in plan[i:]], max(0.0, left)))
            left -= travel[i]
        written: int = self.base.store_path(self.adapter.domain, self.problem_key, rows,
                                            quality)
        return written
