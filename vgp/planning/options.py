"""The options of a planning call: one frozen value that every entry point builds."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from vgp.errors import InputError
from vgp.rules.ast import RuleSet

PLANNERS = ("gps", "fd", "fd-opt")
# gps searches: dfs (backtracking in the rules' order), gbfs (greedy best-first), lifted
# (rule-guided means-ends without grounding), rollout (the pilot method) and beam over the
# lifted descent's choices; None lets vgp choose.
STRATEGIES = ("dfs", "gbfs", "lifted", "rollout", "beam")
# On the lifted descent (a rule engine's choices, no grounding): the strategies above that
# search with a width (k for rollout, W for beam).
WIDE = ("rollout", "beam")
# Who checks a plan: vgp's replay of every action on the task (the default, differentially
# tested against unified-planning's validator) or unified-planning's validator itself.
VALIDATORS = ("vgp", "up")

RulesChoice = Path | RuleSet | Literal["default"] | None


@dataclass(frozen=True)
class PlanOptions:
    """How to plan.

    ``rules``: a rule file, rules already loaded, ``"default"`` (the domain's own ``.rules``
    file beside it, if any) or None (no rules). ``time_limit`` [s] bounds the whole call
    (None: no limit). ``anytime`` keeps improving the plan the same options without it give,
    until the time limit or ``anytime_budget`` (rewrites on the ground engine, expansions on
    the lifted one: a result that does not depend on the machine's load). ``validate``: check
    the plan, by ``validator`` (``"vgp"``: the task-level replay; ``"up"``:
    unified-planning's validator where its estimate fits in the time left). ``rollout_k``:
    the children a pilot step completes; ``beam_width``: the states a beam keeps per depth
    (both widened by an anytime run). ``bound``: report ``lower_bound`` and ``gap`` where a
    bound is known (h-max costs a few milliseconds on an 8x8 board: the replanner, which
    decides in tens, does not ask)."""

    planner: str = "gps"
    strategy: str | None = None
    rules: RulesChoice = "default"
    time_limit: float | None = 60.0
    anytime: bool = False
    anytime_budget: int | None = None
    seed: int = 0
    validate: bool = True
    trace: bool = False
    validator: str = "vgp"
    rollout_k: int = 3
    beam_width: int = 10
    bound: bool = True
    # Told each better cost an anytime run finds on the ground engine (progress lines).
    on_better: Callable[[float], None] | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        if self.planner not in PLANNERS:
            raise InputError(f"unknown planner {self.planner!r} (known: {', '.join(PLANNERS)})")
        if self.strategy is not None and self.strategy not in STRATEGIES:
            raise InputError(f"unknown strategy {self.strategy!r} "
                             f"(known: {', '.join(STRATEGIES)})")
        if self.validator not in VALIDATORS:
            raise InputError(f"unknown validator {self.validator!r} "
                             f"(known: {', '.join(VALIDATORS)})")
        if self.time_limit is not None and not self.time_limit > 0:
            raise InputError(f"the time limit must be positive, not {self.time_limit}")
        if self.rollout_k < 1 or self.beam_width < 1:
            raise InputError(f"the rollout's k and the beam's width must be at least 1, not "
                             f"{self.rollout_k} and {self.beam_width}")
        if self.planner != "gps" and self.strategy is not None:
            raise InputError(f"--strategy {self.strategy} is a gps search: not with "
                             f"--planner {self.planner}")
        if self.anytime_budget is not None and self.anytime_budget < 1:
            raise InputError(f"the anytime budget must be at least 1, not {self.anytime_budget}")

    @property
    def improving(self) -> bool:
        """An anytime run: asked for, or implied by a budget."""
        return self.anytime or self.anytime_budget is not None
