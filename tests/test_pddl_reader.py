"""vgp's own PDDL reader (vgp.pddl.reader -> vgp.gps.from_pddl): the same task as
unified-planning's reader + from_up on every shipped and benchmark file, ``either`` types,
located refusals of what lies outside the subset, and no unified-planning on the path of
``vgp solve``."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import write
from vgp.cli import main
from vgp.errors import InputError
from vgp.gps.from_pddl import domain_task, load_pddl
from vgp.gps.from_up import task_from_up
from vgp.gps.replay import replay
from vgp.gps.task import Task
from vgp.model.plan import Action
from vgp.pddl import parse_domain, parse_problem

ROOT = Path(__file__).resolve().parents[1]
IPC = ROOT / "benchmarks" / "ipc"
SHIPPED = {"blocks", "depot", "gripper", "hanoi", "logistics00"}  # storage: (either ...)
# The shipped domains on three problems, the classical-domains breadth set on one each
# (unified-planning refuses tyreworld, whose actions name problem objects)
PAIRS = [(d, p) for d in sorted(IPC.glob("*/domain.pddl"))
         if d.parent.name not in ("storage", "tyreworld")
         for p in sorted(d.parent.glob("*.pddl"))[:3 if d.parent.name in SHIPPED else 2]
         if p.name != "domain.pddl"]
PAIRS += [(ROOT / "domains/mixed_pieces.pddl", ROOT / "tests/data/fuzz/tiny.pddl"),
          (ROOT / "domains/port.pddl", ROOT / "tests/data/fuzz/port_tiny.pddl")]


def _key(t: Task) -> tuple[object, ...]:
    return (t.name, t.operators, list(t.objects.items()), list(t.type_parents.items()),
            t.init, t.goal, t.goal_neg, dict(t.functions), t.has_costs)


@pytest.mark.parametrize(("domain", "problem"), PAIRS,
                         ids=lambda p: f"{p.parent.name}/{p.name}")
def test_same_task_as_unified_planning(domain: Path, problem: Path) -> None:
    assert _key(load_pddl(domain, problem)) == _key(task_from_up(parse_problem(domain, problem)))


@pytest.mark.parametrize("domain", [*sorted((ROOT / "domains").glob("*.pddl")),
                                    ROOT / "tests/rules/toy.pddl"], ids=lambda p: p.name)
def test_same_domain_as_unified_planning(domain: Path) -> None:
    assert _key(domain_task(domain))[1:] == _key(task_from_up(parse_domain(domain)))[1:]


def test_either_argument_types_are_read_and_planned(capsys: pytest.CaptureFixture[str]
                                                    ) -> None:
    """IPC-2006 storage: `(in ?x - (either storearea crate) ?p - place)`; unified-planning
    1.3 refuses it at parse time."""
    d, p = IPC / "storage/domain.pddl", IPC / "storage/p03.pddl"
    assert main(["solve", str(d), str(p), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["valid"] and out["validated_by"] == "vgp replay" and out["cost"] >= 1
    task = load_pddl(d, p)
    assert replay(task, [Action(*a.strip("()").split(" ")[:1],
                                tuple(a.strip("()").split(" ")[1:])) for a in out["plan"]])[0]


EITHER = """(define (domain e) (:requirements :typing)
 (:types a b c)
 (:predicates (seen ?x - (either a b)) (done))
 (:action look :parameters (?x - (either a b)) :precondition (not (seen ?x))
   :effect (seen ?x))
 (:action finish :parameters () :precondition (and) :effect (done)))"""


def test_either_parameter_is_a_fresh_supertype(tmp_path: Path) -> None:
    d = write(tmp_path / "d.pddl", EITHER)
    p = write(tmp_path / "p.pddl", "(define (problem q) (:domain e) (:objects x - a y - b "
              "z - c) (:init) (:goal (and (seen x) (seen y))))")
    task = load_pddl(d, p)
    look = task.operators[0]
    assert look.params == (("?x", None),) and look.pre == (("(either a b)", "?x"),)
    assert {a for a in task.init if a[0] == "(either a b)"} == {("(either a b)", "x"),
                                                                ("(either a b)", "y")}
    assert replay(task, [Action("look", ("x",)), Action("look", ("y",))])[0]
    ok, _, why = replay(task, [Action("look", ("z",)), Action("look", ("x",))])
    assert not ok and "step 1" in why  # z is a c: not of the fresh supertype
    bad = write(tmp_path / "bad.pddl", "(define (problem q) (:domain e) (:objects z - c) "
                "(:init (seen z)) (:goal (done)))")
    with pytest.raises(InputError, match=r"bad\.pddl:1:63: an argument's type does not fit"):
        load_pddl(d, bad)


def test_a_type_glued_to_its_dash_is_read(tmp_path: Path) -> None:
    """IPC fridge writes `(fits ?s - screw ?c -compressor)`; unified-planning reads it."""
    d = write(tmp_path / "d.pddl", EITHER.replace("(seen ?x - (either a b)) (done))",
                                                 "(seen ?x - (either a b)) (done) "
                                                 "(at ?x -a ?y - b))"))
    p = write(tmp_path / "p.pddl", "(define (problem q) (:domain e) (:objects x - a y - b) "
              "(:init (at x y)) (:goal (done)))")
    assert ("at", "x", "y") in load_pddl(d, p).init
    bad = write(tmp_path / "bad.pddl", "(define (problem q) (:domain e) (:objects x - a y - b)"
                " (:init (at y x)) (:goal (done)))")
    with pytest.raises(InputError, match="an argument's type does not fit"):
        load_pddl(d, bad)


@pytest.mark.parametrize(("old", "new", "where", "says"), [
    ("(and (arm-at ?from) (not (= ?from ?to)))", "(or (arm-at ?from) (not (= ?from ?to)))",
     (20, 19), "is outside the PDDL subset vgp plans"),
    ("(arm-at ?to)\n", "(forall (?c - cell) (arm-at ?c))\n", (21, 39),
     "is outside the PDDL subset vgp plans"),
    ("(:action pick", "(:derived (hand-free) (hand-empty))\n  (:action pick", (24, 3),
     "':derived' is outside the PDDL subset"),
    ("(:types cell letter)", "(:types cell letter)\n  (:typo x)", (8, 3),
     "unknown domain section ':typo'"),
    ("(increase (total-cost) 0)))\n\n  (:action place",
     "(increase (total-cost) 0.5)))\n\n  (:action place", None, "is not an integer"),
])
def test_outside_the_subset_is_refused_where_it_is(tmp_path: Path, old: str, new: str,
                                                   where: tuple[int, int] | None,
                                                   says: str) -> None:
    text = (ROOT / "domains/mixed_pieces.pddl").read_text(encoding="utf-8")
    assert old in text
    d = write(tmp_path / "d.pddl", text.replace(old, new, 1))
    with pytest.raises(Exception, match=says) as got:
        load_pddl(d, ROOT / "tests/data/fuzz/tiny.pddl")
    if where is not None:
        assert isinstance(got.value, InputError)
        assert (got.value.path, got.value.line, got.value.col) == (str(d), *where)


def test_unclosed_list_at_the_end_is_located(tmp_path: Path) -> None:
    text = (IPC / "gripper/prob01.pddl").read_text(encoding="utf-8").rstrip()
    assert text.endswith(")")
    p = write(tmp_path / "p.pddl", text[:-1])
    with pytest.raises(InputError, match=r"Expected '\)': the '\(' at line 1, col 1 is "
                       "never closed") as got:
        load_pddl(IPC / "gripper/domain.pddl", p)
    assert got.value.line == text.count("\n") + 1


@pytest.mark.parametrize("inputs", [
    ["problems/mixed_pieces/tiny.yaml"],
    ["benchmarks/ipc/hanoi/domain.pddl", "benchmarks/ipc/hanoi/pfile3.pddl"],
])
def test_solve_imports_no_unified_planning(inputs: list[str]) -> None:
    """Start-up: unified-planning (and the numeric stack it pulls in) stays out of a plain
    ``vgp solve``; ``--validate up`` brings it in."""
    code = ("import sys; from vgp.cli import main; c = main(sys.argv[1:]); "
            "print(c, *(m in sys.modules for m in ('unified_planning', 'numpy', 'yaml')))")
    for extra, up in (([], False), (["--validate", "up"], True)):
        proc = subprocess.run([sys.executable, "-c", code, "solve", *inputs, *extra],
                              cwd=ROOT, capture_output=True, text=True, timeout=300,
                              check=True)
        code_, has_up, has_numpy, has_yaml = proc.stdout.split()[-4:]
        assert code_ == "0" and has_up == str(up)
        assert has_numpy == str(up)  # unified-planning brings numpy; vgp's path does not
        assert has_yaml == str(inputs[0].endswith(".yaml"))


TYRES = """(define (domain t) (:requirements :strips :typing) (:types tool hub)
  (:predicates (have ?x - tool) (loose ?h - hub) (tight ?h - hub))
  (:action loosen :parameters (?h - hub)
    :precondition (and (have wrench) (tight ?h)) :effect (and (loose ?h) (not (tight ?h)))))"""


@pytest.mark.parametrize(("objects", "error"), [
    ("wrench - tool h - hub", None),
    ("h - hub", "not a parameter, a constant of the domain or an object of the problem ("),
    ("wrench h - hub", "or an object of the problem of type 'tool' ("),
])
def test_an_action_may_name_an_object_of_the_problem(tmp_path: Path, objects: str,
                                                     error: str | None) -> None:
    """Tyreworld's actions name `wrench`, declared by each problem, not as a constant: read
    where the problem declares it with a fitting type, else refused at the name in the
    domain."""
    d = write(tmp_path / "d.pddl", TYRES)
    init = "(tight h)" if error else "(have wrench) (tight h)"
    p = write(tmp_path / "p.pddl", f"(define (problem p) (:domain t) (:objects {objects}) "
              f"(:init {init}) (:goal (loose h)))")
    if error is None:
        task = load_pddl(d, p)
        assert replay(task, [Action("loosen", ("h",))]) == (True, 1, "")
        assert replay(task, [Action("loosen", ("h",)), Action("loosen", ("h",))])[0] is False
        return
    with pytest.raises(InputError, match=re.escape(error)) as got:
        load_pddl(d, p)
    assert (got.value.path, got.value.line, got.value.col) == (str(d), 4, 30)
