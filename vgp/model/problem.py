"""A planning problem as plain data: what a scenario contributes beside its PDDL domain.

Scenarios build a :class:`ProblemData`; the engine turns it into a task directly (no text round
trip, so large boards stay fast) and ``to_pddl`` writes the same problem for other planners.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from itertools import islice

Atom = tuple[str, ...]
FunctionKey = tuple[str, tuple[str, ...]]


@dataclass
class ProblemData:
    name: str
    domain: str
    objects: dict[str, list[str]]  # type -> object names, in declaration order
    init: list[Atom]
    goal: list[Atom]
    functions: Mapping[FunctionKey, float] = field(default_factory=dict)
    minimize_cost: bool = True

    def to_pddl(self) -> str:
        return "".join(self.pddl_lines())

    def pddl_lines(self, functions: bool = True) -> Iterator[str]:
        """The PDDL problem text in pieces (a large board's is written as it is made);
        ``functions=False`` leaves the function table out."""
        yield f"(define (problem {self.name})\n  (:domain {self.domain})\n  (:objects\n"
        for type_name, names in self.objects.items():
            if names:
                yield "    " + " ".join(names) + f" - {type_name}\n"
        yield "  )\n  (:init\n"
        for a in self.init:
            yield "    (" + " ".join(a) + ")\n"
        if self.minimize_cost:
            yield "    (= (total-cost) 0)\n"
        if functions:
            table = self.functions
            # A computed table (a board's distances) may write itself faster than entry by entry.
            fast = getattr(table, "pddl_lines", None)
            yield from fast() if fast is not None else (_fact(k, v) for k, v in table.items())
        yield "  )\n"
        yield "  (:goal (and " + " ".join("(" + " ".join(g) + ")" for g in self.goal) + "))\n"
        if self.minimize_cost:
            yield "  (:metric minimize (total-cost))\n"
        yield ")\n"

    def pddl_bytes(self) -> int:
        """The size of :meth:`to_pddl`'s text: its parts but the function table exactly, the
        table by its length times its first entries' mean (its entries are alike)."""
        head = sum(len(piece) for piece in self.pddl_lines(functions=False))
        sample = [_fact(k, v) for k, v in islice(self.functions.items(), 64)]
        return head + (round(sum(map(len, sample)) / len(sample) * len(self.functions))
                       if sample else 0)


def _fact(key: FunctionKey, value: float) -> str:
    fname, args = key
    return f"    (= ({' '.join((fname, *args))}) {pddl_number(value)})\n"


def pddl_number(value: float) -> str:
    return str(int(value)) if float(value).is_integer() else str(value)
