"""Lifted means-ends planning guided by control rules, for tasks too large to ground.

:func:`plan_lifted` plans by the rules' descent (:mod:`vgp.rules.lifted.descent`),
:func:`plan_lifted_anytime` improves on it by branch and bound over the rules' choices
(:mod:`vgp.rules.lifted.search`); both replay their plans on the task."""

from vgp.rules.lifted.descent import LiftedPlanner, LiftedResult, plan_lifted
from vgp.rules.lifted.search import plan_lifted_anytime
from vgp.rules.lifted.state import LiftedState

__all__ = ["LiftedPlanner", "LiftedResult", "LiftedState", "plan_lifted", "plan_lifted_anytime"]
