"""What the replanner learns (paper §2): the threshold ``thr`` and the cost of each alternative.

The cost policies are compared by
---------------------------------
``total cost = travel_mm + TIME_WEIGHT_MM_PER_S * planning_s``: arm travel, plus planning time
(modelled from the planner's counts, :mod:`vgp.replan.effort`, so a seed gives the same
learned values on any machine) converted at the arm's travel speed — while the planner
thinks, the arm waits, and 200 mm/s is a typical Cartesian speed for the pick-and-place
motions of :mod:`vgp.exec` (a second of planning costs as much as 20 cm of travel).
``--time-weight`` changes it.

The cost of an alternative (the paper's ``alter1_cost``, ``alter2_cost``)
-----------------------------------------------------------------------
A decision after a discrepancy ``dm`` costs ``extra + TIME_WEIGHT * planning_s``, where
``extra`` is the travel of the new remaining plan minus the travel the old plan had left from
the expected state (what the disturbance costs under that alternative; it can be negative when
a replan finds a shorter way). Per alternative, two least-squares lines in ``dm`` are learned
from every time it was worked out, chosen or not: ``extra(dm)`` and ``planning_s(dm)``
(``extra`` is the planned travel: exact in the symbolic world, the arm's intent in
simulation). Their sufficient statistics persist in the plan base, so the estimates survive
across runs.

The threshold
-------------
``thr`` starts at a seeded random value (paper: "assigned randomly at startup") and after each
episode moves half way towards a target learned from the outcomes:

- ``paper`` policy (rule ``crossing``): the ``dm`` where the learned cost lines of repair and
  replan cross — below it repairing is estimated cheaper, above it replanning. The policy
  repairs below ``thr`` and replans above it, and tries each alternative until it has
  ``MIN_SAMPLES`` decisions so that neither line starves because of an unlucky start.
- ``learned`` policy (rule ``wins``): a quarter above the largest ``dm`` at which a planned
  repair turned out the cheapest alternative (0 when many repairs never won). The policy plans
  a repair only below ``thr`` (and, with a small probability, above it to keep learning), and
  plans any alternative only when :meth:`Learner.worth_planning` says its expected saving
  exceeds its planning cost. Measured on mixed pieces, repairs win at every ``dm`` now and
  then (7 % of the decisions, ``dm`` 1 to 7), so a bound that admits them beats a crossing
  point of averages, which says "never".

Each learning policy keeps its own values: names ``DOMAIN.*`` for ``learned``,
``paper.DOMAIN.*`` for ``paper``.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, fields
from typing import Protocol

TIME_WEIGHT_MM_PER_S = 200.0
ALTERNATIVES = ("planbase", "repair", "replan")
MIN_SAMPLES = 3
THR_START = (0.5, 6.0)  # range of the random initial threshold [dm units]
THR_RATE = 0.5  # fraction of the way to the crossing point per update


def _phi(z: float) -> float:
    """Standard normal distribution function."""
    return 0.5 * (1.0 + math.erf(z / math.sqrt(2)))


def total_cost(travel_mm: float, planning_s: float,
               weight: float = TIME_WEIGHT_MM_PER_S) -> float:
    return travel_mm + weight * planning_s


class ParamStore(Protocol):
    def get_param(self, name: str, default: float | None = None) -> float | None: ...

    def set_param(self, name: str, value: float, episode: int | None = None,
                  note: str = "") -> None: ...


@dataclass
class Line:
    """``y = a + b x`` by least squares from running sums; a small ridge keeps one sample or
    one ``x`` value from giving a wild slope."""

    n: float = 0.0
    sx: float = 0.0
    sy: float = 0.0
    sxx: float = 0.0
    sxy: float = 0.0
    syy: float = 0.0

    RIDGE = 1.0

    def add(self, x: float, y: float) -> None:
        self.n += 1
        self.sx += x
        self.sy += y
        self.sxx += x * x
        self.sxy += x * y
        self.syy += y * y

    def sd(self) -> float:
        """Standard deviation of the residuals about the line (inf below three samples)."""
        if self.n < 3:
            return math.inf
        a, b = self.coef()
        # sum (y - a - b x)^2 expanded in the running sums
        rss = (self.syy - 2 * a * self.sy - 2 * b * self.sxy + self.n * a * a
               + 2 * a * b * self.sx + b * b * self.sxx)
        return math.sqrt(max(rss, 0.0) / (self.n - 2))

    def coef(self) -> tuple[float, float]:
        if self.n == 0:
            return 0.0, 0.0
        mx, my = self.sx / self.n, self.sy / self.n
        var = self.sxx - self.n * mx * mx
        cov = self.sxy - self.n * mx * my
        b = cov / (var + self.RIDGE)
        return my - b * mx, b

    def predict(self, x: float) -> float:
        a, b = self.coef()
        return a + b * x


@dataclass
class Learner:
    """The threshold and the per-alternative cost lines of one domain."""

    domain: str
    thr: float
    time_weight: float = TIME_WEIGHT_MM_PER_S
    prefix: str = ""  # of the stored names: one learner per policy that learns
    rule: str = "crossing"  # how thr is learned: "crossing" (paper) or "wins" (learned)
    episodes: int = 0
    max_dm: float = 0.0
    repair_win_dm: float = 0.0  # largest dm at which a planned repair was the cheapest

    def __post_init__(self) -> None:
        self.extra = {alt: Line() for alt in ALTERNATIVES}
        self.time = {alt: Line() for alt in ALTERNATIVES}
        self._saved: dict[str, float] = {}

    @staticmethod
    def fresh(domain: str, seed: int, time_weight: float = TIME_WEIGHT_MM_PER_S,
              prefix: str = "", rule: str = "crossing") -> Learner:
        thr = random.Random(f"vgp-thr:{domain}:{seed}").uniform(*THR_START)
        return Learner(domain, thr, time_weight, prefix, rule)

    # ---- estimates and data

    def samples(self, alt: str) -> int:
        return int(self.extra[alt].n)

    def estimate(self, alt: str, dm: float) -> float | None:
        """Estimated cost of ``alt`` at ``dm`` (None before any data on it)."""
        if self.samples(alt) == 0:
            return None
        t = max(0.0, self.time[alt].predict(dm))
        return self.extra[alt].predict(dm) + self.time_weight * t

    def worth_planning(self, alt: str, dm: float, best: float) -> bool:
        """Whether working out ``alt`` is expected to pay when a candidate costing ``best``
        is in hand: the expected saving ``E[max(0, best - C)]`` over its learned cost
        distribution (normal about the line) must exceed its planning cost. An alternative
        with fewer than ``MIN_SAMPLES`` decisions is always worked out."""
        if self.samples(alt) < MIN_SAMPLES:
            return True
        mu = self.extra[alt].predict(dm)
        sd = self.extra[alt].sd()
        plan_cost = self.time_weight * max(0.0, self.time[alt].predict(dm))
        if not math.isfinite(sd) or sd <= 0:
            return mu + plan_cost < best
        z = (best - mu) / sd
        gain = (best - mu) * _phi(z) + sd * math.exp(-z * z / 2) / math.sqrt(2 * math.pi)
        return gain > plan_cost

    def observe(self, alt: str, dm: float, extra_mm: float, planning_s: float) -> None:
        self.extra[alt].add(dm, extra_mm)
        self.time[alt].add(dm, planning_s)
        self.max_dm = max(self.max_dm, dm)

    def crossing(self) -> float | None:
        """The ``dm`` where the repair and replan cost lines cross, clipped to what was seen;
        None until both have data."""
        if self.samples("repair") < 2 or self.samples("replan") < 2:
            return None
        w = self.time_weight
        ar, br = self.extra["repair"].coef()
        ap, bp = self.extra["replan"].coef()
        tr, ur = self.time["repair"].coef()
        tp, up = self.time["replan"].coef()
        a = (ar + w * tr) - (ap + w * tp)  # repair minus replan at dm = 0
        b = (br + w * ur) - (bp + w * up)
        top = max(self.max_dm, 1.0) * 1.5
        if b > 1e-9:
            return min(top, max(0.0, -a / b))
        # Repair does not grow costlier with dm: one side wins everywhere seen.
        return top if a + b * self.max_dm < 0 else 0.0

    def note_repair_win(self, dm: float) -> None:
        self.repair_win_dm = max(self.repair_win_dm, dm)

    def win_bound(self) -> float | None:
        """A quarter above the largest ``dm`` at which a planned repair beat the other
        alternatives; 0 once repairs have been planned often enough and never won."""
        if self.repair_win_dm > 0:
            return 1.25 * self.repair_win_dm
        return 0.0 if self.samples("repair") >= 4 * MIN_SAMPLES else None

    def end_episode(self) -> float:
        """Move ``thr`` towards its target (:attr:`rule`); returns the new value."""
        self.episodes += 1
        target = self.crossing() if self.rule == "crossing" else self.win_bound()
        if target is not None:
            self.thr += THR_RATE * (target - self.thr)
        return self.thr

    # ---- persistence

    def _values(self) -> dict[str, float]:
        p = f"{self.prefix}{self.domain}."
        out = {p + "thr": self.thr, p + "episodes": float(self.episodes),
               p + "max_dm": self.max_dm, p + "repair_win_dm": self.repair_win_dm}
        for alt in ALTERNATIVES:
            for kind, lines in (("extra", self.extra), ("time", self.time)):
                for f in fields(Line):
                    out[f"{p}{alt}.{kind}.{f.name}"] = float(getattr(lines[alt], f.name))
        return out

    @staticmethod
    def load(store: ParamStore, domain: str, seed: int,
             time_weight: float = TIME_WEIGHT_MM_PER_S, prefix: str = "",
             rule: str = "crossing") -> Learner:
        """The learner persisted in ``store``, or a fresh one with a seeded random ``thr``."""
        learner = Learner.fresh(domain, seed, time_weight, prefix, rule)
        p = f"{prefix}{domain}."
        thr = store.get_param(p + "thr")
        if thr is None:
            return learner
        learner.thr = thr
        learner.episodes = int(store.get_param(p + "episodes", 0.0) or 0)
        for name in ("max_dm", "repair_win_dm"):
            setattr(learner, name, store.get_param(p + name, 0.0) or 0.0)
        for alt in ALTERNATIVES:
            for kind, lines in (("extra", learner.extra), ("time", learner.time)):
                for f in fields(Line):
                    value = store.get_param(f"{p}{alt}.{kind}.{f.name}", 0.0)
                    setattr(lines[alt], f.name, value or 0.0)
        learner._saved = learner._values()
        return learner

    def save(self, store: ParamStore, episode: int | None = None, note: str = "") -> int:
        """Write the values that changed (each change is kept in the store's history)."""
        changed = 0
        for name, value in self._values().items():
            old = self._saved.get(name)
            if old is None or not math.isclose(old, value, rel_tol=1e-12, abs_tol=1e-12):
                store.set_param(name, value, episode, note)
                changed += 1
        self._saved = self._values()
        return changed

    def summary(self) -> dict[str, object]:
        out: dict[str, object] = {"thr": round(self.thr, 4), "episodes": self.episodes}
        for alt in ALTERNATIVES:
            a, b = self.extra[alt].coef()
            ta, tb = self.time[alt].coef()
            out[alt] = {"samples": self.samples(alt), "extra_mm": [round(a, 2), round(b, 2)],
                        "planning_s": [round(ta, 4), round(tb, 4)]}
        return out
