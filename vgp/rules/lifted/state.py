"""The lifted planner's state: a mutable set of facts with incremental indexes, and the rules'
evaluator reading it in place of a ground state (a fact is its own id; the pending goals
and the facts that are not goals are indexes kept up to date as actions apply)."""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any, cast

from vgp.gps.ground import GroundTask
from vgp.gps.task import Atom, Task
from vgp.rules.evaluate import Evaluator, View

Args = tuple[str, ...]


class OutOfTime(Exception):
    """The time limit passed inside the lifted planner: a descent (one may enumerate for
    long), or its set-up (a 200x200 board's 88,000 facts indexed)."""


class LiftedState:
    """Facts with incremental indexes: per predicate, and per (predicate, position, value).

    Serves :class:`vgp.rules.evaluate.Evaluator` in place of a ground state's index (the same
    ``by_pred`` / ``lookup`` / ``in`` interface, atoms instead of fact ids).

    Given ``goals``, it also keeps ``off_goal``: its atoms that are not among them (the
    blocks still to move), in the same order as here, so that a join over "a fact that is
    not a goal" scans those rather than every fact."""

    def __init__(self, atoms: Iterable[Atom] = (), goals: frozenset[Atom] | None = None,
                 deadline: float | None = None) -> None:
        self.atoms: set[Atom] = set()
        self.version = 0  # counts the changes: what is computed from the state keys on it
        self.pred_version: dict[str, int] = {}  # the same, per predicate
        self.by_pred: dict[str, dict[Args, None]] = {}
        self._by_pos: dict[tuple[str, int], dict[str, dict[Args, None]]] = {}
        self._goals = goals if goals is not None else frozenset()
        self.off_goal: LiftedState | None = None if goals is None else LiftedState()
        # Indexes kept up to date with the values at one position of some facts (see watch).
        self._watches: dict[str, list[tuple[int | None, str | None, int, Any]]] = {}
        for i, a in enumerate(atoms):
            if deadline is not None and not i % 4096 and time.monotonic() > deadline:
                raise OutOfTime
            self.add(a)

    def __contains__(self, atom: object) -> bool:
        return atom in self.atoms

    def __len__(self) -> int:
        return len(self.atoms)

    def add(self, atom: Atom) -> None:
        if atom in self.atoms:
            return
        self.version += 1
        self.atoms.add(atom)
        pred, args = atom[0], atom[1:]
        self.pred_version[pred] = self.pred_version.get(pred, 0) + 1
        self.by_pred.setdefault(pred, {})[args] = None
        for i, v in enumerate(args):
            self._by_pos.setdefault((pred, i), {}).setdefault(v, {})[args] = None
        if self.off_goal is not None and atom not in self._goals:
            self.off_goal.add(atom)
        for kpos, kval, pos, index in self._watches.get(pred, ()):
            if kpos is None or args[kpos] == kval:
                index.add(args[pos])

    def remove(self, atom: Atom) -> None:
        if atom not in self.atoms:
            return
        self.version += 1
        self.atoms.discard(atom)
        pred, args = atom[0], atom[1:]
        self.pred_version[pred] = self.pred_version.get(pred, 0) + 1
        del self.by_pred[pred][args]
        for i, v in enumerate(args):
            index = self._by_pos[(pred, i)]
            at = index[v]
            del at[args]
            if not at:  # so that the index's size counts the values that have facts
                del index[v]
        if self.off_goal is not None:
            self.off_goal.remove(atom)
        for kpos, kval, pos, index in self._watches.get(pred, ()):
            if kpos is None or args[kpos] == kval:
                index.remove(args[pos])

    def watch(self, pred: str, kpos: int | None, kval: str | None, pos: int, index: Any) -> None:
        """Keep ``index`` (``add``/``remove`` of a value, a multiset) holding the values at
        ``pos`` of the facts of ``pred`` (those with ``kval`` at ``kpos``, if given)."""
        facts = self.by_pred.get(pred, {}) if kpos is None else \
            self._by_pos.get((pred, kpos), {}).get(cast(str, kval), {})
        for args in facts:
            index.add(args[pos])
        self._watches.setdefault(pred, []).append((kpos, kval, pos, index))

    def values_at(self, pred: str, pos: int) -> dict[str, dict[Args, None]]:
        """The facts of ``pred`` by their value at ``pos`` (only values that have some)."""
        return self._by_pos.setdefault((pred, pos), {})

    def lookup(self, pred: str, pos: int, value: str) -> Iterable[Args]:
        index = self._by_pos.get((pred, pos))
        if index is None:
            return ()
        return index.get(value, ())


class LiftedEvaluator(Evaluator):
    """The rules' evaluator over a lifted state; pending goals come from an index kept up to
    date as actions apply (the ground evaluator filters every goal of the predicate), and
    so do the state's facts that are not goals."""

    pending: dict[bool, LiftedState]
    exact_pending = True
    has_off_goal = True
    facts_are_ids = True

    def pending_facts(self, positive: bool, view: View) -> Any:
        return self.pending[positive]

    def off_goal_facts(self, view: View) -> Any:
        got = cast(LiftedState, view.facts).off_goal
        assert got is not None, "a lifted state built without its goals"
        return got

    def _namespace(self) -> dict[str, Any]:
        return {**super()._namespace(), "off_goal_facts": self.off_goal_facts,
                "pending_sets": {k: v.atoms for k, v in self.pending.items()}}


class _Identity:
    """``fact_id`` of the evaluator's ground task: here a fact is its own id."""

    def get(self, atom: Atom, default: object = None) -> Atom:
        return atom


@dataclass
class _LiftedTask:
    """What :class:`Evaluator` reads of a ground task, for a lifted one."""

    task: Task
    fact_id: _Identity = field(default_factory=_Identity)
    facts: tuple[Atom, ...] = ()


def lifted_evaluator(task: Task, var_types: dict[str, str | None]) -> LiftedEvaluator:
    """The rules' evaluator over ``task`` without grounding it (``pending`` to be set)."""
    return LiftedEvaluator(cast(GroundTask, _LiftedTask(task)), var_types)
