"""The planning path: inputs, options, the engine choice, validation — one :func:`plan` that
every entry point calls (see :mod:`vgp.planning.plan` for the engine choice)."""

from vgp.planning.inputs import (
    Problem,
    Scenario,
    domain_file,
    load,
    load_scenario,
    load_scenario_problem,
    task_from_data,
)
from vgp.planning.options import PLANNERS, STRATEGIES, PlanOptions
from vgp.planning.outcome import Outcome, Status
from vgp.planning.plan import default_session, plan
from vgp.planning.session import PlanningSession
from vgp.planning.validate import Verdict, validate

__all__ = [
    "PLANNERS", "STRATEGIES", "Outcome", "PlanOptions", "PlanningSession", "Problem", "Scenario",
    "Status", "Verdict", "default_session", "domain_file", "load", "load_scenario",
    "load_scenario_problem", "plan", "task_from_data", "validate",
]
