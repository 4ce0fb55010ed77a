"""Hand-written heuristics for the restricted block relocation problem, in plain Python.

Yardsticks for ``bench/brp.py``, not part of vgp: what code that knows the problem (stacks
as lists, no planner, no rules, no PDDL) reaches and how fast, on the same machine and in the
same language as the engine. Both search over the destinations of the topmost blocker of the
next container (the only choice the restricted variant leaves) and judge a state by playing
min-max (:func:`vgp.model.brp.min_max_order`) from it to the end:

- ``pilot``: the pilot method (Duin & Voss 1999; for the BRP, Tricoire, Scagnetti & Beham
  2018): at every relocation, each destination is tried and the one whose min-max completion
  is cheapest is taken (ties: min-max's own order);
- ``beam``: beam search over the relocations, the ``width`` best states of each depth kept
  by cost so far + their min-max completion (ties: min-max's order), duplicates dropped.
"""

from __future__ import annotations

from collections.abc import Sequence

from vgp.model.brp import min_max_order

Piles = list[list[int]]


def retrieve(piles: Piles, k: int) -> tuple[int, int | None]:
    """Retrieve ``k``, ``k + 1``, ... while each is on top; then (the next container, its
    stack), or (k, None) when the bay is empty."""
    while any(piles):
        s = next(i for i, p in enumerate(piles) if k in p)
        if piles[s][-1] != k:
            return k, s
        piles[s].pop()
        k += 1
    return k, None


def completion(piles: Piles, k: int, max_height: int) -> int:
    """Relocations of min-max from this state to the end (on a copy)."""
    piles = [list(p) for p in piles]
    moves = 0
    k, s = retrieve(piles, k)
    while s is not None:
        piles[min_max_order(piles, s, max_height)[0]].append(piles[s].pop())
        moves += 1
        k, s = retrieve(piles, k)
    return moves


def pilot(stacks: Sequence[Sequence[int]], max_height: int) -> int:
    """Relocations of the pilot method with min-max as its pilot heuristic."""
    piles = [list(p) for p in stacks]
    moves = 0
    k, s = retrieve(piles, 1)
    while s is not None:
        order = min_max_order(piles, s, max_height)
        b = piles[s].pop()
        best: tuple[int, int] | None = None
        for j in order:
            piles[j].append(b)
            v = completion(piles, k, max_height)
            piles[j].pop()
            if best is None or v < best[0]:
                best = (v, j)
        if best is None:
            raise ValueError("no stack has room for a relocation")
        piles[best[1]].append(b)
        moves += 1
        k, s = retrieve(piles, k)
    return moves


def beam(stacks: Sequence[Sequence[int]], max_height: int, width: int) -> int:
    """Relocations of beam search of the given width, judged by cost + min-max completion."""
    start = [list(p) for p in stacks]
    k, s = retrieve(start, 1)
    layer: list[tuple[Piles, int, int | None]] = [(start, k, s)]
    depth = 0
    while True:
        done = [st for st in layer if st[2] is None]
        if done:  # every state of a layer has made the same number of moves
            return depth
        scored: list[tuple[int, int, int, Piles, int, int | None]] = []
        for i, (piles, k, s) in enumerate(layer):
            assert s is not None
            for rank, j in enumerate(min_max_order(piles, s, max_height)):
                child = [list(p) for p in piles]
                child[j].append(child[s].pop())
                k2, s2 = retrieve(child, k)
                scored.append((completion(child, k2, max_height), i, rank, child, k2, s2))
        if not scored:
            raise ValueError("no stack has room for a relocation")
        scored.sort(key=lambda t: t[:3])
        seen: set[tuple[tuple[int, ...], ...]] = set()
        layer = []
        for _, _, _, child, k2, s2 in scored:
            key = tuple(tuple(p) for p in child)
            if key not in seen:
                seen.add(key)
                layer.append((child, k2, s2))
                if len(layer) == width:
                    break
        depth += 1
