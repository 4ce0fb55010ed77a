"""What planning calls of one process share: loaded rule files and groundings.

A command plans once; the replanner plans again and again from states of one scenario. Both
go through :func:`vgp.planning.plan`; a session only spares them work that gives the same
answer: a rule file is read and checked once, and a grounding is reused when a new task has
the same objects, static facts and action costs and its initial state lies within the
grounding's reachable facts (relaxed reachability is monotone, so every action reachable from
it is already grounded)."""

from __future__ import annotations

import gc
from pathlib import Path
from typing import TYPE_CHECKING, Any

from vgp.gps.ground import GroundTask, ground, reachable_facts, rebase
from vgp.gps.grounding_size import prefer_lifted
from vgp.gps.task import Task
from vgp.planning.options import RulesChoice
from vgp.rules.ast import RuleSet
from vgp.rules.files import rules_for_domain

if TYPE_CHECKING:  # the rule compiler and the policy load with a rule file (start-up)
    from vgp.rules.policy import RulePolicy


class PlanningSession:
    """Rule files and (with ``cache_groundings``) groundings kept across planning calls."""

    def __init__(self, cache_groundings: bool = False, cache_size: int = 4) -> None:
        self.cache_groundings = cache_groundings
        self.cache_size = cache_size
        self._rules: dict[tuple[Path, Path], RuleSet] = {}
        self._policies: dict[tuple[int, bool], RulePolicy] = {}
        # (objects, static facts) -> groundings with their reachable facts, newest last
        self._groundings: dict[Any, list[tuple[GroundTask, frozenset[int]]]] = {}
        self._too_big: dict[Any, bool] = {}
        self.reused = 0  # groundings reused from the cache
        self.grounded = 0  # groundings made afresh

    def rules_path(self, choice: RulesChoice, domain_path: Path | None) -> Path | None:
        """The rule file a choice names (None for loaded rules or none)."""
        if isinstance(choice, Path):
            return choice
        if choice == "default" and domain_path is not None:
            return rules_for_domain(domain_path)
        return None

    def has_rules(self, path: Path, domain_path: Path | None) -> bool:
        """Whether the rule file ``path`` for that domain is read already."""
        return domain_path is not None and (path.resolve(), domain_path.resolve()) in self._rules

    def rule_set(self, choice: RulesChoice, domain_path: Path | None) -> RuleSet | None:
        if isinstance(choice, RuleSet):
            return choice
        path = self.rules_path(choice, domain_path)
        if path is None:
            return None
        if domain_path is None:
            from vgp.errors import InputError

            raise InputError("control rules need the PDDL domain file they are written for",
                             path)
        key = (path.resolve(), domain_path.resolve())
        if key not in self._rules:
            from vgp.rules.load import load_rules

            self._rules[key] = load_rules(path, domain_path)
        return self._rules[key]

    def policy(self, rules: RuleSet, trace: bool = False) -> RulePolicy:
        """The policy of ``rules``, its compiled rules kept from earlier calls; its firing
        counts and trace start afresh, so that they are this call's own."""
        key = (id(rules), trace)
        got = self._policies.get(key)
        if got is None or got.rules is not rules:
            from vgp.rules.policy import RulePolicy

            got = self._policies[key] = RulePolicy(rules, trace=trace)
        got.firings = dict.fromkeys(got.firings, 0)
        if got.trace is not None:
            got.trace.clear()
        return got

    def prefer_lifted(self, task: Task) -> bool:
        """Whether grounding ``task`` is estimated too large: once per objects and static
        facts while groundings are cached (the replanner asks at every call; the estimate's
        reachability pass is not free)."""
        if not self.cache_groundings:
            return prefer_lifted(task)
        key = _task_key(task)
        if key not in self._too_big:
            if len(self._too_big) >= 8 * self.cache_size:
                self._too_big.pop(next(iter(self._too_big)))
            self._too_big[key] = prefer_lifted(task)
        return self._too_big[key]

    def ground(self, task: Task, deadline: float | None = None) -> GroundTask:
        """``task`` grounded, from the cache when a cached grounding covers it."""
        if not self.cache_groundings:
            return ground(task, deadline=deadline)
        key = _task_key(task)
        entries = self._groundings.get(key, [])
        for gt, reachable in reversed(entries):
            got = rebase(gt, task, reachable)
            if got is not None:
                self.reused += 1
                return got
        gt = ground(task, deadline=deadline)
        self.grounded += 1
        entries.append((gt, reachable_facts(gt)))
        # A grounding lives for many plans: out of the cyclic collector's sight, a full
        # collection in the middle of a replan scans what is new, not every ground action
        # (8x8 boards: 150-220 ms pauses otherwise). Reference counting still frees it.
        # Collected first, so that no garbage cycle of the moment is frozen for good (once
        # per grounding; what an earlier freeze froze is not scanned again).
        gc.collect()
        gc.freeze()
        del entries[:-self.cache_size]
        self._groundings[key] = entries
        if len(self._groundings) > self.cache_size:
            self._groundings.pop(next(iter(self._groundings)))
        return gt


def _task_key(task: Task) -> Any:
    """What a grounding depends on besides the initial state: objects and static facts."""
    statics = task.static_predicates()
    return (tuple(sorted(task.objects.items(), key=lambda kv: kv[0])),
            frozenset(a for a in task.init if a[0] in statics))
