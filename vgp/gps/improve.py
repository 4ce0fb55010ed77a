"""Domain-independent plan improvement on the plan's own states.

``shortcut``: two safe rewrites, repeated to a fixpoint: a segment that returns to an earlier
state is cut (a loop), and a segment that one applicable action also spans is replaced by it
when that is cheaper (e.g. two arm moves in a row become one).

``local_search``: hill climbing over rewrites of the plan's *units* — a unit is a costly action
with the free actions after it (an arm move and the pick it leads to) — with five moves:
delete a chain of units, move a chain elsewhere (reordering independent block moves), swap two
objects between two units (which same-letter block fills which goal cell), rename an object
in a unit and its next use (which temporary cell a displaced block waits in), and, when
asked, split a chain in two through a stopover (a block set down on the way). A
rewritten plan rarely replays as it stands (an arm move still starts where the arm used to
be), so it is *repaired* while replayed: an inapplicable action whose effects already hold is
dropped; otherwise the cheapest applicable action of the same operator with the same effects
replaces it. A candidate counts only when the repaired plan reaches the goal in the engine's
own replay, so every accepted rewrite is a valid plan; the CLI validates it again.
"""

from __future__ import annotations

import random
import time
from bisect import bisect_right
from collections.abc import Iterator
from dataclasses import dataclass, field

from vgp.gps.ground import GroundTask
from vgp.gps.search import applicable


def _cost(gt: GroundTask, i: int) -> int:
    return gt.actions[i].cost if gt.task.has_costs else 1


def plan_cost(gt: GroundTask, steps: list[int]) -> int:
    return sum(_cost(gt, i) for i in steps)


def replays(gt: GroundTask, steps: list[int]) -> bool:
    """Whether ``steps`` is applicable from the initial state and reaches the goal."""
    s = gt.init
    for i in steps:
        if not gt.applicable(s, i):
            return False
        s = gt.apply(s, i)
    return gt.is_goal(s)


def shortcut(gt: GroundTask, steps: list[int], deadline: float | None = None) -> list[int]:
    """Cut loops and replace a segment by one cheaper action spanning it, to a fixpoint.

    The spanning action is looked up, not searched for: with a Zobrist hash of the plan's
    states, an action that deletes only preconditions and adds only new facts turns hash
    ``h`` into ``h ^ z(action)``, so for each later state the one hash ``h_k ^ h_j`` names the
    candidates, checked by applying them. Actions of other shapes are tried one by one."""
    plan = list(steps)
    zob = _Zobrist.of(gt)
    changed = True
    while changed:
        changed = False
        states = [gt.init]
        for i in plan:
            states.append(gt.apply(states[-1], i))
        hashes = [zob.hash(s) for s in states]
        last = {s: k for k, s in enumerate(states)}
        last_of_hash = {h: k for k, h in enumerate(hashes)}
        prefix = [0]
        for i in plan:
            prefix.append(prefix[-1] + _cost(gt, i))
        for k, s in enumerate(states):
            if deadline is not None and time.monotonic() > deadline:
                return plan
            j = last[s]
            if j > k:  # a loop back to this state
                plan = plan[:k] + plan[j:]
                changed = True
                break
            found: list[tuple[int, int, int]] = []  # (saving, j, action)
            hk = hashes[k]
            for h, j in last_of_hash.items():
                if j <= k + 1:
                    continue
                for a in zob.by_z.get(hk ^ h, ()):
                    if gt.applicable(s, a) and gt.apply(s, a) == states[j]:
                        found.append((prefix[j] - prefix[k] - _cost(gt, a), j, a))
            for a in zob.irregular:
                if gt.applicable(s, a):
                    j = last.get(gt.apply(s, a), -1)
                    if j > k + 1:
                        found.append((prefix[j] - prefix[k] - _cost(gt, a), j, a))
            best = max((f[0] for f in found), default=0)
            if best > 0:
                ties = [f for f in found if f[0] == best]
                if len(ties) > 1:  # the first in applicable order, as a scan would take
                    order = {a: n for n, a in enumerate(applicable(gt, s))}
                    ties.sort(key=lambda f: order[f[2]])
                _, j, a = ties[0]
                plan = [*plan[:k], a, *plan[j:]]
                changed = True
                break
    return plan


@dataclass
class _Zobrist:
    """Random 64-bit keys per fact (seeded: the same on every run); the hash of a state is
    the XOR of its facts' keys. ``by_z``: regular actions (deleting only preconditions,
    adding only facts that are not preconditions) by the XOR of their effects' keys."""

    keys: list[int]
    by_z: dict[int, list[int]]
    irregular: list[int]

    @staticmethod
    def of(gt: GroundTask) -> _Zobrist:
        cached = gt.cache.get("zobrist")
        if cached is None:
            rng = random.Random(0)
            keys = [rng.getrandbits(64) for _ in gt.facts]
            by_z: dict[int, list[int]] = {}
            irregular: list[int] = []
            for i, a in enumerate(gt.actions):
                if a.delete <= a.pre and not (a.add & a.pre) and a.add:
                    z = 0
                    for f in a.add | a.delete:
                        z ^= keys[f]
                    by_z.setdefault(z, []).append(i)
                else:
                    irregular.append(i)
            cached = gt.cache["zobrist"] = _Zobrist(keys, by_z, irregular)
        assert isinstance(cached, _Zobrist)
        return cached

    def hash(self, state: frozenset[int]) -> int:
        h = 0
        for f in state:
            h ^= self.keys[f]
        return h


SKIP = -1


class Repairer:
    """Replays action sequences with local repair, over one ground task. States are bit sets
    (Python ints, bit f = fact f) here: replay is the inner loop of the local search."""

    def __init__(self, gt: GroundTask) -> None:
        self.gt = gt
        self.costs = [_cost(gt, i) for i in range(len(gt.actions))]

        def mask(facts: frozenset[int]) -> int:
            m = 0
            for f in facts:
                m |= 1 << f
            return m

        self.pre = [mask(a.pre) for a in gt.actions]
        self.neg = [mask(a.neg) for a in gt.actions]
        self.add = [mask(a.add) for a in gt.actions]
        self.keep = [~mask(a.delete) for a in gt.actions]
        self.goal = mask(gt.goal)
        self.goal_neg = mask(gt.goal_neg)
        self.init = mask(gt.init)
        self.by_sig: dict[tuple[str, tuple[str, ...]], int] = {}
        same: dict[tuple[str, frozenset[int]], list[int]] = {}
        for i, a in enumerate(gt.actions):
            self.by_sig[(a.name, a.args)] = i
            same.setdefault((a.name, a.add), []).append(i)
        # Actions with the same operator and effects, cheapest first, and the facts that
        # decide which of them is applicable: a repair depends on those facts only.
        self.group: list[int] = [0] * len(gt.actions)
        self.groups: list[tuple[list[int], int]] = []
        for members in same.values():
            members.sort(key=lambda i: (self.costs[i], i))
            relevant = 0
            for i in members:
                self.group[i] = len(self.groups)
                relevant |= self.pre[i] | self.neg[i]
            self.groups.append((members, relevant))
        self._fixes: dict[tuple[int, int], int | None] = {}
        self.by_type: dict[str | None, list[str]] = {}
        for o, t in gt.task.objects.items():
            self.by_type.setdefault(t, []).append(o)

    def state(self, facts: frozenset[int]) -> int:
        m = 0
        for f in facts:
            m |= 1 << f
        return m

    def is_goal(self, s: int) -> bool:
        return s & self.goal == self.goal and not s & self.goal_neg

    def fix(self, s: int, i: int) -> int | None:
        """``i`` if applicable in ``s``; else SKIP when its effects hold already, else the
        cheapest applicable action of the same operator and effects, else None."""
        pre = self.pre[i]
        if s & pre == pre and not s & self.neg[i]:
            return i
        if s & self.add[i] == self.add[i]:
            return SKIP
        g = self.group[i]
        members, relevant = self.groups[g]
        key = (g, s & relevant)
        got = self._fixes.get(key, SKIP)
        if got == SKIP:
            got = None
            for j in members:
                pj = self.pre[j]
                if s & pj == pj and not s & self.neg[j]:
                    got = j
                    break
            self._fixes[key] = got
        return got

    def substitute(self, seg: list[int], mapping: dict[str, str]) -> list[int] | None:
        """``seg`` with its actions' arguments mapped, or None when one such action was not
        grounded (it can never apply)."""
        out = []
        for i in seg:
            a = self.gt.actions[i]
            j = self.by_sig.get((a.name, tuple(mapping.get(x, x) for x in a.args)))
            if j is None:
                return None
            out.append(j)
        return out


@dataclass
class Base:
    """The incumbent with its states and prefix costs, so that a rewrite replays only the
    part it changes and stops as soon as it rejoins the incumbent's states."""

    steps: list[int]
    states: list[int]
    prefix: list[int]

    @classmethod
    def of(cls, rp: Repairer, steps: list[int]) -> Base:
        """The base for ``steps`` with its loops cut (a return to an earlier state, e.g. a
        free pick and place of the same block, costs nothing but blocks the unit moves)."""
        out: list[int] = []
        states = [rp.init]
        prefix = [0]
        seen = {rp.init: 0}
        for i in steps:
            s = (states[-1] & rp.keep[i]) | rp.add[i]
            k = seen.get(s)
            if k is not None:
                del out[k:], states[k + 1:], prefix[k + 1:]
                seen = {t: j for j, t in enumerate(states)}
                continue
            out.append(i)
            states.append(s)
            prefix.append(prefix[-1] + rp.costs[i])
            seen[s] = len(out)
        return cls(out, states, prefix)

    @property
    def cost(self) -> int:
        return self.prefix[-1]


def evaluate(
    rp: Repairer, base: Base, a: int, middle: list[int], b: int, bound: int
) -> tuple[int, list[int]] | None:
    """Cost and steps of ``base.steps[:a] + middle + base.steps[b:]``, repaired, if it is valid
    and cheaper than ``bound``; else None."""
    costs, keep, add, fix = rp.costs, rp.keep, rp.add, rp.fix
    states, steps, prefix = base.states, base.steps, base.prefix
    s = states[a]
    cost = prefix[a]
    out: list[int] = []
    for i in middle:
        j = fix(s, i)
        if j is None:
            return None
        if j == SKIP:
            continue
        s = (s & keep[j]) | add[j]
        cost += costs[j]
        if cost >= bound:
            return None
        out.append(j)
    n = len(steps)
    for k in range(b, n):
        if s == states[k]:  # rejoined the incumbent: the rest is its own, valid
            cost += prefix[n] - prefix[k]
            if cost >= bound:
                return None
            return cost, [*steps[:a], *out, *steps[k:]]
        j = fix(s, steps[k])
        if j is None:
            return None
        if j == SKIP:
            continue
        s = (s & keep[j]) | add[j]
        cost += costs[j]
        if cost >= bound:
            return None
        out.append(j)
    if not rp.is_goal(s):
        return None
    return cost, [*steps[:a], *out]


def units(rp: Repairer, steps: list[int]) -> list[int]:
    """Start index of each unit: a costly action and the free actions after it."""
    starts = [k for k, i in enumerate(steps) if rp.costs[i] > 0 or k == 0]
    return starts or [0]


@dataclass
class SearchStats:
    evaluations: int = 0
    improvements: int = 0
    local_optimum: bool = False  # a full pass over every move found nothing better
    by_kind: dict[str, int] = field(default_factory=dict)  # improvements by kind of move
    kicks: int = 0  # perturbations (iterated local search)
    kicks_kept: int = 0  # ... that led to a cheaper plan


@dataclass(frozen=True)
class Neighbourhood:
    """Which rewrites the local search tries."""

    max_chain: int = 4  # units moved or deleted together
    window: int = 100  # how far (in units) a chain moves, a swap reaches
    stopovers: int = 0  # split a carry through a stopover, this many units away (0: off)


def _moves(
    rp: Repairer, base: Base, u: int, nb: Neighbourhood
) -> Iterator[tuple[str, int, list[int], int]]:
    """Candidate rewrites (kind, a, middle, b) of ``base`` around unit ``u``, in a fixed order."""
    max_chain, window = nb.max_chain, nb.window
    steps = base.steps
    starts = units(rp, steps)
    bounds = [*starts, len(steps)]
    nu = len(starts)
    gt = rp.gt
    objs = gt.task.objects

    def args_of(v: int) -> list[str]:
        return list(dict.fromkeys(x for i in steps[bounds[v]:bounds[v + 1]]
                                  for x in gt.actions[i].args))

    # 1. delete a chain of units
    for length in range(1, min(max_chain, nu - u) + 1):
        yield "delete", bounds[u], [], bounds[u + length]
    # 2. move a chain of units elsewhere (within ``window`` units)
    for length in range(1, min(max_chain, nu - u) + 1):
        chain = steps[bounds[u]:bounds[u + length]]
        for v in range(max(0, u - window), min(nu - length, u + window) + 1):
            if v < u:  # the chain goes before unit v
                yield "move", bounds[v], [*chain, *steps[bounds[v]:bounds[u]]], bounds[u + length]
            elif v > u:  # after unit v + length - 1 (of the plan without the chain)
                end = bounds[v + length]
                yield "move", bounds[u], [*steps[bounds[u + length]:end], *chain], end
    # 3. swap two objects of one type between unit u and a later unit
    seg_u = steps[bounds[u]:bounds[u + 1]]
    args_u = args_of(u)
    for v in range(u + 1, min(nu, u + 1 + 2 * window)):
        seg_v = steps[bounds[v]:bounds[v + 1]]
        args_v = args_of(v)
        for x in args_u:
            for y in args_v:
                if x == y or objs.get(x) != objs.get(y) or y in args_u or x in args_v:
                    continue
                new_u = rp.substitute(seg_u, {x: y, y: x})
                new_v = rp.substitute(seg_v, {x: y, y: x})
                if new_u is not None and new_v is not None:
                    yield ("swap", bounds[u], [*new_u, *steps[bounds[u + 1]:bounds[v]], *new_v],
                           bounds[v + 1])
    # 4. rename an object in unit u and in the unit that next uses it
    for x in args_u:
        nxt = next((v for v in range(u + 1, nu) if x in args_of(v)), None)
        if nxt is None:
            continue
        seg_v = steps[bounds[nxt]:bounds[nxt + 1]]
        for y in rp.by_type.get(objs.get(x), []):
            if y == x:
                continue
            new_u = rp.substitute(seg_u, {x: y})
            new_v = rp.substitute(seg_v, {x: y})
            if new_u is not None and new_v is not None:
                yield ("rename", bounds[u], [*new_u, *steps[bounds[u + 1]:bounds[nxt]], *new_v],
                       bounds[nxt + 1])
    # 5. split the chain starting at unit u in two through a stopover object t: the first
    # part ends at t instead of y, the second starts from t instead of x (a block set down
    # on the way, to be fetched later); one part moves up to ``stopovers`` units away
    if nb.stopovers <= 0:
        return
    for length in range(1, min(max_chain, nu - u) + 1):
        chain = steps[bounds[u]:bounds[u + length]]
        names = list(dict.fromkeys(x for i in chain for x in gt.actions[i].args))
        for x in names:
            for y in names:
                if x == y or objs.get(x) != objs.get(y):
                    continue
                for t in rp.by_type.get(objs.get(x), []):
                    if t in names:
                        continue
                    first = rp.substitute(chain, {y: t})
                    second = rp.substitute(chain, {x: t})
                    if first is None or second is None:
                        continue
                    lo, hi = bounds[u], bounds[u + length]
                    for v in range(max(0, u - nb.stopovers), u):  # first part moves up
                        yield ("stopover", bounds[v],
                               [*first, *steps[bounds[v]:lo], *second], hi)
                    for v in range(u + length + 1, min(nu, u + length + nb.stopovers) + 1):
                        yield ("stopover", lo, [*first, *steps[hi:bounds[v]], *second],
                               bounds[v])


def _climb(
    rp: Repairer, base: Base, st: SearchStats, dirty: set[int] | None, deadline: float | None,
    budget: int | None, nb: Neighbourhood,
) -> tuple[Base, bool]:
    """First-improvement hill climbing from ``base``; ``dirty``: the unit indices whose moves
    may improve (None: all). A unit whose moves found nothing is clean until a rewrite
    touches it or its neighbours (don't-look bits), so a climb after a small perturbation
    costs little."""
    starts = units(rp, base.steps)
    todo = set(range(len(starts))) if dirty is None else {u for u in dirty if u < len(starts)}
    while todo:
        u = min(todo)
        todo.discard(u)
        for kind, a, middle, b in _moves(rp, base, u, nb):
            if budget is not None and st.evaluations >= budget:
                return base, False
            st.evaluations += 1
            if st.evaluations % 64 == 0 and deadline is not None and time.monotonic() > deadline:
                return base, False
            got = evaluate(rp, base, a, middle, b, base.cost)
            if got is None:
                continue
            old = base.steps
            old_n = len(old)
            base = Base.of(rp, got[1])
            st.improvements += 1
            st.by_kind[kind] = st.by_kind.get(kind, 0) + 1
            # The units at both ends of the rewritten span, two either side, become dirty (a
            # chain moved far leaves the units it passed over as they were); dirty units
            # after the span keep their state, shifted by the change in unit count.
            common = 0
            new = base.steps
            n = len(new)
            while common < min(n - a, old_n - a) and new[n - 1 - common] == old[old_n - 1 - common]:
                common += 1
            new_starts = units(rp, new)
            u_lo = bisect_right(new_starts, a) - 1
            u_hi = bisect_right(new_starts, max(a, n - common - 1)) - 1
            shift = len(new_starts) - len(starts)
            todo = {v for v in todo if v < u_lo} | {
                v + shift for v in todo if v + shift > u_hi}
            todo |= set(range(u_lo - 2, u_lo + 3)) | set(range(u_hi - 2, u_hi + 3))
            todo = {v for v in todo if 0 <= v < len(new_starts)}
            starts = new_starts
            break
    return base, True


def local_search(
    gt: GroundTask, steps: list[int], deadline: float | None = None,
    budget: int | None = None, nb: Neighbourhood = Neighbourhood(),
    repairer: Repairer | None = None, stats: SearchStats | None = None,
) -> list[int]:
    """Hill climbing over the unit rewrites until no rewrite is cheaper, the ``budget`` of
    evaluated rewrites is spent, or the deadline. Deterministic: the moves are tried in a
    fixed order, so a run that ends at a local optimum or at the budget gives the same plan
    whatever the load; only the deadline depends on the clock."""
    rp = repairer or Repairer(gt)
    st = stats if stats is not None else SearchStats()
    best, st.local_optimum = _climb(rp, Base.of(rp, steps), st, None, deadline, budget, nb)
    return best.steps


def _perturb(rp: Repairer, base: Base, rng: random.Random, st: SearchStats, nb: Neighbourhood,
             strength: int = 2, tries: int = 8) -> tuple[Base, set[int]] | None:
    """``strength`` random valid rewrites of any cost (moves, swaps, renames of a random
    unit), and the units they touched; their evaluations count against the budget."""
    dirty: set[int] = set()
    for _ in range(strength):
        nu = len(units(rp, base.steps))
        for _ in range(tries):
            u = rng.randrange(nu)
            cands = [m for m in _moves(rp, base, u, nb) if m[0] != "delete"]
            rng.shuffle(cands)
            got = None
            for _, a, mid, b in cands:
                st.evaluations += 1
                got = evaluate(rp, base, a, mid, b, 1 << 62)
                if got is not None and got[1] != base.steps:
                    break
                got = None
            if got is not None:
                starts = units(rp, got[1])
                lo = bisect_right(starts, a) - 1
                hi = bisect_right(starts, max(a, len(got[1]) - (len(base.steps) - b) - 1)) - 1
                dirty |= set(range(lo - 2, lo + 3)) | set(range(hi - 2, hi + 3))
                base = Base.of(rp, got[1])
                break
        else:
            return None
    return base, {u for u in dirty if u >= 0}


def iterated_local_search(
    gt: GroundTask, steps: list[int], deadline: float | None = None,
    budget: int | None = None, seed: int = 0, patience: int | None = None,
    nb: Neighbourhood = Neighbourhood(), repairer: Repairer | None = None,
    stats: SearchStats | None = None,
) -> list[int]:
    """Hill climbing, then rounds of (perturb the best plan, climb again, keep it if cheaper)
    until ``patience`` rounds in a row found nothing cheaper, the budget or the deadline. The
    perturbations come from ``seed``: same seed, same budget, same plan."""
    rp = repairer or Repairer(gt)
    st = stats if stats is not None else SearchStats()
    best = Base.of(rp, steps)
    rng = random.Random(seed)
    dirty: set[int] | None = None
    cur = best
    idle = 0
    while patience is None or idle <= patience:
        cur, finished = _climb(rp, cur, st, dirty, deadline, budget, nb)
        if cur.cost < best.cost:
            best = cur
            idle = 0
        else:
            idle += 1
        if not finished:
            return best.steps
        if dirty is None:
            st.local_optimum = True
        elif cur is best:
            st.kicks_kept += 1
        kicked = _perturb(rp, best, rng, st, nb)
        if kicked is None:
            return best.steps
        st.kicks += 1
        cur, dirty = kicked
    return best.steps
