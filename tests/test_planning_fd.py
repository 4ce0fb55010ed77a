"""``--planner fd`` plans with the PDDL that Fast Downward supports and vgp's engine does not
(disjunctive preconditions, conditional effects): the engine's task is built only when gps
plans, and gps's refusal says where to turn."""

from __future__ import annotations

from pathlib import Path

import pytest

from vgp.cli import main

DOMAIN = """(define (domain switches)
  (:requirements :strips :typing :disjunctive-preconditions :conditional-effects)
  (:types room)
  (:predicates (at ?r - room) (lit ?r - room) (door ?a ?b - room) (key))
  (:action go
    :parameters (?a ?b - room)
    :precondition (and (at ?a) (or (door ?a ?b) (door ?b ?a)))
    :effect (and (not (at ?a)) (at ?b) (when (key) (lit ?b)))))
"""
PROBLEM = """(define (problem p) (:domain switches)
  (:objects r1 r2 r3 - room)
  (:init (at r1) (door r1 r2) (door r3 r2) (key))
  (:goal (and (at r3) (lit r3))))
"""


@pytest.fixture
def files(tmp_path: Path) -> list[str]:
    (tmp_path / "d.pddl").write_text(DOMAIN, encoding="utf-8")
    (tmp_path / "p.pddl").write_text(PROBLEM, encoding="utf-8")
    return [str(tmp_path / "d.pddl"), str(tmp_path / "p.pddl")]


def test_fd_plans_with_or_and_when(files: list[str], capsys: pytest.CaptureFixture[str]
                                   ) -> None:
    assert main(["solve", *files, "--planner", "fd"]) == 0
    out = capsys.readouterr()
    # through door r3-r2 backwards (the `or`), lit by the `when`; validated
    assert out.out.splitlines()[:2] == ["(go r1 r2)", "(go r2 r3)"]
    assert "; fd: 2 steps, valid" in out.err


def test_gps_refuses_them_and_names_fd(files: list[str], capsys: pytest.CaptureFixture[str]
                                       ) -> None:
    assert main(["solve", *files]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "outside the PDDL subset" in err and "--planner fd" in err
