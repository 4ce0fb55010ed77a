"""The planning task as the engine sees it: lifted STRIPS operators with typing, negative
preconditions, equality and action costs.

Built from a unified-planning problem (the PDDL reader is unified-planning's) or directly by
a scenario, so large boards need no PDDL text round trip.
"""

from __future__ import annotations

import contextlib
import gc
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field

from vgp.errors import PlanningError

Atom = tuple[str, ...]  # (predicate, arg, ...): a ground fact
Pattern = tuple[str, ...]  # (predicate, term, ...): terms starting with '?' are variables


def is_var(term: str) -> bool:
    return term.startswith("?")


@dataclass(frozen=True)
class Operator:
    """A lifted action schema. ``cost`` is a constant or a static function term."""

    name: str
    params: tuple[tuple[str, str | None], ...]  # (variable, type name or None)
    pre: tuple[Pattern, ...]
    neg: tuple[Pattern, ...] = ()
    eq: tuple[tuple[str, str], ...] = ()
    neq: tuple[tuple[str, str], ...] = ()
    add: tuple[Pattern, ...] = ()
    delete: tuple[Pattern, ...] = ()
    cost: int | Pattern = 1

    @property
    def variables(self) -> tuple[str, ...]:
        return tuple(v for v, _ in self.params)


@dataclass
class Task:
    """A ground problem over lifted operators."""

    name: str
    domain_name: str
    operators: tuple[Operator, ...]
    objects: dict[str, str | None]  # object -> its declared type
    type_parents: dict[str, str | None]
    init: frozenset[Atom]
    goal: tuple[Atom, ...]
    goal_neg: tuple[Atom, ...] = ()
    functions: Mapping[tuple[str, tuple[str, ...]], float] = field(default_factory=dict)
    has_costs: bool = False  # False: every action costs 1 (plan length)
    _by_type: dict[str | None, tuple[str, ...]] = field(default_factory=dict, repr=False)

    def objects_of(self, type_name: str | None) -> tuple[str, ...]:
        """Objects of ``type_name`` or any of its subtypes; ``None`` means every object."""
        if not self._by_type:  # every type's objects in one pass (a 200x200 board: 40,000)
            names = {*self.type_parents, *filter(None, self.type_parents.values())}
            chains: dict[str | None, list[str]] = {}  # a type -> the types it is one of
            by: dict[str | None, list[str]] = {None: list(self.objects)}
            for o, t in self.objects.items():
                if t not in chains:
                    own = {t} if t is not None else set()
                    chains[t] = [a for a in sorted(names | own) if self.is_a(t, a)]
                for a in chains[t]:
                    by.setdefault(a, []).append(o)
            self._by_type.update((k, tuple(v)) for k, v in by.items())
        return self._by_type.get(type_name, ())

    def is_a(self, t: str | None, ancestor: str) -> bool:
        return is_subtype(self.type_parents, t, ancestor)

    def static_predicates(self) -> frozenset[str]:
        changed = {p[0] for op in self.operators for p in (*op.add, *op.delete)}
        used = {p[0] for op in self.operators for p in (*op.pre, *op.neg)}
        used |= {a[0] for a in self.init} | {g[0] for g in self.goal}
        return frozenset(used - changed)

    def action_cost(self, op: Operator, binding: Mapping[str, str]) -> int:
        if isinstance(op.cost, int):
            return op.cost
        fname, *terms = op.cost
        key = (fname, tuple(binding.get(t, t) for t in terms))
        try:
            value = self.functions[key]
        except KeyError:
            raise PlanningError(
                f"function value {fname}{key[1]} is not defined (action {op.name})"
            ) from None
        return round(value)


def is_subtype(parents: Mapping[str, str | None], t: str | None, ancestor: str) -> bool:
    """Whether type ``t`` is ``ancestor`` or below it (bounded: a cyclic hierarchy ends)."""
    for _ in range(1000):
        if t is None:
            return False
        if t == ancestor:
            return True
        t = parents.get(t)
    return False


def substitute(pattern: Pattern, binding: Mapping[str, str]) -> Atom:
    return (pattern[0], *(binding.get(t, t) for t in pattern[1:]))


def atoms_text(atoms: Iterable[Atom]) -> str:
    return " ".join("(" + " ".join(a) + ")" for a in atoms)


@contextlib.contextmanager
def gc_paused() -> Iterator[None]:
    """The cyclic garbage collector off for a burst of allocation (grounding, search): those
    make many small acyclic objects, and the collector's passes over them cost about twice
    the work itself (8x8 boards: grounding 90 ms -> 31 ms). Reference counting still frees."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()
