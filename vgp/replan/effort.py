"""Planning effort in machine-independent units, turned into seconds at fixed rates.

The replanner's decisions and what it learns (the cost lines of :mod:`vgp.replan.learning`,
the learned policy's decision budget) depend on how long planning takes. Measured on the
clock, that depends on the machine and its load, so the same seed gave other learned values
on every run (issue 15: ``vgp experiment --symbolic --seed 4 --episodes 3`` ended at
``thr`` 1.1202 once, 1.1284 the next time). They are therefore charged the *modelled* time
of a planner call, a function of what the planner reports, which is the same on any machine
for the same problem:

    planning_s = CALL_S + DECISION_S[domain] * decisions

``decisions`` is the number of choices the engine made (its ``decisions`` counts: goals,
operators, bindings, summed; the search nodes where it reports none). Answers that need no
search (a repair read off the difference, the old plan replayed) cost nothing; a plan-base
query costs ``QUERY_S``. Wall times are still measured and reported beside the modelled ones
(the ``*_wall_s`` / ``*_wall_ms`` fields of the JSON outputs).

Offline anytime improvement (``--improve S``) is given a budget instead of a clock, so the
plan it files is the same on any machine: ``S * IMPROVE_RATE[domain]`` units (rewrites of the
ground engine's local search on mixed pieces, expansions of the lifted branch and bound on
ports), with ``max(IMPROVE_CLOCK_FACTOR * S, IMPROVE_CLOCK_MIN_S)`` seconds as a safety net
only (:func:`improve_clock`).

Calibration (once, on the 2-core reference machine, 20 Dec 2026)
---------------------------------------------------------------
``bench/effort_rates.py`` runs the experiment of ``vgp experiment --symbolic --seed 4
--episodes 3`` and records every planner call's counts and wall time. Least squares of wall
time on ``1, decisions`` per domain (258 calls: 210 mixed pieces, 48 port) gave 13 ms a call
+ 0.12 ms a decision on mixed pieces (median call 124 decisions, 25 ms) and 0.4 ms a
decision on ports (median 85 decisions, 40 ms; a loose fit, the calls are few and noisy,
its intercept was not positive). One call constant for both, 10 ms, keeps each domain's
median call within 10 % of its measured median.

The anytime rates: one second of clocked improvement reached 8,000-13,000 rewrites on the
experiment's 5x5 boards (after a start-up of about 0.4 s) and 15-24 branch-and-bound
expansions on its ports; a budget of 10,000 rewrites then took 1.2-1.9 s and one of 20
expansions 1.05-1.1 s, hence 6,000 and 20 a second. The constants are those figures rounded;
they are fixed, never re-measured at run time.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

CALL_S = 0.010  # one planner call: building the problem, the grounding cache, the rules
DECISION_S: Mapping[str, float] = {"mixed_pieces": 1.2e-4, "port": 4.0e-4}
DEFAULT_DECISION_S = 2.5e-4  # a domain not calibrated
QUERY_S = 0.001  # one plan-base query (an exact lookup or a similarity search)
IMPROVE_RATE: Mapping[str, int] = {"mixed_pieces": 6_000, "port": 20}  # units a second
DEFAULT_IMPROVE_RATE = 1_000
# The safety clock of a budgeted improvement: generous, since the budget must end it on any
# machine (the first plan alone took 0.7 s on a loaded machine)
IMPROVE_CLOCK_FACTOR = 30.0  # per second asked
IMPROVE_CLOCK_MIN_S = 60.0


def decisions(counts: object, nodes: int | None) -> int:
    """The engine's choices from an outcome's ``decisions`` (a dict of counts, or one count),
    else its search nodes."""
    if isinstance(counts, Mapping):
        return sum(int(v) for v in counts.values() if isinstance(v, int))
    if isinstance(counts, int) and not isinstance(counts, bool):
        return counts
    return int(nodes or 0)


def planning_s(domain: str, choices: int, calls: int = 1) -> float:
    """Modelled seconds of ``calls`` planner calls making ``choices`` decisions in all."""
    return calls * CALL_S + DECISION_S.get(domain, DEFAULT_DECISION_S) * max(0, choices)


def improve_clock(seconds: float) -> float:
    """The safety clock [s] of the improvement standing for ``seconds``."""
    return max(IMPROVE_CLOCK_FACTOR * seconds, IMPROVE_CLOCK_MIN_S)


def improve_budget(domain: str, seconds: float) -> int:
    """The anytime budget (rewrites or expansions) standing for ``seconds`` of improvement."""
    return max(1, math.ceil(seconds * IMPROVE_RATE.get(domain, DEFAULT_IMPROVE_RATE)))
