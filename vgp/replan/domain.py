"""Domain adapters: what the monitoring loop and the replanner need to know of a domain.

An adapter wraps one scenario and gives, on the world-model types of :mod:`vgp.replan.world`:
the initial state; ``apply`` (one plan step on a state, :class:`ActionError` when the step is
not applicable — the loop checks every plan this way, symbolically, instead of through
unified-planning's validator, whose import alone takes 2 s); the goal test; planning from a
state to the scenario's goal or to a target state (repair); arm travel of a step; a canonical
key of a state (same-letter blocks are interchangeable, so the grid of letters is canonical)
with a similarity distance between keys; ``dm`` between an expected and an observed state;
and the key of the problem (its goal), under which the plan base files the paths it learns.

Planning goes through :func:`plan_data`, the one place that calls the engine, so switching to
a cached-grounding planner handle is a one-line change there.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vgp.errors import PlanningError, VgpError
from vgp.model.mixed_pieces import MixedPiecesScenario, cell_name, grid_cells, parse_cell_name
from vgp.model.plan import Action
from vgp.model.port import Cell as PortCell
from vgp.model.port import CostModel, PortScenario, PortState
from vgp.model.problem import Atom, ProblemData
from vgp.replan import effort
from vgp.replan.world import MixedState, State


class ActionError(VgpError):
    """A plan step that is not applicable in the state it is applied to."""


@dataclass
class PlanResult:
    """A plan from the engine (not validated by unified-planning: the loop replays it)."""

    status: str  # as vgp.planning.Status: solved | unsolvable | gave-up | timeout | error
    plan: list[Action] = field(default_factory=list)
    cost: float = 0.0  # the domain's metric, as the engine counts it
    time_s: float = 0.0  # modelled from the engine's counts (vgp.replan.effort): no clock
    nodes: int = 0
    message: str = ""
    decisions: int = 0  # the engine's choices, what time_s is modelled from
    wall_s: float = 0.0  # measured, for reports only

    @property
    def solved(self) -> bool:
        return self.status == "solved"


# ---- the planner -----------------------------------------------------------------------------


@functools.cache
def _session() -> Any:
    """The replanner's planning session, one per process: rule files and the groundings of
    earlier calls are kept, so a replan from a new state of the same scenario skips
    grounding."""
    from vgp.planning import PlanningSession

    return PlanningSession(cache_groundings=True)


def plan_data(domain_path: Path, data: ProblemData, time_limit: float | None,
              anytime: bool = False, budget: int | None = None) -> PlanResult:
    """Plan ``data`` through the one planning path with ``vgp solve``'s options (the domain's
    rules), minus validation: the loop replays every plan on its own state. ``budget``: an
    anytime improvement bounded by rewrites or expansions, ``time_limit`` only a safety net.
    ``time_s`` is left for the caller to model; ``wall_s`` is measured."""
    from vgp.planning import PlanOptions, Problem, plan

    start = time.monotonic()
    options = PlanOptions(time_limit=time_limit, anytime=anytime, anytime_budget=budget,
                          validate=False, bound=False)  # a decision's milliseconds
    out = plan(Problem.from_data(domain_path, data), options, _session())
    wall = time.monotonic() - start
    choices = effort.decisions(out.extra.get("decisions"), out.nodes)
    if out.solved:
        return PlanResult("solved", list(out.plan), float(out.cost or 0), 0.0, out.nodes or 0,
                          decisions=choices, wall_s=wall)
    return PlanResult(str(out.status), [], 0.0, 0.0, out.nodes or 0, out.message,
                      decisions=choices, wall_s=wall)


def prepare_planning(domain_path: Path, data: ProblemData, time_limit: float | None) -> None:
    """What the first planner call would do, done now: the planner's imports, the domain read
    and checked, its rule file loaded and compiled into a policy, ``data`` grounded into the
    session's cache (a later state's task is rebased on it), so that the first replanning
    decision costs what the later ones do."""
    from vgp.planning import PlanOptions, Problem, plan

    # One plan from the start, its outcome dropped: besides loading and grounding, the
    # rules' generated join code is compiled on first use, inside the first search.
    plan(Problem.from_data(domain_path, data),
         PlanOptions(time_limit=time_limit, validate=False, bound=False), _session())


# ---- the adapter interface ---------------------------------------------------------------------


class Adapter:
    """Base of the domain adapters; the subclasses fill in the domain's rules."""

    domain: str = ""
    scenario: Any

    def initial(self) -> State:
        raise NotImplementedError

    def apply(self, state: State, action: Action) -> State:
        """The state after ``action``; :class:`ActionError` when it is not applicable."""
        raise NotImplementedError

    def travel_mm(self, state: State, action: Action) -> float:
        """Arm travel of ``action`` from ``state`` [mm] (what the policies are compared by)."""
        raise NotImplementedError

    def goal_reached(self, state: State) -> bool:
        raise NotImplementedError

    def problem(self, state: State, target: State | None) -> ProblemData:
        raise NotImplementedError

    def key(self, state: State) -> str:
        """Canonical text of a state: equal keys, equal states (same letters interchangeable)."""
        raise NotImplementedError

    def decode(self, key: str) -> State:
        """Inverse of :meth:`key`."""
        raise NotImplementedError

    def key_distance(self, a: str, b: str) -> float:
        """How far apart two states are, for similarity retrieval (0 only for equal keys)."""
        raise NotImplementedError

    def dm(self, expected: State, observed: State) -> float:
        """The paper's distance metric between the expected and the observed world model."""
        raise NotImplementedError

    @property
    def problem_key(self) -> str:
        """Identifies the task (board or port and goal), not the start state."""
        raise NotImplementedError

    @property
    def domain_path(self) -> Path:
        from vgp.planning import domain_file

        return domain_file(self.domain)

    # ---- shared

    def prepare(self, time_limit: float | None = 10.0) -> None:
        """Load, ground and plan once before the episode's clock runs
        (:func:`prepare_planning`); nothing is kept but what the session caches."""
        start = self.initial()
        if not self.goal_reached(start):
            prepare_planning(self.domain_path, self.problem(start, None), time_limit)

    def plan(self, state: State, target: State | None = None,
             time_limit: float | None = 10.0, anytime: bool = False) -> PlanResult:
        """A plan from ``state`` to the scenario's goal (``target`` None) or to ``target``;
        ``anytime`` keeps improving it for the budget standing for ``time_limit`` seconds
        (:func:`vgp.replan.effort.improve_budget`). ``time_s`` is the modelled planning time
        (:mod:`vgp.replan.effort`): the same on any machine."""
        if target is None and self.goal_reached(state):
            return PlanResult("solved")
        if target is not None and self.key(state) == self.key(target):
            return PlanResult("solved")
        if target is not None:
            start = time.monotonic()
            direct = self.direct_repair(state, target)
            if direct is not None:  # read off the difference: no search, nothing charged
                return PlanResult("solved", direct, self.run(state, direct)[1],
                                  wall_s=time.monotonic() - start)
        try:
            data = self.problem(state, target)
        except PlanningError as e:
            return PlanResult("unsolvable", message=str(e))
        budget = None
        if anytime and time_limit is not None:
            budget = effort.improve_budget(self.domain, time_limit)
            time_limit = effort.improve_clock(time_limit)  # the budget ends it; this, a runaway
        res = plan_data(self.domain_path, data, time_limit, anytime, budget)
        res.time_s = effort.planning_s(self.domain, res.decisions)
        if res.solved and target is not None:
            res.plan = self.finish_at(state, res.plan, target)
        return res

    def finish_at(self, state: State, plan: list[Action], target: State) -> list[Action]:
        """Complete a repair plan so that it ends exactly in ``target`` (default: as is)."""
        return plan

    def direct_repair(self, state: State, target: State) -> list[Action] | None:
        """A repair read off the difference, without search, when the domain knows one
        (default: none; the planner then repairs)."""
        return None

    def join(self, first: Sequence[Action], rest: Sequence[Action]) -> list[Action]:
        """``first`` then ``rest``, simplified where the domain allows (default: concatenated)."""
        return [*first, *rest]

    def run(self, state: State, actions: Sequence[Action]) -> tuple[list[State], float]:
        """The states along ``actions`` (``state`` first) and their travel [mm]."""
        states, travel = [state], 0.0
        for i, a in enumerate(actions):
            try:
                travel += self.travel_mm(states[-1], a)
                states.append(self.apply(states[-1], a))
            except ActionError as e:
                raise ActionError(f"step {i + 1} {a}: {e}") from None
        return states, travel

    def reaches_goal(self, state: State, actions: Sequence[Action]) -> float | None:
        """Travel [mm] of ``actions`` when they are applicable and end at the goal, else None."""
        try:
            states, travel = self.run(state, actions)
        except ActionError:
            return None
        return travel if self.goal_reached(states[-1]) else None

    def describe(self, state: State) -> str:
        return self.key(state)


def _digest(text: str) -> str:
    return hashlib.sha1(text.encode("utf-8")).hexdigest()[:16]


# ---- mixed pieces ------------------------------------------------------------------------------


class MixedAdapter(Adapter):
    """Mixed pieces: the grid of letters, the arm's cell, the held letter."""

    domain = "mixed_pieces"
    scenario: MixedPiecesScenario

    def __init__(self, scenario: MixedPiecesScenario) -> None:
        self.scenario = scenario

    def initial(self) -> MixedState:
        return MixedState(self.scenario.initial, self.scenario.arm, None)

    @staticmethod
    def _mixed(state: State) -> MixedState:
        if not isinstance(state, MixedState):
            raise ActionError(f"not a mixed-pieces state: {type(state).__name__}")
        return state

    def apply(self, state: State, action: Action) -> MixedState:
        s = self._mixed(state)
        try:
            cells = [parse_cell_name(x) for x in action.args if x.startswith("c-")]
        except ValueError as e:
            raise ActionError(str(e)) from None
        sc = self.scenario
        for r, c in cells:
            if not (0 <= r < sc.rows and 0 <= c < sc.cols):
                raise ActionError(f"cell {cell_name((r, c))} is off the board")
        if action.name == "move-arm" and len(cells) == 2:
            if s.arm != cells[0]:
                raise ActionError(f"the arm is at {cell_name(s.arm)}, not {action.args[0]}")
            if cells[0] == cells[1]:
                raise ActionError("a move to the cell the arm is in")
            return MixedState(s.grid, cells[1], s.held)
        if action.name in ("pick", "place") and len(action.args) == 2 and len(cells) == 1:
            letter, cell = action.args[0].upper(), cells[0]
            if s.arm != cell:
                raise ActionError(f"the arm is at {cell_name(s.arm)}, not {action.args[1]}")
            here = s.grid[cell[0]][cell[1]]
            if action.name == "pick":
                if s.held is not None:
                    raise ActionError(f"the hand holds {s.held} already")
                if here != letter:
                    raise ActionError(f"no {letter} in {action.args[1]} (found {here or 'none'})")
                return MixedState(_set(s.grid, cell, None), s.arm, letter)
            if s.held != letter:
                raise ActionError(f"the hand holds {s.held or 'nothing'}, not {letter}")
            if here is not None:
                raise ActionError(f"{action.args[1]} is occupied by {here}")
            return MixedState(_set(s.grid, cell, letter), s.arm, None)
        raise ActionError(f"not a mixed-pieces action: {action}")

    def travel_mm(self, state: State, action: Action) -> float:
        if action.name != "move-arm":
            return 0.0
        a, b = (parse_cell_name(x) for x in action.args)
        return float(self.scenario.move_cost(a, b))

    def goal_reached(self, state: State) -> bool:
        s = self._mixed(state)
        return s.held is None and s.grid == self.scenario.goal

    def problem(self, state: State, target: State | None) -> ProblemData:
        s = self._mixed(state)
        t = None if target is None else self._mixed(target)
        sc = self.scenario if t is None else dataclasses.replace(self.scenario, goal=t.grid)
        data = sc.problem(s.grid, s.arm)
        have = sorted([tok for _, tok in grid_cells(s.grid)] + ([s.held] if s.held else []))
        if t is not None:
            want = sorted([tok for _, tok in grid_cells(t.grid)] + ([t.held] if t.held else []))
            if have != want:
                raise PlanningError("the target state has other blocks than this one")
        if s.held is not None:
            data.init = [a for a in data.init if a != ("hand-empty",)] + [("holding",
                                                                          s.held.lower())]
            if s.held.lower() not in data.objects["letter"]:
                data.objects["letter"] = sorted([*data.objects["letter"], s.held.lower()])
        if t is not None and t.held is not None:
            data.goal = [*data.goal, ("holding", t.held.lower())]
        return data

    def finish_at(self, state: State, plan: list[Action], target: State) -> list[Action]:
        """The planner's goal says nothing of the arm: end with a move to the target's cell."""
        t = self._mixed(target)
        arm = self._mixed(state).arm
        for a in plan:
            if a.name == "move-arm":
                arm = parse_cell_name(a.args[1])
        if arm != t.arm:
            plan = [*plan, Action("move-arm", (cell_name(arm), cell_name(t.arm)))]
        return self.join(plan, [])

    def join(self, first: Sequence[Action], rest: Sequence[Action]) -> list[Action]:
        """Consecutive arm moves become one (straight lines: never longer), a null move none."""
        out: list[Action] = []
        for a in [*first, *rest]:
            if a.name == "move-arm" and out and out[-1].name == "move-arm":
                src = out.pop().args[0]
                if src != a.args[1]:
                    out.append(Action("move-arm", (src, a.args[1])))
            else:
                out.append(a)
        return out

    def key(self, state: State) -> str:
        s = self._mixed(state)
        rows = "/".join("".join(tok or "." for tok in row) for row in s.grid)
        # The board first: the plan base's prefilter compares keys position by position.
        return f"{rows}|{s.held or '-'}|{s.arm[0]},{s.arm[1]}"

    def decode(self, key: str) -> MixedState:
        rows, held, arm = key.split("|")
        r, c = (int(x) for x in arm.split(","))
        grid = tuple(tuple(None if ch == "." else ch for ch in row) for row in rows.split("/"))
        return MixedState(grid, (r, c), None if held == "-" else held)

    def key_distance(self, a: str, b: str) -> float:
        """Cells that differ, plus 1 for another held letter, plus a quarter of the arm's
        distance in cells (a bridging arm move is cheap beside moving a block)."""
        rows_a, held_a, arm_a = a.split("|")
        rows_b, held_b, arm_b = b.split("|")
        if len(rows_a) != len(rows_b):
            return math.inf
        cells = sum(x != y for x, y in zip(rows_a, rows_b, strict=True))
        (ra, ca), (rb, cb) = ([int(v) for v in s.split(",")] for s in (arm_a, arm_b))
        return cells + (held_a != held_b) + 0.25 * math.hypot(ra - rb, ca - cb)

    def dm(self, expected: State, observed: State) -> float:
        """:func:`vgp.vision.compare.compare` of the boards (same letters matched, cells moved
        counted in cell distances, a vanished or extra block 2), plus 2 for another held
        letter and the arm's distance in cells when it is elsewhere."""
        from vgp.vision.compare import MISSING_COST, compare

        e, o = self._mixed(expected), self._mixed(observed)
        dm = compare(e.grid, o.grid).dm if e.grid != o.grid else 0.0
        if e.held != o.held:
            dm += MISSING_COST
        if e.arm != o.arm:
            dm += math.hypot(e.arm[0] - o.arm[0], e.arm[1] - o.arm[1])
        return dm

    @functools.cached_property
    def problem_key(self) -> str:
        sc = self.scenario
        goal = "/".join("".join(tok or "." for tok in row) for row in sc.goal)
        return f"{sc.rows}x{sc.cols}-{_digest(f'{sc.cell_size}|{goal}')}"


def _set(grid: tuple[tuple[str | None, ...], ...], cell: tuple[int, int], tok: str | None
         ) -> tuple[tuple[str | None, ...], ...]:
    r, c = cell
    row = grid[r]
    return (*grid[:r], (*row[:c], tok, *row[c + 1:]), *grid[r + 1:])


# ---- port --------------------------------------------------------------------------------------


class PortAdapter(Adapter):
    """The port: where each container stands, or that it is on the ship."""

    domain = "port"
    scenario: PortScenario

    def __init__(self, scenario: PortScenario) -> None:
        self.scenario = scenario
        self._travel = dataclasses.replace(scenario, cost=CostModel.TRAVEL, check=False)

    def initial(self) -> PortState:
        return self.scenario.initial

    @staticmethod
    def _port(state: State) -> PortState:
        if not isinstance(state, PortState):
            raise ActionError(f"not a port state: {type(state).__name__}")
        return state

    def _from(self, state: PortState) -> PortScenario:
        """The scenario restarted at ``state``: the oracle ``replay`` then checks one step.
        Retrievals already on the ship are dropped, so the next one is the first."""
        left = tuple(n for n in self.scenario.retrievals if n not in state.ship)
        return dataclasses.replace(self.scenario, initial=state, retrievals=left, check=False)

    def apply(self, state: State, action: Action) -> PortState:
        s = self._port(state)
        kind = action.name.split("-")[0]
        if kind in ("relocate", "return", "retrieve") and len(action.args) > 1:
            # The oracle moves the container from wherever it is; the arm goes to ``from``.
            name = next((n for n, _ in s.placed if n.lower() == action.args[0]), None)
            at = s.positions.get(name) if name else None
            if at is not None and at.pddl != action.args[1]:
                raise ActionError(f"'{name}' is at {at.pddl}, not {action.args[1]}")
        try:
            states, _ = self._from(s).replay([(action.name, action.args)])
        except (PlanningError, IndexError, KeyError) as e:
            raise ActionError(str(e).removeprefix(f"step 1 ({action.name} "
                                                  f"{' '.join(action.args)}): ")) from None
        return states[-1]

    def travel_mm(self, state: State, action: Action) -> float:
        s = self._port(state)
        try:
            new = self.apply(s, action)
        except ActionError:
            return 0.0
        name = next((n for n, _ in s.placed if n.lower() == action.args[0]), None)
        name = name or next((n for n in s.ship if n.lower() == action.args[0]), None)
        if name is None:
            return 0.0
        src, dst = s.positions.get(name), new.positions.get(name)
        if src == dst:
            return 0.0
        return float(self._travel.move_cost(src, dst))

    def goal_reached(self, state: State) -> bool:
        return self.scenario.goal_reached(self._port(state))

    def problem(self, state: State, target: State | None) -> ProblemData:
        s = self._port(state)
        data = self.scenario.problem(s)
        if target is not None:
            t = self._port(target)
            if set(t.ship) != set(s.ship):
                raise PlanningError("a repair cannot move containers to or from the ship")
            sizes = {c.name: c.size.value for c in self.scenario.containers}
            data.goal = [(f"{sizes[n]}-at", n.lower(), at.pddl) for n, at in t.placed]
            data.goal += [("on-ship", n.lower()) for n in t.ship]
        return data

    def direct_repair(self, state: State, target: State) -> list[Action] | None:
        """Every misplaced container relocated straight back, in an order that works.

        Disturbances move one uncovered container at a time, so this undoes them in one
        relocation each; the engine's search takes seconds on the same problem (its goal names
        every container's cell, and the rules are written for retrievals). None when some
        container cannot go straight back (a cell taken, restricted relocations): plan then."""
        s, t = self._port(state), self._port(target)
        if self.scenario.restricted or set(s.ship) != set(t.ship):
            return None
        goal = t.positions
        plan: list[Action] = []
        for _ in range(2 * len(goal) + 1):
            wrong = [n for n, at in s.placed if goal.get(n) != at]
            if not wrong:
                return plan
            for name in wrong:
                step = self._relocation(s, name, goal[name])
                try:
                    s = self.apply(s, step)
                except ActionError:
                    continue
                plan.append(step)
                break
            else:
                return None
        return None

    def _relocation(self, s: PortState, name: str, dst: PortCell) -> Action:
        """The ``relocate-*`` step of ``domains/port.pddl`` moving ``name`` to ``dst``."""
        c = self.scenario.container(name)
        src = s.positions[name]
        if len(c.cells(src)) == 1:
            return Action("relocate-small",
                          (c.pddl, src.pddl, src.over().pddl, dst.pddl, dst.under().pddl))
        args = (c.pddl, src.pddl, src.right().pddl, src.over().pddl, src.right().over().pddl,
                dst.pddl, dst.right().pddl, dst.under().pddl, dst.right().under().pddl)
        return Action("relocate-large", args)

    def key(self, state: State) -> str:
        s = self._port(state)
        placed = ",".join(f"{n}@{c.bay}.{c.tier}.{c.column}" for n, c in s.placed)
        return f"{placed}|{','.join(s.ship)}"

    def decode(self, key: str) -> PortState:
        placed, ship = key.split("|")
        positions = {}
        for item in filter(None, placed.split(",")):
            name, at = item.split("@")
            b, t, c = (int(v) for v in at.split("."))
            positions[name] = PortCell(b, t, c)
        return PortState.make(positions, [n for n in ship.split(",") if n])

    def key_distance(self, a: str, b: str) -> float:
        """Containers that stand elsewhere (a cell, or the ship)."""
        def where(key: str) -> dict[str, str]:
            placed, ship = key.split("|")
            out = dict(item.split("@") for item in filter(None, placed.split(",")))
            out.update({n: "ship" for n in ship.split(",") if n})
            return out

        wa, wb = where(a), where(b)
        return float(sum(wa.get(n) != wb.get(n) for n in set(wa) | set(wb)))

    def dm(self, expected: State, observed: State) -> float:
        """As :func:`vgp.vision.compare.compare_port` counts a top view: per stack the height
        difference plus 1 when the top container differs. The symbolic world sees the whole
        port, so a difference hidden under the tops still counts 1 per container."""
        e, o = self._port(expected), self._port(observed)
        if e == o:
            return 0.0
        te, to = _top_view(self.scenario, e), _top_view(self.scenario, o)
        dm = 0.0
        for k, (he, ne) in te.items():
            ho, no = to[k]
            dm += abs(he - ho)
            if he and ho and ne != no:
                dm += 1.0
        if dm == 0.0:
            dm = self.key_distance(self.key(e), self.key(o))
        return dm

    @functools.cached_property
    def problem_key(self) -> str:
        sc = self.scenario
        text = repr((sc.depth, sc.width, sc.max_height, sc.cell_size, sc.cost.value,
                     sc.containers, sc.inserts, sc.returns, sc.retrievals, sc.restricted,
                     sc.ship_at))
        return f"port-{_digest(text)}"

    def describe(self, state: State) -> str:
        return self.scenario.state_text(self._port(state))


def _top_view(sc: PortScenario, state: PortState) -> dict[tuple[int, int], tuple[int, str | None]]:
    """Each stack's (height, top container); the same mapping as the vision's port top view."""
    tops: dict[tuple[int, int], tuple[int, str | None]] = {
        (b, w): (0, None) for b in range(1, sc.depth + 1) for w in range(1, sc.width + 1)}
    for name, anchor in state.placed:
        for cell in sc.container(name).cells(anchor):
            key = (cell.bay, cell.column)
            if cell.tier > tops[key][0]:
                tops[key] = (cell.tier, name)
    return tops


def adapter_for(scenario: Any) -> Adapter:
    """The adapter of a loaded scenario (:func:`vgp.planning.load_scenario`)."""
    if isinstance(scenario, MixedPiecesScenario):
        return MixedAdapter(scenario)
    if isinstance(scenario, PortScenario):
        return PortAdapter(scenario)
    raise PlanningError(f"no replanning adapter for domain {getattr(scenario, 'domain', '?')}")


__all__ = ["ActionError", "Adapter", "Atom", "MixedAdapter", "PlanResult", "PortAdapter",
           "adapter_for", "plan_data"]
