"""From a user's input to a validated plan: load, plan with the chosen planner, validate.

This is the layer above the engine: it knows scenarios, PDDL files and the peer planners;
the engine (:mod:`vgp.gps`) knows only tasks.
"""

from __future__ import annotations

import contextlib
import gc
import os
import re
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from vgp.errors import InputError, PlanningError
from vgp.gps import Policy, Status, Task
from vgp.gps.engine import plan
from vgp.gps.from_up import task_from_up
from vgp.gps.ground import GroundTask, ground, reachable_facts, rebase
from vgp.gps.task import gc_paused
from vgp.model.plan import Action
from vgp.model.problem import ProblemData
from vgp.model.yamlio import YamlDoc, load_yaml
from vgp.pddl import parse_domain, parse_problem, quiet_up
from vgp.validate import Verdict, validate

DOMAINS_DIR = Path(__file__).resolve().parent.parent / "domains"


class Scenario(Protocol):
    @property
    def domain(self) -> str: ...

    @property
    def path(self) -> Path | None: ...

    def problem(self) -> ProblemData: ...


def _load_mixed_pieces(doc: YamlDoc) -> Scenario:
    from vgp.model.mixed_pieces import load_mixed_pieces

    return load_mixed_pieces(doc)


def _load_port(doc: YamlDoc) -> Scenario:
    from vgp.model.port import load_port

    sc: Scenario = load_port(doc)
    return sc


SCENARIO_LOADERS: dict[str, Callable[[YamlDoc], Scenario]] = {
    "mixed_pieces": _load_mixed_pieces,
    "port": _load_port,
}


def load_scenario(path: str | Path) -> Scenario:
    doc = load_yaml(path)
    domain = doc.require("domain")
    loader = SCENARIO_LOADERS.get(str(domain))
    if loader is None:
        raise doc.error(
            "domain", f"unknown domain {domain!r} (known: {', '.join(sorted(SCENARIO_LOADERS))})"
        )
    return loader(doc)


def domain_file(name: str) -> Path:
    path = DOMAINS_DIR / f"{name}.pddl"
    if not path.exists():
        raise InputError(f"no domain file for '{name}'", path)
    return path


@dataclass
class Problem:
    """A loaded planning input: the engine's task plus what validation and peers need."""

    domain_path: Path
    task: Task
    data: ProblemData | None = None  # set when built from a scenario
    scenario: Scenario | None = None
    problem_path: Path | None = None
    _up: Any = field(default=None, repr=False)

    def up_problem(self) -> Any:
        """The full unified-planning problem (parsed from PDDL text when built from data)."""
        if self._up is None:
            assert self.data is not None
            self._up = _parse_text(self.domain_path, self.data.to_pddl())
        return self._up

    def validation_problem(self, plan: list[Action]) -> Any:
        """The problem for the validator. From scenario data, the static function table is cut
        to the entries the plan's costs use: a board's full distance table is quadratic in its
        cells and reading it would dominate (8 s for 8x8), while every precondition, effect and
        goal is still checked in full."""
        if self._up is not None or self.data is None:
            return self.up_problem()
        used = _cost_keys(self.task, plan)
        data = ProblemData(
            self.data.name, self.data.domain, self.data.objects, self.data.init, self.data.goal,
            {k: self.data.functions[k] for k in used if k in self.data.functions},
            self.data.minimize_cost,
        )
        return _parse_text(self.domain_path, data.to_pddl())


def _cost_keys(task: Task, plan: list[Action]) -> list[tuple[str, tuple[str, ...]]]:
    ops = {op.name: op for op in task.operators}
    keys: list[tuple[str, tuple[str, ...]]] = []
    for step in plan:
        op = ops.get(step.name)
        if op is None or isinstance(op.cost, int) or len(step.args) != len(op.params):
            continue
        binding = dict(zip(op.variables, step.args, strict=True))
        fname, *terms = op.cost
        keys.append((fname, tuple(binding.get(t, t) for t in terms)))
    return list(dict.fromkeys(keys))


def _parse_text(domain_path: Path, problem_text: str) -> Any:
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "problem.pddl"
        p.write_text(problem_text, encoding="utf-8")
        return parse_problem(domain_path, p)


def task_from_data(domain_path: Path, data: ProblemData) -> Task:
    """The engine's task straight from scenario data: no PDDL text, no distance table."""
    domain = task_from_up(parse_domain(domain_path))
    objects: dict[str, str | None] = {}
    for type_name, names in data.objects.items():
        if type_name not in domain.type_parents:
            raise PlanningError(f"type {type_name!r} is not declared in {domain_path}")
        for n in names:
            objects[n] = type_name
    return Task(
        data.name, domain_path.stem, domain.operators, objects, domain.type_parents,
        frozenset(data.init), tuple(data.goal), (), data.functions, domain.has_costs,
    )


def load(inputs: list[str]) -> Problem:
    """``[SCENARIO.yaml]`` or ``[DOMAIN.pddl, PROBLEM.pddl]``."""
    if len(inputs) == 1:
        sc = load_scenario(inputs[0])
        dpath = domain_file(sc.domain)
        data = sc.problem()
        return Problem(dpath, task_from_data(dpath, data), data, sc)
    if len(inputs) == 2:
        up = parse_problem(inputs[0], inputs[1])
        task = task_from_up(up)
        return Problem(Path(inputs[0]), task, problem_path=Path(inputs[1]), _up=up)
    raise InputError("give a scenario file, or a domain and a problem file")


@dataclass
class Outcome:
    # solved | unsolvable (proven: the search space was exhausted) | gave-up (an incomplete
    # search ended without a plan, which proves nothing) | timeout | error
    status: str
    planner: str
    plan: list[Action]
    cost: int | None
    valid: bool
    time_s: float
    nodes: int | None
    verdict: Verdict | None = None
    message: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {
            "status": self.status, "planner": self.planner,
            "plan": [str(a) for a in self.plan], "cost": self.cost, "valid": self.valid,
            "time_s": round(self.time_s, 4), "nodes": self.nodes,
            **({"message": self.message} if self.message else {}), **self.extra,
        }


def _plan_gps(
    problem: Problem, time_limit: float | None, strategy: str, anytime: bool = False,
    policy: Policy | None = None, anytime_budget: int | None = None,
) -> Outcome:
    with gc_paused():  # grounding, search and shortcutting allocate much, free little
        res = plan(problem.task, strategy, time_limit, policy=policy, anytime=anytime,
                   anytime_budget=anytime_budget)
    extra: dict[str, Any] = {"strategy": strategy, "generated": res.generated,
                             "decisions": res.decisions}
    if res.status is Status.SOLVED:
        extra["first_cost"] = res.first_cost
        if res.first_time_s is not None:
            extra["first_plan_s"] = round(res.first_time_s, 4)
        return Outcome("solved", "gps", res.plan, res.cost, False, res.time_s, res.nodes,
                       extra=extra)
    message = ("search space exhausted: no plan exists" if res.status is Status.UNSOLVABLE
               else "gave up at the time or node limit")
    return Outcome(res.status.value, "gps", [], None, False, res.time_s, res.nodes,
                   message=message, extra=extra)


_FD_NAMES = {"fd": "fast-downward", "fd-opt": "fast-downward-opt"}


@contextlib.contextmanager
def _private_cwd() -> Iterator[None]:
    """Fast Downward writes ``output.sas`` into the working directory: two runs from one
    folder read each other's files (false "unsolvable" seen), so each runs in its own."""
    old = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="vgp-fd-") as tmp:
        os.chdir(tmp)
        try:
            yield
        finally:
            os.chdir(old)


def _plan_fd(problem: Problem, time_limit: float | None, planner: str) -> Outcome:
    shortcuts = quiet_up()
    up = problem.up_problem()
    start = time.monotonic()
    with _private_cwd(), shortcuts.OneshotPlanner(name=_FD_NAMES[planner]) as engine:
        res = engine.solve(up, timeout=time_limit)
    elapsed = time.monotonic() - start
    name = res.status.name
    logs = " ".join(m.message for m in res.log_messages or [])
    found = re.findall(r"Expanded (\d+) state", logs)
    nodes = int(found[-1]) if found else None
    if name.startswith("SOLVED") and res.plan is not None:
        plan = [
            Action(ai.action.name, tuple(str(p) for p in ai.actual_parameters))
            for ai in res.plan.actions
        ]
        return Outcome("solved", planner, plan, None, False, elapsed, nodes)
    status = {"UNSOLVABLE_PROVEN": "unsolvable", "UNSOLVABLE_INCOMPLETELY": "gave-up",
              "TIMEOUT": "timeout", "MEMOUT": "error"}.get(name, "error")
    return Outcome(status, planner, [], None, False, elapsed, nodes, message=name.lower())


PLANNERS: dict[str, Callable[[Problem, float | None, str, bool, Policy | None], Outcome]] = {
    "gps": _plan_gps,
    "fd": lambda p, t, s, a, r: _plan_fd(p, t, "fd"),
    "fd-opt": lambda p, t, s, a, r: _plan_fd(p, t, "fd-opt"),
}


def solve(
    problem: Problem, planner: str = "gps", time_limit: float | None = None,
    strategy: str = "gbfs", check: bool = True, anytime: bool = False,
    policy: Policy | None = None, anytime_budget: int | None = None,
) -> Outcome:
    """Plan and, when a plan is found, validate it; the reported cost is the validator's.

    ``policy`` (e.g. the domain's control rules) steers the gps engine; peers ignore it.
    """
    if planner == "gps":
        out = _plan_gps(problem, time_limit, strategy, anytime, policy, anytime_budget)
    else:
        out = PLANNERS[planner](problem, time_limit, strategy, anytime, policy)
    if out.status == "solved" and check:
        verdict = validate(problem.validation_problem(out.plan), out.plan)
        out.verdict = verdict
        out.valid = verdict.valid
        if verdict.valid:
            out.cost = verdict.cost
        else:
            out.status = "error"
            out.message = verdict.describe()
    return out


RulesChoice = Path | str | None  # a rule file, "default" (the domain's own, if any) or None


class Planner:
    """A reusable gps planner for one domain: parsed domain, rules and groundings kept.

    Built for replanning: ``plan`` is called again and again with states of one scenario. A
    grounding is reused when the new problem has the same objects, static facts and action
    costs and its initial state lies within the grounding's reachable facts (relaxed
    reachability is monotone, so every action reachable from it is already grounded);
    otherwise the problem is grounded afresh and cached. A fresh grounding is moved out of the
    cyclic garbage collector's generations (``gc.freeze``, process-wide): it lives for many
    plans, and collections then scan only what is new. No validation here: callers that need
    it call :func:`vgp.validate.validate` on the plan.
    """

    def __init__(self, domain_path: str | Path, rules: RulesChoice = "default",
                 cache_size: int = 4) -> None:
        from vgp.rules import RulePolicy, load_rules, rules_for_domain

        self.domain_path = Path(domain_path)
        self._domain = task_from_up(parse_domain(self.domain_path))
        if isinstance(rules, str) and rules == "default":
            self.rules_path = rules_for_domain(self.domain_path)
        else:
            self.rules_path = None if rules is None else Path(rules)
        self.policy: RulePolicy | None = None
        if self.rules_path is not None:
            self.policy = RulePolicy(load_rules(self.rules_path, self.domain_path))
        self.cache_size = cache_size
        # (objects, static facts) -> groundings with their reachable facts, newest last
        self._cache: dict[Any, list[tuple[GroundTask, frozenset[int]]]] = {}
        self.reused = 0  # plans that reused a cached grounding
        self.grounded = 0  # plans that grounded afresh

    def task(self, data: ProblemData) -> Task:
        """The engine's task for ``data`` (objects checked against the domain's types)."""
        objects: dict[str, str | None] = {}
        for type_name, names in data.objects.items():
            if type_name not in self._domain.type_parents:
                raise PlanningError(f"type {type_name!r} is not declared in {self.domain_path}")
            for n in names:
                objects[n] = type_name
        d = self._domain
        return Task(data.name, self.domain_path.stem, d.operators, objects, d.type_parents,
                    frozenset(data.init), tuple(data.goal), (), data.functions, d.has_costs)

    def ground(self, task: Task, deadline: float | None = None) -> GroundTask:
        """``task`` grounded, from the cache when a cached grounding covers it."""
        statics = task.static_predicates()
        key = (tuple(sorted(task.objects.items(), key=lambda kv: kv[0])),
               frozenset(a for a in task.init if a[0] in statics))
        entries = self._cache.get(key, [])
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
        self._cache[key] = entries
        if len(self._cache) > self.cache_size:
            self._cache.pop(next(iter(self._cache)))
        return gt

    def plan(self, data: ProblemData, time_limit: float | None = None, anytime: bool = False,
             strategy: str | None = None) -> Outcome:
        """Plan from ``data``'s initial state to its goal; ``time_s`` covers grounding (or its
        reuse), search and improvement. Unvalidated: ``valid`` is False, ``extra["validated"]``
        says so."""
        start = time.monotonic()
        task = self.task(data)
        strategy = strategy or ("dfs" if self.policy is not None else "gbfs")
        deadline = None if time_limit is None else start + time_limit
        try:
            gt = self.ground(task, deadline)
        except TimeoutError:
            return Outcome("timeout", "gps", [], None, False, time.monotonic() - start, 0,
                           message="gave up while grounding", extra={"validated": False})
        if self.policy is not None:
            self.policy.firings = dict.fromkeys(self.policy.firings, 0)
        remaining = None if deadline is None else max(0.0, deadline - time.monotonic())
        with gc_paused():
            res = plan(task, strategy, remaining, policy=self.policy, anytime=anytime,
                       grounded=gt)
        elapsed = time.monotonic() - start
        extra: dict[str, Any] = {"strategy": strategy, "generated": res.generated,
                                 "decisions": res.decisions, "validated": False}
        if self.policy is not None:
            extra["rule_firings"] = dict(self.policy.firings)
        if res.status is Status.SOLVED:
            extra["first_cost"] = res.first_cost
            return Outcome("solved", "gps", res.plan, res.cost, False, elapsed, res.nodes,
                           extra=extra)
        message = ("search space exhausted: no plan exists" if res.status is Status.UNSOLVABLE
                   else "gave up at the time or node limit")
        return Outcome(res.status.value, "gps", [], None, False, elapsed, res.nodes,
                       message=message, extra=extra)
