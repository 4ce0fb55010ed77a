"""The simulated world of ``vgp run``: the MuJoCo arm, the top camera and the letter network.

One :class:`vgp.exec.sim.Simulation` (mixed pieces) or :class:`vgp.exec.port_sim.PortSimulation`
lives for the whole episode and runs one plan step at a time, so a replanned step starts from
the state the previous steps really left. Disturbances are applied to the simulated bodies
(blocks moved, swapped or mixed, a container misplaced, joint drift) and are then
only known to the monitor through the camera.

What :meth:`SimWorld.observe` returns:

- **Mixed pieces.** The grid is read by vision from a top-camera frame (segmentation of the
  board and the letter network). The arm's cell is where the last step left the tool, ``held``
  the letter of the block the vacuum holds. The camera cannot see through the arm, so the arm
  is left out of the vision render (as ``vgp observe`` does) and so is the block it holds: it
  hangs between the camera and the board and would be read as standing in the cell under it.
  A cell vision cannot read (``?``: an occupied cell whose letter is unsure, a block half-way
  between cells, a cell out of view) is resolved, in this order: the camera is read again
  when the frames are noisy (``SimWorldOptions.perturb``; another frame's noise may read it);
  then *letter conservation*: the scenario's letter counts minus the letters read and the
  one held give the letters that must be somewhere, and an unread cell gets its predicted
  token (the last observation with the executed steps' effects) when that letter is still
  unaccounted for, else the network's own best guess when that one is, else the first
  unaccounted letter; an unread cell when every letter is accounted for keeps its prediction.
  Every such cell is listed in :attr:`SimWorld.last_guesses` and in the step's timing record.
- **Port.** Vision gives each stack's height (depth image) and its top container (the letter
  on the top face); the containers under a top cannot be seen. The state is the predicted one
  (the last observation with the executed steps' moves) with every container read on top of
  a stack put where it is seen; a container predicted above a stack's observed height has
  left it, and a stack seen higher than predicted whose top cannot be read gets such a
  displaced container (conservation again; see :func:`port_state_from`). Hidden containers
  stay where the prediction has them, so a change under a top (which no disturbance here
  makes: a misplaced container is an uncovered one) is not seen until it is uncovered.

A place onto an occupied cell is refused before the descent (the contact switch of the cup
stops it): the block is not pushed into the other one, the step reports failure and the
monitor replans from what it then observes.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: headless rendering

import time
from collections import Counter
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vgp.exec.camera import Perturbation, capture, release_renderers
from vgp.exec.ik import IKError
from vgp.exec.motion import action_cell
from vgp.exec.physics import ARM_GEOM_GROUP, ArmSimulation, SimOptions
from vgp.exec.port_moves import port_move
from vgp.exec.port_sim import PortSimulation
from vgp.exec.reach import check_port_reachable
from vgp.exec.sim import Simulation
from vgp.exec.video import Frames
from vgp.model.mixed_pieces import (
    Grid,
    MixedPiecesScenario,
    cell_name,
    grid_cells,
    letter_colour,
)
from vgp.model.plan import Action
from vgp.model.port import Cell as PortCell
from vgp.model.port import PortScenario, PortState, Size
from vgp.replan.disturb import Move, Schedule, resolve
from vgp.replan.world import MixedState, State, StepReport
from vgp.vision.cells import LetterRecogniser
from vgp.vision.observe import (
    UNKNOWN_TOKEN,
    CellObservation,
    Observation,
    PortObservation,
    annotate,
    read_board,
    read_port,
)
from vgp.world.port_layout import PortLayout, container_labels

Scenario = MixedPiecesScenario | PortScenario


@dataclass(frozen=True)
class SimWorldOptions:
    """How the simulated world is run, seen and filmed."""

    sim: SimOptions = field(default_factory=SimOptions)
    image_px: int = 480  # top-camera image side for vision (60 px a cell on 4x4 boards)
    perturb: bool = False  # seeded camera error, light, blur and noise on every vision frame
    reobserve: int = 2  # extra frames for unread cells (only when perturbed: else identical)
    frame_size: tuple[int, int] = (480, 360)  # each video camera's image
    fps: float = 10.0  # video frames per simulated second
    event_hold_s: float = 1.0  # video: a disturbance is shown still for this long


@dataclass(frozen=True)
class StepTiming:
    """Wall time of one step's parts [s]; vision is the reading, render the capture."""

    index: int
    action: str
    sim_s: float = 0.0  # executing the step (IK, physics, video frames during motion)
    render_s: float = 0.0  # top-camera RGB + depth for vision
    vision_s: float = 0.0  # board finding, rectification, letter network
    guessed: tuple[str, ...] = ()  # cells vision could not read (see the module docstring)


# -------------------------------------------------------------------------------- the world


@contextmanager
def _hidden(sim: ArmSimulation, body: str | None) -> Iterator[None]:
    """The body's geoms moved into the arm's geom group for one capture (vision renders
    without the arm): the block the arm holds is no board content."""
    if body is None:
        yield
        return
    m = sim.model
    bid = m.body(body).id
    geoms = range(int(m.body_geomadr[bid]), int(m.body_geomadr[bid] + m.body_geomnum[bid]))
    saved = [int(m.geom_group[g]) for g in geoms]
    try:
        for g in geoms:
            m.geom_group[g] = ARM_GEOM_GROUP
        yield
    finally:
        for g, old in zip(geoms, saved, strict=True):
            m.geom_group[g] = old


class SimWorld:
    """A :class:`vgp.replan.world.World` in MuJoCo, observed by the top camera and vision.

    ``disturbances`` are the scenario's scheduled events and ``events_rate`` the probability
    of a random one before each step (:class:`vgp.replan.disturb.Schedule`, seeded by
    ``seed``; or give the ``schedule`` itself). ``video_path`` films the episode.
    """

    def __init__(
        self,
        scenario: Scenario,
        disturbances: Sequence[Any] = (),
        seed: int = 0,
        events_rate: float = 0.0,
        video_path: str | None = None,
        *,
        options: SimWorldOptions | None = None,
        recogniser: LetterRecogniser | None = None,
        schedule: Schedule | None = None,
    ) -> None:
        self.scenario = scenario
        self.schedule = schedule or Schedule(scenario.domain, disturbances, events_rate, seed)
        self.options = options or SimWorldOptions()
        self.camera_rng = np.random.default_rng([seed, 1])  # sensor noise, kept apart
        self.recogniser = recogniser or LetterRecogniser.load()
        self._annotated: NDArray[np.uint8] | None = None  # the video's vision picture
        # The panel names the step whose frame it shows: vision reads after a step, so while
        # a disturbance is shown it still holds the reading before it.
        self._annotated_label = "what vision read at the start"
        self._stepped = 0  # steps executed, for that label
        self._result_pending = False  # a step's result is still to be shown
        self.video_frames = 0  # frames written, once the video is closed
        self.frames: Frames | None = None  # first: a bad video path fails before MuJoCo
        if video_path:
            o = self.options
            self.frames = Frames(video_path, None, o.frame_size, o.fps,
                                 side=lambda: self._annotated, top_arm=False,
                                 side_label=lambda: self._annotated_label)
        self.sim: Simulation | PortSimulation
        self._belief: State
        if isinstance(scenario, PortScenario):
            # The default deck has a slot for the ship's containers, the returns and the
            # retrievals: no plan, replanned or not, puts others there. (More slots widen the
            # deck past the arm's reach and shrink the port in the camera's view.)
            self.sim = PortSimulation(scenario, self.options.sim,
                                      PortLayout.for_scenario(scenario))
            check_port_reachable(scenario, self.sim.layout, self.sim.options.motion)
            self._belief = scenario.initial
        else:
            self.sim = Simulation(scenario.initial, scenario.cell_size, scenario.arm,
                                  self.options.sim)
            self._belief = MixedState(scenario.initial, scenario.arm, None)
        self.timings: list[StepTiming] = []
        self.events: list[str] = []  # every disturbance applied, as described
        self.last_observation: Observation | PortObservation | None = None
        self.last_guesses: tuple[str, ...] = ()
        self._pending: StepTiming | None = None
        if self.frames is not None:
            if isinstance(self.sim, Simulation):  # what vision reads at the start
                self._annotated = annotate(self._capture_read(self.sim)[0])
            self.frames.started(self.sim)
            self.frames.hold(self.sim, 0.5)

    # ------------------------------------------------------------------------ the World API

    def disturb(self, index: int, action: Action) -> list[str]:
        """Apply the disturbances due before step ``index`` (scheduled and random), each
        resolved against the true state as :class:`vgp.replan.symbolic.SymbolicWorld` does."""
        notes: list[str] = []
        changed = False
        for i, d in enumerate(self.schedule.due(index)):
            rng = self.schedule.rng(index, i)
            if d.kind == "drift":
                rates = [rng.gauss(0.0, d.rate) for _ in range(len(self.sim.drift_rate_rad_s))]
                self.sim.set_drift(np.asarray(rates))
                notes.append("joint drift [mrad/s]: " + ", ".join(f"{1000 * r:+.2f}"
                                                                   for r in rates))
                continue
            r = resolve(d, self.scenario, self.truth(), rng)
            self._apply(r.moves)
            changed = changed or bool(r.moves)
            notes.append(r.note)
        if changed:
            self.sim.settle(0.1)
        if notes:
            self.events.extend(f"before step {index + 1}: {n}" for n in notes)
            if self.frames is not None:
                self.frames.caption = "; ".join(notes)
                self.frames.hold(self.sim, self.options.event_hold_s)
        return notes

    def execute(self, index: int, action: Action) -> StepReport:
        """Run one plan step on the simulated arm."""
        label = str(action)
        if self.frames is not None:
            self.frames.before(index, action)
        t0 = time.perf_counter()
        refused = self._refuse(action)
        if refused:
            report = StepReport(False, 0.0, refused)
        else:
            try:
                res = self.sim.execute(index, action)
            except IKError as e:  # after drift or a disturbance; the arm has not moved
                report = StepReport(False, 0.0, f"unreachable: {e}")
            except ValueError as e:  # not an action of this scenario (a foreign plan)
                report = StepReport(False, 0.0, str(e))
            else:
                report = StepReport(res.ok, res.travel_mm, res.message, len(res.contacts))
        self._predict(action, report.ok)
        self._pending = StepTiming(index, label, time.perf_counter() - t0)
        self._stepped = index + 1
        if self.frames is not None:
            # The result is held once vision has read it (observe), so that the vision
            # panel shows this step's frame under this step's caption.
            self.frames.caption = Frames.result_caption(index, report.ok)
            self._result_pending = True
        return report

    def observe(self) -> State:
        """The world model as vision reads it now (see the module docstring)."""
        if isinstance(self.sim, PortSimulation):
            assert isinstance(self.scenario, PortScenario)
            state: State = self._observe_port(self.sim, self.scenario)
        else:
            state = self._observe_mixed(self.sim)
        self._belief = state
        if self.frames is not None and self.last_observation is not None:
            self._annotated = annotate(self.last_observation)
            self._annotated_label = (f"what vision read after step {self._stepped}"
                                     if self._stepped else "what vision read at the start")
        if self.frames is not None and self._result_pending:
            self.frames.hold(self.sim, 0.5)
            self._result_pending = False
        return state

    def note(self, text: str, seconds: float = 0.5) -> None:
        """Show the monitor's words (dm, decision) in the video, if one is filmed."""
        if self.frames is not None:
            self.frames.caption = text
            self.frames.hold(self.sim, seconds)

    def close(self) -> None:
        if self.frames is not None:
            self.frames.caption = "end"
            self.frames.hold(self.sim, 1.0)
            self.frames.close()
            self.video_frames = self.frames.frames
            self.frames = None
        self.sim.close()
        release_renderers()

    def __enter__(self) -> SimWorld:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------------ ground truth

    def truth(self) -> State:
        """The true state, from the simulated poses (for disturbances and for judging)."""
        if isinstance(self.sim, PortSimulation):
            return self.sim.world_state().state
        ws = self.sim.world_state()
        assert ws.arm_cell is not None  # a Simulation always knows the arm's cell
        return MixedState(ws.grid, ws.arm_cell, ws.held)

    def goal_reached(self) -> bool:
        """The goal holds in the simulator: nothing misplaced, off the board, lost or held."""
        if isinstance(self.sim, PortSimulation):
            return self.sim.goal_reached()
        assert isinstance(self.scenario, MixedPiecesScenario)
        ws = self.sim.world_state()
        return (ws.grid == self.scenario.goal and not ws.misplaced and not ws.off_board
                and ws.held is None)

    # ------------------------------------------------------------------------- internals

    def _apply(self, moves: Sequence[Move]) -> None:
        """Make a disturbance's moves in the simulator, all at once."""
        if isinstance(self.sim, PortSimulation):
            for m in moves:
                self.sim.knock(m.label, PortCell(*m.dst))
            return
        # Every block is found before any moves: a mix puts blocks into cells others leave.
        sim = self.sim
        found = [(sim.block_in((m.src[0], m.src[1])), m) for m in moves]
        for b, m in found:
            if b is not None:
                sim.move_block(b.name, (m.dst[0], m.dst[1]))

    def _refuse(self, action: Action) -> str:
        """Why the step must not start, or empty: a place onto an occupied cell, a port
        transfer to a place that is not free and supported (the port simulation finds that
        only above the destination, with the container in the cup, which no port state can
        say)."""
        if isinstance(self.sim, PortSimulation):
            return self._refuse_port(self.sim, action)
        if action.name != "place":
            return ""
        try:
            cell = action_cell(action)
        except ValueError:
            return ""
        other = self.sim.block_in(cell)
        if other is None:
            return ""
        return f"place refused: {cell_name(cell)} is occupied ({other.letter})"

    def _refuse_port(self, sim: PortSimulation, action: Action) -> str:
        assert isinstance(self.scenario, PortScenario)
        try:
            move = port_move(self.scenario, action.name, action.args)
        except ValueError:
            return ""  # the simulation reports it
        if not move.moves or move.destination is None:
            return ""
        truth = sim.world_state().state
        name = move.container.name
        pos = truth.positions
        pos[name] = move.destination
        trial = PortState.make(pos, set(truth.ship) - {name})
        bad = [m for n, m in self.scenario.state_problems(trial) if n == name or f"'{name}'" in m]
        return f"{action.name} refused: {bad[0]}" if bad else ""

    def _predict(self, action: Action, ok: bool) -> None:
        """The belief after a step: its effects when it succeeded; arm and hand as sensed."""
        b = self._belief
        if isinstance(b, PortState):
            if ok and isinstance(self.scenario, PortScenario):
                move = port_move(self.scenario, action.name, action.args)
                if move.moves:
                    pos, ship = b.positions, set(b.ship)
                    name = move.container.name
                    pos.pop(name, None)
                    ship.discard(name)
                    if move.destination is None:
                        ship.add(name)
                    else:
                        pos[name] = move.destination
                    self._belief = PortState.make(pos, ship)
            return
        assert isinstance(self.sim, Simulation)
        grid = [list(row) for row in b.grid]
        if ok and action.name in ("pick", "place"):
            r, c = action_cell(action)
            grid[r][c] = None if action.name == "pick" else action.args[0].upper()
        held = self.sim.held_block
        arm = self.sim.arm_cell if self.sim.arm_cell is not None else b.arm
        self._belief = MixedState(tuple(tuple(row) for row in grid), arm,
                                  held.letter if held is not None else None)

    def _capture_read(self, sim: Simulation) -> tuple[Observation, float, float]:
        o = self.options
        p = Perturbation.random(self.camera_rng) if o.perturb else None
        t0 = time.perf_counter()
        held = sim.held.body.name if sim.held is not None else None
        with _hidden(sim, held):
            frame = capture(sim, o.image_px, o.image_px, p, self.camera_rng)
        t1 = time.perf_counter()
        obs = read_board(frame, sim.layout, self.recogniser)
        return obs, t1 - t0, time.perf_counter() - t1

    def _observe_mixed(self, sim: Simulation) -> MixedState:
        obs, render_s, vision_s = self._capture_read(sim)
        if self.options.perturb:
            for _ in range(self.options.reobserve):
                if not obs.unknown:
                    break
                again, r_s, v_s = self._capture_read(sim)
                render_s, vision_s = render_s + r_s, vision_s + v_s
                obs = _merge(obs, again)
        held = sim.held_block
        held_letter = held.letter if held is not None else None
        predicted = self._belief
        assert isinstance(predicted, MixedState)
        assert isinstance(self.scenario, MixedPiecesScenario)
        grid, guesses = resolve_unread(obs, predicted.grid, self.scenario.initial, held_letter)
        self.last_observation = obs
        self.last_guesses = guesses
        self._timed(render_s, vision_s, guesses)
        arm = sim.arm_cell if sim.arm_cell is not None else predicted.arm
        return MixedState(grid, arm, held_letter)

    def _observe_port(self, sim: PortSimulation, scenario: PortScenario) -> PortState:
        o = self.options
        p = Perturbation.random(self.camera_rng) if o.perturb else None
        t0 = time.perf_counter()
        held = sim.held.body.name if sim.held is not None else None
        with _hidden(sim, held):
            frame = capture(sim, o.image_px, o.image_px, p, self.camera_rng, depth=True)
        t1 = time.perf_counter()
        obs = read_port(frame, scenario, sim.layout, self.recogniser)
        vision_s = time.perf_counter() - t1
        predicted = self._belief
        assert isinstance(predicted, PortState)
        state, guesses = port_state_from(obs, predicted, scenario)
        self.last_observation = obs
        self.last_guesses = guesses
        self._timed(t1 - t0, vision_s, guesses)
        return state

    def _timed(self, render_s: float, vision_s: float, guesses: tuple[str, ...]) -> None:
        base = self._pending or StepTiming(-1, "(observe)")
        self.timings.append(StepTiming(base.index, base.action, base.sim_s, render_s, vision_s,
                                       guesses))
        self._pending = None


# --------------------------------------------------------------------- reading the camera


def _merge(a: Observation, b: Observation) -> Observation:
    """Cell by cell, the more confident of two readings of one board (unread cells lose)."""

    def pick(x: CellObservation, y: CellObservation) -> CellObservation:
        if (x.token == UNKNOWN_TOKEN) != (y.token == UNKNOWN_TOKEN):
            return y if x.token == UNKNOWN_TOKEN else x
        return x if x.confidence >= y.confidence else y

    cells = tuple(tuple(pick(x, y) for x, y in zip(ra, rb, strict=True))
                  for ra, rb in zip(a.cells, b.cells, strict=True))
    return Observation(cells, a.fit, a.processing_s + b.processing_s, a.height_m, a.frame,
                       a.rectified)


def resolve_unread(obs: Observation, predicted: Grid, initial: Grid,
                   held: str | None) -> tuple[Grid, tuple[str, ...]]:
    """The observed grid with every unread cell decided by letter conservation (see the
    module docstring), and the decided cells as ``c-R-C=L`` (``.`` for empty)."""
    rows = [[c.token for c in row] for row in obs.cells]
    unread = [(c.row, c.col) for row in obs.cells for c in row if c.token == UNKNOWN_TOKEN]
    if not unread:
        return _grid(rows), ()
    owed = Counter(t for _, t in grid_cells(initial))
    if held is not None:
        owed[held] -= 1
    for row in rows:
        for t in row:
            if t not in (".", UNKNOWN_TOKEN):
                owed[t] -= 1
    by_cell = {(c.row, c.col): c for row in obs.cells for c in row}
    guesses: list[str] = []
    # In board order each unread cell takes its prediction, else the network's guess, when
    # that letter is still owed.
    for r, c in unread:
        seen = by_cell[(r, c)]
        want = predicted[r][c]
        if not seen.seen or not seen.occupied:
            # Out of view: keep the prediction; seen empty but unsure: empty unless the
            # prediction holds a letter still owed.
            token = want if want is not None and (not seen.seen or owed[want] > 0) else "."
        elif want is not None and owed[want] > 0:
            token = want
        elif seen.candidate is not None and owed[seen.candidate] > 0:
            token = seen.candidate
        else:
            spare = sorted(k for k, v in owed.items() if v > 0)
            token = spare[0] if spare else (want or seen.candidate or ".")
        if token != ".":
            owed[token] -= 1
        rows[r][c] = token
        guesses.append(f"{cell_name((r, c))}={token}")
    return _grid(rows), tuple(guesses)


def _grid(rows: list[list[str]]) -> Grid:
    return tuple(tuple(None if t == "." else t for t in row) for row in rows)


def port_state_from(obs: PortObservation, predicted: PortState, scenario: PortScenario
                    ) -> tuple[PortState, tuple[str, ...]]:
    """The port as seen from above, the hidden containers taken from the prediction.

    Every container read on top of a stack is put where it is seen (its left cell for a large
    one). Then heights: the predicted containers above a stack's observed height are gone
    from it; a stack seen higher than what remains, with its top unread, is filled with such
    displaced containers (of the top's size, its letter or colour preferred: conservation, as
    for the mixed pieces' unread cells). Returns the state and the stacks decided without a
    reading (``bBcC``); the prediction when the result is no valid port state.
    """
    sc = scenario
    labels = container_labels(c.name for c in sc.containers)
    pos, ship = predicted.positions, set(predicted.ship)
    guesses: list[str] = []
    stacks = sorted(obs.stacks.items())
    for (bay, column), st in stacks:
        if st.top is None or st.height == 0 or (st.partner is not None and st.partner < column):
            continue  # unread, empty, or a large container's right half (its left places it)
        anchor = PortCell(bay, st.height, column)
        if pos.get(st.top) != anchor:
            # Whatever the prediction had in that cell is displaced (found again below).
            for name in [n for n, a in pos.items() if n != st.top and set(
                    sc.container(n).cells(a)) & set(sc.container(st.top).cells(anchor))]:
                del pos[name]
                ship.discard(name)
            pos[st.top] = anchor
            ship.discard(st.top)
    seen_tops = {st.top for _, st in stacks if st.top is not None}
    displaced: list[str] = []
    for (bay, column), st in stacks:
        if not st.seen:
            continue  # out of view: what the prediction has there stands
        for name, a in sorted(pos.items()):
            over = [x for x in sc.container(name).cells(a)
                    if (x.bay, x.column) == (bay, column) and x.tier > st.height]
            if over and name not in seen_tops:
                del pos[name]
                displaced.append(name)
    displaced += [n for n in sorted(set(predicted.positions) - set(pos) - set(displaced))
                  if n not in ship]
    seen = {key: st.height for key, st in stacks}

    def explained() -> dict[tuple[int, int], int]:
        h = dict.fromkeys(seen, 0)
        for n, a in pos.items():
            for x in sc.container(n).cells(a):
                h[(x.bay, x.column)] = max(h[(x.bay, x.column)], x.tier)
        return h

    for (bay, column), st in stacks:
        if st.top is not None or st.height <= explained()[(bay, column)]:
            continue
        guesses.append(f"b{bay}c{column}")
        # The top's size when the view tells it, then its letter, then its colour.
        fits = sorted(displaced, key=lambda n: (
            st.partner is not None and sc.container(n).size is not Size.LARGE,
            labels[n] != st.letter,
            st.colour is not None and letter_colour(labels[n]) != st.colour, n))
        for name in fits:
            fit = _fit(sc, name, PortCell(bay, st.height, column), seen, pos, ship)
            if fit is not None:
                pos[name] = fit
                displaced.remove(name)
                break
    state = PortState.make(pos, ship)
    if displaced or any(True for _ in sc.state_problems(state)):
        # A change under the tops that the view cannot explain: keep the prediction, which
        # the monitor's comparison with this same view will still find wrong.
        return predicted, (*guesses, "inconsistent")
    return state, tuple(guesses)


def _fit(sc: PortScenario, name: str, top: PortCell, seen: dict[tuple[int, int], int],
         pos: dict[str, PortCell], ship: set[str]) -> PortCell | None:
    """Where container ``name`` can be the unread top seen at ``top`` (a large one has it
    under its left or its right half): an anchor whose cells the view shows filled, giving a
    valid port state; None when there is none."""
    c = sc.container(name)
    starts = (top.column,) if c.size is Size.SMALL else (top.column - 1, top.column)
    for start in starts:
        anchor = PortCell(top.bay, top.tier, start)
        if not all(seen.get((x.bay, x.column), 0) >= x.tier for x in c.cells(anchor)):
            continue  # the view shows a lower stack there
        trial = PortState.make({**pos, name: anchor}, ship)
        if not any(n == name or f"'{name}'" in m for n, m in sc.state_problems(trial)):
            return anchor
    return None
