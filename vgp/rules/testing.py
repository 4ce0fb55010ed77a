"""Rule-level tests: build a small state, ask what one rule (or a whole file) decides.

A rule is a claim about one choice in one kind of state; its test should say so directly,
without planning a whole problem. In Python::

    from vgp.rules.testing import check_rule

    out = check_rule(
        "domains/mixed_pieces.rules", "domains/mixed_pieces.pddl", "pick-nearest",
        state="(arm-at c-0-0) (hand-empty) (on a c-0-1) (on a c-0-2)",
        goals="(on a c-1-1)", goal="(holding a)",
        candidates=["(pick a c-0-2)", "(pick a c-0-1)"],
        functions={"(dist c-0-0 c-0-1)": 50, "(dist c-0-0 c-0-2)": 100},
    )
    assert out.order == ["(pick a c-0-1)", "(pick a c-0-2)"]

or as data, one YAML file of cases run by one parametrized pytest test (see
``vgp/rules/README.md`` for the format and :func:`load_cases`).

The world is only what the test gives: objects are inferred from the atoms (typed by the
predicates' and operators' parameters) unless ``objects`` lists more; facts of static
predicates go to the problem's unchanging facts; ``functions`` gives the static numeric values
(``symmetric`` names functions whose values hold both ways). No fallback policy is involved:
ties keep the order the candidates were given in.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vgp.errors import InputError
from vgp.gps.ground import GroundAction, GroundTask
from vgp.gps.policy import Context, Goal
from vgp.gps.task import Task
from vgp.rules.ast import Choice, RuleSet
from vgp.rules.evaluate import Evaluator, View
from vgp.rules.load import Signature, domain_signature, load_rules
from vgp.rules.policy import RulePolicy, goal_text
from vgp.rules.sexp import Num, SList, Sym, describe, read

AtomText = str | Sequence[str]  # "(on a c-0-0) (empty c-1-1)" or a list of such
FunctionKey = tuple[str, tuple[str, ...]]
# A test's numeric functions: {"(dist a b)": 50, ...} or a callable (name, args) -> value.
Functions = Mapping[Any, float] | Callable[[str, tuple[str, ...]], float | None] | None


@dataclass(frozen=True)
class RuleOutcome:
    """What the rule(s) decided: ``kept`` in the given order, ``order`` as decided."""

    kept: list[str]
    order: list[str]
    dropped: list[str]
    fired: list[str]  # the rules that fired, in file order
    apply: bool | None = None  # apply choices: True = apply now, False = defer


class GivenOrder:
    """The fallback for rule tests: keeps the candidates as given and applies at once."""

    def goals(self, ctx: Context, candidates: list[Goal]) -> list[Goal]:
        return candidates

    def operators(self, ctx: Context, goal: Goal, candidates: list[str]) -> list[str]:
        return candidates

    def bindings(self, ctx: Context, goal: Goal, operator: str, candidates: list[int]
                 ) -> list[int]:
        return candidates

    def apply_first(self, ctx: Context, action: int) -> bool:
        return True


def _atoms(text: AtomText | None, what: str) -> list[tuple[tuple[str, ...], bool]]:
    """Parse atoms like ``(on a c-0-0)`` or ``(not (on a c-0-0))`` into (atom, positive)."""
    if text is None:
        return []
    chunks = [text] if isinstance(text, str) else list(text)
    out: list[tuple[tuple[str, ...], bool]] = []
    for chunk in chunks:
        if not isinstance(chunk, str):
            raise InputError(f"{what}: expected atoms like (p a b), got {chunk!r}")
        for node in read(chunk):
            positive = True
            if isinstance(node, SList) and node.head() == "not" and len(node.items) == 2:
                node = node.items[1]
                positive = False
            if not isinstance(node, SList) or not node.items or not all(
                    isinstance(i, Sym | Num) for i in node.items):
                raise InputError(f"{what}: expected atoms like (p a b), got {describe(node)}")
            out.append((tuple(_name(i) for i in node.items), positive))
    return out


def _name(node: Sym | Num | Any) -> str:
    if isinstance(node, Sym):
        return node.text
    value = node.value
    return str(int(value)) if float(value).is_integer() else str(value)


@dataclass
class _World:
    """A hand-built problem: the ground task, the state and the stack a rule looks at."""

    sig: Signature
    domain_task: Task
    objects: dict[str, str | None] = field(default_factory=dict)

    def note(self, name: str, t: str | None) -> None:
        have = self.objects.get(name)
        if name not in self.objects:
            self.objects[name] = t
            return
        ok, narrowed = self.sig.meet(have, t)
        if ok:
            self.objects[name] = narrowed

    def note_atom(self, atom: tuple[str, ...], what: str) -> None:
        types = self.sig.predicates.get(atom[0])
        if types is None:
            raise InputError(f"{what}: unknown predicate '{atom[0]}' in {atom_text(atom)}")
        if len(types) != len(atom) - 1:
            raise InputError(f"{what}: '{atom[0]}' takes {len(types)} arguments, got "
                             f"{len(atom) - 1} in {atom_text(atom)}")
        for o, t in zip(atom[1:], types, strict=True):
            self.note(o, t)

    def note_action(self, atom: tuple[str, ...], what: str) -> None:
        op = self.sig.operators.get(atom[0])
        if op is None:
            raise InputError(f"{what}: unknown operator '{atom[0]}' in {atom_text(atom)}")
        if len(op.params) != len(atom) - 1:
            raise InputError(f"{what}: '{atom[0]}' takes {len(op.params)} parameters, got "
                             f"{len(atom) - 1} in {atom_text(atom)}")
        for o, (_, t) in zip(atom[1:], op.params, strict=True):
            self.note(o, t)


def atom_text(atom: tuple[str, ...]) -> str:
    return "(" + " ".join(atom) + ")"


class _Functions(Mapping[FunctionKey, float]):
    def __init__(self, values: dict[FunctionKey, float],
                 fn: Callable[[str, tuple[str, ...]], float | None] | None) -> None:
        self._values = values
        self._fn = fn

    def __getitem__(self, key: FunctionKey) -> float:
        if key in self._values:
            return self._values[key]
        if self._fn is not None:
            v = self._fn(*key)
            if v is not None:
                return float(v)
        raise KeyError(key)

    def __iter__(self) -> Iterator[FunctionKey]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)


def _functions(
    given: Functions,
    symmetric: Iterable[str],
) -> _Functions:
    if given is None:
        return _Functions({}, None)
    if callable(given) and not isinstance(given, Mapping):
        return _Functions({}, given)
    assert isinstance(given, Mapping)
    values: dict[FunctionKey, float] = {}
    sym = set(symmetric)
    for k, v in given.items():
        if isinstance(k, str):
            parsed = _atoms(k, "functions")
            if len(parsed) != 1:
                raise InputError(f"functions: expected one term like (dist a b), got {k!r}")
            atom = parsed[0][0]
            key: FunctionKey = (atom[0], atom[1:])
        else:
            key = (str(k[0]), tuple(k[1]))
        values[key] = float(v)
        if key[0] in sym:
            values[(key[0], tuple(reversed(key[1])))] = float(v)
    return _Functions(values, None)


@dataclass
class _Built:
    """A hand-built world: the ground task the rules are asked about and its ids."""

    gt: GroundTask
    state_ids: frozenset[int]
    fid: Callable[[tuple[str, ...]], int]
    stack_atoms: list[tuple[tuple[str, ...], bool]]
    current: list[tuple[tuple[str, ...], bool]]
    cand_atoms: list[tuple[tuple[str, ...], bool]]


def _build(
    domain: str | Path, choice: Choice | None, state: AtomText, candidates: Sequence[str],
    goals: AtomText | None, goal: str | None, stack: AtomText | None,
    objects: Mapping[str, Any] | None,
    functions: Functions,
    symmetric: Iterable[str],
) -> _Built:
    from vgp.gps.from_pddl import domain_task

    sig = domain_signature(domain)
    world = _World(sig, domain_task(domain))
    state_atoms = [a for a, _ in _atoms(state, "state")]
    goal_atoms = _atoms(goals, "goals")
    stack_atoms = _atoms(stack, "stack")
    current = _atoms(goal, "goal") if goal else []
    if len(current) > 1:
        raise InputError("goal: give one goal atom")
    for a in state_atoms:
        world.note_atom(a, "state")
    for a, _ in goal_atoms + stack_atoms + current:
        world.note_atom(a, "goals")
    cand_atoms: list[tuple[tuple[str, ...], bool]] = []
    if choice is Choice.OPERATOR:
        for c in candidates:
            if c not in sig.operators:
                raise InputError(f"candidates: unknown operator '{c}'")
    elif choice is not None:
        cand_atoms = _atoms(list(candidates), "candidates")
        for a, positive in cand_atoms:
            if choice is Choice.GOAL:
                world.note_atom(a, "candidates")
            else:
                if not positive:
                    raise InputError("candidates: actions cannot be negated")
                world.note_action(a, "candidates")
    if objects:
        for k, v in objects.items():
            if isinstance(v, list | tuple):  # {type: [objects]}
                for o in v:
                    world.objects[str(o)] = None if k == "object" else str(k)
            else:  # {object: type}
                world.objects[str(k)] = None if v in (None, "object") else str(v)
    fns = _functions(functions, symmetric)
    for (fname, args) in list(fns):
        ftypes = sig.functions.get(fname)
        if ftypes is None:
            raise InputError(f"functions: unknown function '{fname}'")
        for o, t in zip(args, ftypes, strict=False):
            world.note(o, t)

    statics = sig.statics
    facts: list[tuple[str, ...]] = []
    fact_id: dict[tuple[str, ...], int] = {}

    def fid(a: tuple[str, ...]) -> int:
        i = fact_id.get(a)
        if i is None:
            i = fact_id[a] = len(facts)
            facts.append(a)
        return i

    state_ids = frozenset(fid(a) for a in state_atoms if a[0] not in statics)
    for a, _ in goal_atoms + stack_atoms + current + (
            cand_atoms if choice is Choice.GOAL else []):
        fid(a)
    task = Task(
        "rule-test", sig.name, world.domain_task.operators, dict(world.objects),
        dict(sig.type_parents), frozenset(state_atoms),
        tuple(a for a, p in goal_atoms if p), tuple(a for a, p in goal_atoms if not p), fns,
        world.domain_task.has_costs,
    )
    actions = ([GroundAction(a[0], a[1:], frozenset(), frozenset(), frozenset(), frozenset(), 0)
                for a, _ in cand_atoms] if choice in (Choice.BINDINGS, Choice.APPLY) else [])
    gt = GroundTask(task, facts, fact_id, actions, state_ids,
                    frozenset(fid(a) for a, p in goal_atoms if p),
                    frozenset(fid(a) for a, p in goal_atoms if not p))
    return _Built(gt, state_ids, fid, stack_atoms, current, cand_atoms)


def decide(
    rules: RuleSet, domain: str | Path, choice: Choice | str, *,
    state: AtomText, candidates: Sequence[str], goals: AtomText | None = None,
    goal: str | None = None, stack: AtomText | None = None,
    objects: Mapping[str, Any] | None = None,
    functions: Functions = None,
    symmetric: Iterable[str] = (),
) -> RuleOutcome:
    """Run the rules of ``rules`` for one choice on a hand-built state.

    ``goal`` is the goal being decided for (for goal choices: the parent goal, pushed on the
    stack); ``stack`` the goals above it, outermost first."""
    choice = Choice(choice) if isinstance(choice, str) else choice
    w = _build(domain, choice, state, candidates, goals, goal, stack, objects, functions,
               symmetric)
    gt, state_ids, fid, cand_atoms = w.gt, w.state_ids, w.fid, w.cand_atoms

    def goal_id(entry: tuple[tuple[str, ...], bool]) -> Goal:
        f = fid(entry[0])
        return f if entry[1] else -(f + 1)

    stack_ids = [goal_id(e) for e in w.stack_atoms]
    current_id = goal_id(w.current[0]) if w.current else None
    policy = RulePolicy(rules, fallback=GivenOrder())
    if choice is Choice.GOAL:
        ctx = Context(gt, state_ids, None, tuple(stack_ids + ([current_id] if current_id is not
                                                              None else [])))
        ids = [goal_id(e) for e in cand_atoms]
        result = policy.decide(choice, ctx, current_id, ids)
        texts = {i: goal_text(*e) for i, e in zip(ids, cand_atoms, strict=True)}
        return _outcome(policy, [texts[i] for i in ids], [texts[i] for i in result])
    ctx = Context(gt, state_ids, None, tuple(stack_ids))
    if choice is Choice.OPERATOR:
        out = policy.decide(choice, ctx, current_id, list(candidates))
        return _outcome(policy, list(candidates), out)
    texts_a = [atom_text(a) for a, _ in cand_atoms]
    if choice is Choice.BINDINGS:
        ops = {a[0] for a, _ in cand_atoms}
        if len(ops) > 1:
            raise InputError("candidates: bindings are decided per operator; give instances of "
                             "one operator")
        result_i = policy.decide(choice, ctx, current_id, list(range(len(cand_atoms))))
        return _outcome(policy, texts_a, [texts_a[i] for i in result_i])
    if len(cand_atoms) != 1:
        raise InputError("candidates: an apply choice is about one action")
    verdict = policy.decide_apply(ctx, current_id, 0)
    return _outcome(policy, texts_a, texts_a if verdict else [], verdict)


def lower_bound(
    rules: str | Path | RuleSet, domain: str | Path, *, state: AtomText,
    goals: AtomText | None = None, objects: Mapping[str, Any] | None = None,
    functions: Functions = None,
    symmetric: Iterable[str] = (),
) -> float | None:
    """The value of the rule file's ``(:lower-bound E)`` on a hand-built state (None where
    it is undefined). A bound must never exceed what the rest of a plan costs: compare it
    with states whose cost you know::

        assert lower_bound("domains/port.rules", "domains/port.pddl",
                           state="...", goals="...", functions={...}) <= known_cost
    """
    rs = rules if isinstance(rules, RuleSet) else load_rules(rules, domain)
    if rs.lower_bound is None:
        raise InputError("the rule file declares no (:lower-bound ...)", rs.path)
    w = _build(domain, None, state, (), goals, None, None, objects, functions, symmetric)
    return Evaluator(w.gt, rs.var_types).value(rs.lower_bound, {}, View(w.state_ids))


def _outcome(policy: RulePolicy, before: list[str], after: list[str],
             verdict: bool | None = None) -> RuleOutcome:
    kept_set = set(after)
    return RuleOutcome(
        [c for c in before if c in kept_set], list(after),
        [c for c in before if c not in kept_set],
        [r for r in policy.rules.names if policy.firings.get(r)], verdict,
    )


def check_rule(
    rules: str | Path | RuleSet, domain: str | Path, rule: str, *,
    state: AtomText, candidates: Sequence[str], goals: AtomText | None = None,
    goal: str | None = None, stack: AtomText | None = None,
    objects: Mapping[str, Any] | None = None,
    functions: Functions = None,
    symmetric: Iterable[str] = (),
) -> RuleOutcome:
    """What the single rule ``rule`` of a rule file decides on a hand-built state (the other
    rules of the file are left out, so the test is about this rule alone)."""
    rs = rules if isinstance(rules, RuleSet) else load_rules(rules, domain)
    r = rs.rule(rule)
    only = RuleSet(rs.domain, [r], rs.var_types, rs.path)
    return decide(only, domain, r.choice, state=state, candidates=candidates, goals=goals,
                  goal=goal, stack=stack, objects=objects, functions=functions,
                  symmetric=symmetric)


def check_rules(
    rules: str | Path | RuleSet, domain: str | Path, choice: Choice | str, *,
    state: AtomText, candidates: Sequence[str], goals: AtomText | None = None,
    goal: str | None = None, stack: AtomText | None = None,
    objects: Mapping[str, Any] | None = None,
    functions: Functions = None,
    symmetric: Iterable[str] = (),
) -> RuleOutcome:
    """What all the rules of a file for ``choice`` decide together on a hand-built state."""
    rs = rules if isinstance(rules, RuleSet) else load_rules(rules, domain)
    return decide(rs, domain, choice, state=state, candidates=candidates, goals=goals,
                  goal=goal, stack=stack, objects=objects, functions=functions,
                  symmetric=symmetric)


# ---------------------------------------------------------------- YAML cases


@dataclass
class Case:
    """One rule test read from a YAML file; :meth:`check` raises ``AssertionError``."""

    id: str
    rules: RuleSet
    domain: Path
    rule: str | None
    choice: str | None
    inputs: dict[str, Any]
    expect: dict[str, Any]
    where: str

    def run(self) -> RuleOutcome:
        if self.rule is not None:
            return check_rule(self.rules, self.domain, self.rule, **self.inputs)
        assert self.choice is not None
        return check_rules(self.rules, self.domain, self.choice, **self.inputs)

    def check(self) -> RuleOutcome:
        out = self.run()
        problems: list[str] = []
        for key, want in self.expect.items():
            got: Any = getattr(out, key)
            if key in ("kept", "order", "dropped"):
                want = [_canonical(w) for w in _as_list(want)]
            if key == "fired" and isinstance(want, bool):
                got = bool(out.fired)
            elif key == "fired":
                want = _as_list(want)
            if got != want:
                problems.append(f"{key}: expected {want}, got {got}")
        if problems:
            raise AssertionError(f"{self.where} ({self.id}): " + "; ".join(problems)
                                 + f"\n  outcome: {out}")
        return out


_EXPECT = ("kept", "order", "dropped", "fired", "apply")
_INPUTS = ("state", "candidates", "goals", "goal", "stack", "objects")


def _as_list(v: Any) -> list[Any]:
    return [v] if isinstance(v, str) and not v.lstrip().startswith("(") else (
        [atom_text(a) if p else f"(not {atom_text(a)})" for a, p in _atoms(v, "expect")]
        if isinstance(v, str) else list(v))


def _canonical(text: str) -> str:
    if not text.lstrip().startswith("("):  # an operator name (operator choices)
        return text.strip()
    parsed = _atoms(text, "expect")
    if len(parsed) == 1:
        a, p = parsed[0]
        return atom_text(a) if p else f"(not {atom_text(a)})"
    return text


def load_cases(path: str | Path) -> list[Case]:
    """The cases of a YAML rule-test file.

    Top-level keys: ``rules`` and ``domain`` (paths relative to the file), optional shared
    ``functions``, ``symmetric``, ``objects`` and ``statics`` (facts added to every case's
    state, e.g. a port's geometry), and ``cases``: a list of mappings with ``rule``
    (one rule alone) or ``choice`` (all the file's rules for that choice), the inputs ``state``,
    ``candidates``, ``goals``, ``goal``, ``stack``, ``objects``, ``functions``, and ``expect``
    with any of ``kept``, ``order``, ``dropped``, ``fired`` (true/false or rule names) and
    ``apply``."""
    from vgp.model.yamlio import load_yaml

    doc = load_yaml(path)
    base = Path(path).resolve().parent
    for key in ("rules", "domain", "cases"):
        doc.require(key)
    domain = base / str(doc.get("domain"))
    rules = load_rules(base / str(doc.get("rules")), domain)
    cases_data = doc.get("cases")
    if not isinstance(cases_data, list):
        raise doc.error("cases", "'cases' must be a list")
    shared_fns = doc.get("functions") or {}
    symmetric = doc.get("symmetric") or []
    shared_objects = doc.get("objects") or {}
    shared_state = doc.get("statics") or []  # facts every case shares: the fixed geometry
    if isinstance(shared_state, str):
        shared_state = [shared_state]
    out: list[Case] = []
    line = doc.position("cases")[0]
    for i, c in enumerate(cases_data, start=1):
        where = f"{path}: case {i}"
        if not isinstance(c, dict):
            raise InputError(f"case {i} must be a mapping", path, line)
        unknown = set(c) - {"name", "rule", "choice", "expect", "functions", *_INPUTS}
        if unknown:
            raise InputError(f"case {i}: unknown keys {sorted(unknown)}", path, line)
        if ("rule" in c) == ("choice" in c):
            raise InputError(f"case {i}: give exactly one of 'rule' or 'choice'", path, line)
        if "rule" in c:
            rules.rule(str(c["rule"]))  # fail at collection time for a misspelt rule
        expect = c.get("expect") or {}
        if not isinstance(expect, dict) or not expect or set(expect) - set(_EXPECT):
            raise InputError(f"case {i}: 'expect' takes some of {', '.join(_EXPECT)}", path,
                             line)
        inputs: dict[str, Any] = {k: c[k] for k in _INPUTS if k in c}
        inputs.setdefault("candidates", [])
        inputs.setdefault("state", [])
        if shared_state:
            own = inputs["state"]
            inputs["state"] = [*shared_state, *([own] if isinstance(own, str) else own)]
        inputs["functions"] = {**shared_fns, **(c.get("functions") or {})}
        inputs["symmetric"] = symmetric
        if shared_objects or "objects" in c:
            inputs["objects"] = {**shared_objects, **(c.get("objects") or {})}
        name = str(c.get("name") or c.get("rule") or c.get("choice"))
        out.append(Case(f"{i}-{name}", rules, domain, c.get("rule"), c.get("choice"), inputs,
                        expect, where))
    return out
