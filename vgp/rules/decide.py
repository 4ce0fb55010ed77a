"""The rules' decision at a goal, operator or bindings choice, for both engines.

The rules whose ``:choice`` is the choice point's apply in file order, by kind (the
semantics are :mod:`vgp.rules.policy`'s):

- every **select**, while more than one candidate is left, keeps the candidates it matches
  and satisfies (with a key: those of the best key); one that would keep none is skipped.
  With ``by`` (a bindings choice over several operators' instances at once) the selects
  narrow each operator's instances apart, as where the operator is chosen first;
- every **reject** drops the candidates it matches and satisfies;
- the **prefer** rules order the survivors, the first prefer the primary key; a candidate a
  prefer does not apply to comes after those it applies to.

A rule has fired at a decision where it applied (for a select: and was not skipped).

An engine plugs in a :class:`Space`: how a rule is tested against its *parts*. A part is one
candidate where the space is ``singles`` (the ground engine's lists of goals, operators,
actions), else a set of candidates (the lifted engine's groups of operator instances or
pending goals), which only a search could count. So the two differ where counting would be
needed:

- singles: the survivors are ordered whole; every prefer is evaluated on every survivor
  and fires where it applies to one; ties go to the ``tiebreak`` order (the fallback's);
- sets: only the head of the order is found; each prefer narrows the parts to the
  candidates of its best key, while more than one candidate is left, and fires where it
  applies to one of those (so it fires only where it could change the head). The rest of
  the order is the engine's to find when asked for (:func:`ordered`). A reject's firing is
  not counted: whether it dropped anything is not known.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable, Sequence
from dataclasses import dataclass
from typing import Generic, Protocol, TypeVar

from vgp.rules.ast import Action, Choice, Rule

P = TypeVar("P")
Key = tuple[float, ...]  # a rule's key for a candidate, lexicographic, least best


@dataclass(frozen=True)
class Fired:
    rule: str
    effect: str  # e.g. "kept 1 of 5", "dropped 2", "ordered", "apply", "defer"


@dataclass(frozen=True)
class ChoiceRules:
    """A choice point's select, reject and prefer rules, each in file order."""

    selects: tuple[Rule, ...]
    rejects: tuple[Rule, ...]
    prefers: tuple[Rule, ...]

    @classmethod
    def of(cls, rules: Iterable[Rule], choice: Choice) -> ChoiceRules:
        mine = [r for r in rules if r.choice is choice]
        return cls(*(tuple(r for r in mine if r.action is a)
                     for a in (Action.SELECT, Action.REJECT, Action.PREFER)))


class Space(Protocol[P]):
    """How one engine tests rules against the parts of one decision."""

    @property
    def singles(self) -> bool:
        """Every part is one candidate."""

    def many(self, parts: list[P]) -> bool:
        """More than one candidate in ``parts``."""

    def select(self, rule: Rule, parts: list[P]) -> list[tuple[Key, P]]:
        """The parts holding candidates ``rule`` matches and satisfies, each narrowed to
        them, with its best key over them (``()`` for a rule without a key), in order."""

    def reject(self, rule: Rule, parts: list[P]) -> list[P]:
        """``parts`` without the candidates ``rule`` matches and satisfies."""

    def prefer(self, rule: Rule, parts: list[P]) -> list[tuple[Key, P]] | None:
        """Per part in order: ``(0, *key)`` and the part narrowed to the candidates where
        ``rule`` applies with that (best) key, or ``(1,)`` and the part as it is where it
        applies to none; None where the rule applies to no part."""


@dataclass
class Decided(Generic[P]):
    live: list[P]  # the parts the selects and rejects left, as given
    order: list[P]  # singles: ``live`` in the rules' order; sets: the head's parts
    fired: list[Fired]


def decide(space: Space[P], rules: ChoiceRules, parts: list[P], firings: dict[str, int],
           by: Callable[[P], Hashable] | None = None,
           tiebreak: Callable[[list[P]], list[P]] | None = None) -> Decided[P]:
    """The rules' decision over ``parts``; each rule that fires is counted in ``firings``
    as it fires. ``by``: the operator of a part, where selects narrow each operator's
    instances apart; ``tiebreak``: the parts in the order that breaks the prefers' ties
    (singles only; asked for only where there are ties)."""
    fired: list[Fired] = []

    def fire(r: Rule, effect: str) -> None:
        firings[r.name] += 1
        fired.append(Fired(r.name, effect))

    live = parts
    if rules.selects:
        pools = [parts] if by is None else _apart(parts, by)
        live = [p for pool in pools for p in _selected(space, rules.selects, pool, fire)]
    for r in rules.rejects:
        if not live:
            break
        kept = space.reject(r, live)
        if space.singles and len(kept) < len(live):
            fire(r, f"dropped {len(live) - len(kept)}")
        live = kept
    order = live
    keys: list[list[Key]] = [[] for _ in live] if space.singles else []
    if (len(live) > 1) if space.singles else (bool(rules.prefers) and space.many(live)):
        for n, r in enumerate(rules.prefers):
            if n and not space.singles and not space.many(order):
                break  # one candidate left: the later prefers cannot change it
            scored = space.prefer(r, order)
            if scored is None:
                continue
            if any(k[0] == 0.0 for k, _ in scored):
                fire(r, "ordered")
            if space.singles:  # every survivor keeps its key, for the whole order
                for row, (k, _) in zip(keys, scored, strict=True):
                    row.append(k)
            else:  # the head narrows to the best key
                best = min(k for k, _ in scored)
                order = [p for k, p in scored if k == best]
        if space.singles:
            order = ordered(live, [tuple(row) for row in keys], tiebreak)
    return Decided(live, order, fired)


def _apart(parts: list[P], by: Callable[[P], Hashable]) -> list[list[P]]:
    """``parts`` by operator, in the order operators first come (one list: ``parts``)."""
    ops = dict.fromkeys(map(by, parts))
    return [parts] if len(ops) <= 1 else [[p for p in parts if by(p) == op] for op in ops]


def _selected(space: Space[P], selects: Sequence[Rule], live: list[P],
              fire: Callable[[Rule, str], None]) -> list[P]:
    """``live`` narrowed by the select rules (see :func:`decide`)."""
    many: bool | None = None  # more than one candidate in ``live`` (None: not known)
    for r in selects:
        if many is None:
            many = space.many(live)
        if not many:
            break
        scored = space.select(r, live)
        if not scored:
            continue  # it would keep none: skipped
        best = min(k for k, _ in scored)
        kept = [p for k, p in scored if k == best]
        fire(r, f"kept {len(kept)} of {len(live)}" if space.singles else "kept")
        live, many = kept, None
    return live


def ordered(items: list[P], keys: list[tuple[Key, ...]],
            tiebreak: Callable[[list[P]], list[P]] | None = None) -> list[P]:
    """``items`` in the order of their prefer keys (``keys[j]``: item j's, one per prefer
    rule); ties in ``tiebreak``'s order of the items where given, else as they come."""
    if tiebreak is not None and len(set(keys)) < len(keys):
        rank = {id(x): n for n, x in enumerate(tiebreak(items))}
        at = sorted(range(len(items)), key=lambda j: (keys[j], rank[id(items[j])]))
    else:
        at = sorted(range(len(items)), key=keys.__getitem__)
    return [items[j] for j in at]
