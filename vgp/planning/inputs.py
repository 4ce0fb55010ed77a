"""Planning inputs: scenarios (YAML), PDDL domain and problem files, and unified-planning
problems, each turned into one :class:`Problem`: the engine's task plus what validation and
the peer planners need."""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from vgp.errors import InputError, PlanningError
from vgp.gps.from_pddl import domain_task as read_domain_task
from vgp.gps.from_pddl import load_pddl
from vgp.gps.from_up import UnsupportedProblem, task_from_up
from vgp.gps.task import Task
from vgp.model.plan import Action
from vgp.model.problem import ProblemData
from vgp.pddl import parse_problem, parse_problem_text, read_pddl
from vgp.pddl.reader import OUTSIDE_SUBSET
from vgp.planning import budget

if TYPE_CHECKING:  # YAML loads with a scenario: a PDDL solve's start-up skips it
    from vgp.model.yamlio import YamlDoc

DOMAINS_DIR = Path(__file__).resolve().parent.parent.parent / "domains"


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


def import_scenario_readers(rules: bool = True) -> None:
    """Import what reading a scenario and planning it with its domain's rules use (YAML, the
    rule engine): a command calls this before its clock, as start-up, the same for every
    input (loaded lazily, they would land in the first scenario's time)."""
    import vgp.model.yamlio

    if rules:
        import vgp.rules.load
        import vgp.rules.policy  # noqa: F401


def load_scenario(path: str | Path) -> Scenario:
    from vgp.model.yamlio import load_yaml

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


@functools.cache
def domain_task(domain_path: Path) -> Task:
    """The domain's operators and types as an object-less task, read and checked once per
    process (scenarios, replanning and every later call of the same domain share it)."""
    return read_domain_task(domain_path)


def task_from_data(domain_path: Path, data: ProblemData) -> Task:
    """The engine's task straight from scenario data: no PDDL text, no distance table."""
    domain = domain_task(Path(domain_path))
    objects: dict[str, str | None] = {}
    for type_name, names in data.objects.items():
        if type_name not in domain.type_parents:
            raise PlanningError(f"type {type_name!r} is not declared in {domain_path}")
        for n in names:
            objects[n] = type_name
    return Task(
        data.name, Path(domain_path).stem, domain.operators, objects, domain.type_parents,
        frozenset(data.init), tuple(data.goal), (), data.functions, domain.has_costs,
    )


@dataclass
class Problem:
    """A loaded planning input: the engine's task plus what validation and peers need."""

    domain_path: Path | None
    # The engine's task; None until asked for where the input is a unified-planning problem,
    # so that constructs the engine refuses (``or``, ``when``) still reach Fast Downward.
    _task: Task | None
    data: ProblemData | None = None  # set when built from a scenario
    scenario: Scenario | None = None
    problem_path: Path | None = None
    _up: Any = field(default=None, repr=False)
    # vgp's reader's refusal of PDDL outside the engine's subset, raised when the engine asks
    _refused: InputError | None = field(default=None, repr=False)

    @classmethod
    def from_data(cls, domain_path: Path, data: ProblemData,
                  scenario: Scenario | None = None) -> Problem:
        return cls(domain_path, task_from_data(domain_path, data), data, scenario)

    @classmethod
    def from_up(cls, up_problem: Any) -> Problem:
        """A unified-planning problem object (no files: no domain rules by default)."""
        return cls(None, task_from_up(up_problem), _up=up_problem)

    @property
    def task(self) -> Task:
        """The engine's task (UnsupportedProblem where the engine cannot plan with it)."""
        if self._task is None:
            if self._refused is not None:
                raise UnsupportedProblem(self._refused.location_message())
            if self._up is None:
                raise PlanningError("a problem needs a task or a unified-planning problem")
            self._task = task_from_up(self._up)
        return self._task

    @property
    def engine_reads(self) -> bool:
        """Whether the engine's task can be built (else only Fast Downward plans with it)."""
        return self._refused is None

    @property
    def read_by_up(self) -> bool:
        """Whether unified-planning reads this problem from files (PDDL inputs) rather than
        from text written for it (scenarios)."""
        return self._up is not None or self.problem_path is not None

    @property
    def up_read(self) -> bool:
        """Whether unified-planning's problem is read already."""
        return self._up is not None

    def up_problem(self) -> Any:
        """The full unified-planning problem, read when first asked for (Fast Downward,
        ``--validate up``): vgp's own reader made the task."""
        if self._up is None:
            if self.problem_path is not None and self.domain_path is not None:
                self._up = parse_problem(self.domain_path, self.problem_path)
                return self._up
            if self.data is None or self.domain_path is None:
                raise PlanningError("no unified-planning problem for this input")
            self._up = _parse_text(self.domain_path, self.data.to_pddl())
        return self._up

    def validation_problem(self, plan: list[Action]) -> Any:
        """The problem for the validator. From scenario data, the static function table is cut
        to the entries the plan's costs use: a board's full distance table is quadratic in its
        cells and reading it would dominate (8 s for 8x8), while every precondition, effect and
        goal is still checked in full."""
        if self.read_by_up or self.data is None or self.domain_path is None:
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
    domain_text, domain_name = read_pddl(domain_path, "domain")
    return parse_problem_text(domain_path, domain_text, domain_name, problem_text,
                              Path("<generated problem>"))


def load(inputs: list[str] | list[Path], time_limit: float | None = None) -> Problem:
    """``[SCENARIO.yaml]`` or ``[DOMAIN.pddl, PROBLEM.pddl]``; refused (InputError) where
    loading alone would exceed ``time_limit`` [s] or the memory cap (:mod:`budget`)."""
    if len(inputs) == 1:
        budget.check_file(inputs[0], time_limit)
        sc = load_scenario(inputs[0])
        return load_scenario_problem(sc, time_limit)
    if len(inputs) == 2:
        budget.check_pddl_files([Path(p) for p in inputs], time_limit)
        try:
            task = load_pddl(inputs[0], inputs[1])
        except InputError as e:
            if OUTSIDE_SUBSET not in e.message:
                raise
            # Fast Downward may plan with it (unified-planning reads it then); the engine not
            return Problem(Path(inputs[0]), None, problem_path=Path(inputs[1]), _refused=e)
        return Problem(Path(inputs[0]), task, problem_path=Path(inputs[1]))
    raise InputError("give a scenario file, or a domain and a problem file")


def load_scenario_problem(scenario: Scenario, time_limit: float | None = None) -> Problem:
    """The problem of an already loaded scenario (refused as :func:`load` says)."""
    domain = domain_file(scenario.domain)
    budget.check_scenario(scenario, time_limit, domain)
    return Problem.from_data(domain, scenario.problem(), scenario)
