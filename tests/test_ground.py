"""Grounding (vgp.gps.ground) against a brute-force oracle: every typed binding of every
operator, kept when its preconditions hold in the relaxed reachable facts, to a fixpoint. The
join order and the semi-naive re-joins must give exactly these actions."""

from __future__ import annotations

from itertools import product
from pathlib import Path

import pytest

from tests.conftest import ROOT, write
from vgp.gps.from_pddl import load_pddl
from vgp.gps.ground import ground
from vgp.gps.task import Task, substitute

IPC = ROOT / "benchmarks" / "ipc"


def brute_force(task: Task) -> set[tuple[str, tuple[str, ...]]]:
    statics = task.static_predicates()
    reached = set(task.init)
    actions: set[tuple[str, tuple[str, ...]]] = set()
    changed = True
    while changed:
        changed = False
        for op in task.operators:
            for args in product(*(sorted(task.objects_of(t)) for _, t in op.params)):
                b = dict(zip(op.variables, args, strict=True))
                if (op.name, args) in actions:
                    continue
                if any(b.get(x, x) != b.get(y, y) for x, y in op.eq) or any(
                        b.get(x, x) == b.get(y, y) for x, y in op.neq):
                    continue
                if any(substitute(p, b) not in reached for p in op.pre):
                    continue
                if any(substitute(n, b) in task.init for n in op.neg if n[0] in statics):
                    continue
                actions.add((op.name, args))
                for a in op.add:
                    if substitute(a, b) not in reached:
                        reached.add(substitute(a, b))
                        changed = True
    return actions


# Mystery's shape: five parameters, each bound by a unary static, linked only by fluents; a
# chain of reachable facts (one more step each round: the re-joins); equality, a constant and
# a static negative precondition.
MYSTERY_LIKE = """(define (domain m) (:requirements :strips :equality)
  (:constants hub)
  (:predicates (pain ?c) (food ?n) (planet ?s) (craves ?c ?n) (orbits ?a ?b) (at ?c ?s)
               (blocked ?s) (seen ?s))
  (:action overcome :parameters (?c ?n ?s1 ?s2 ?v)
    :precondition (and (pain ?c) (food ?n) (planet ?s1) (planet ?s2) (pain ?v)
                       (craves ?c ?n) (at ?c ?s1) (orbits ?s1 ?s2) (not (= ?c ?v))
                       (not (blocked ?s2)))
    :effect (and (at ?c ?s2) (craves ?v ?n) (seen ?s2)))
  (:action park :parameters (?c) :precondition (and (at ?c hub) (pain ?c)) :effect (seen hub)))
"""
MYSTERY_PROBLEM = """(define (problem p) (:domain m)
  (:objects c1 c2 c3 n1 n2 s1 s2 s3 s4 s5)
  (:init (pain c1) (pain c2) (pain c3) (food n1) (food n2) (craves c1 n1)
         (planet s1) (planet s2) (planet s3) (planet s4) (planet s5) (planet hub)
         (orbits s1 s2) (orbits s2 s3) (orbits s3 s4) (orbits s4 s5) (orbits s5 hub)
         (orbits s2 s4) (blocked s3) (at c1 s1))
  (:goal (seen hub)))"""


@pytest.mark.parametrize("files", [
    ("tyreworld", "pfile1.pddl"), ("movie", "prob01.pddl"),
    ("pipesworld-notankage", "p01-net1-b6-g2.pddl"), ("gripper", "prob01.pddl"),
    ("visitall-sat11-strips", "problem12.pddl"), "mystery-like",
], ids=str)
def test_ground_actions_are_the_brute_force_ones(tmp_path: Path,
                                                 files: tuple[str, str] | str) -> None:
    if isinstance(files, str):
        task = load_pddl(write(tmp_path / "d.pddl", MYSTERY_LIKE),
                         write(tmp_path / "p.pddl", MYSTERY_PROBLEM))
    else:
        d = IPC / files[0]
        task = load_pddl(d / "domain.pddl", d / files[1])
    gt = ground(task)
    got = {(a.name, a.args) for a in gt.actions}
    assert got == brute_force(task)
    assert len(got) == len(gt.actions)  # each once
    if isinstance(files, str):  # the chain is climbed to the hub, around the blocked s3
        assert ("overcome", ("c1", "n1", "s5", "hub", "c3")) in got
        assert not any(a.args[3] == "s3" for a in gt.actions if a.name == "overcome")
        assert ("park", ("c1",)) in got and ("park", ("c2",)) not in got
