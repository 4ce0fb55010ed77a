"""Simulation regression of the monitoring loop: MuJoCo, the top camera and the letter network.

The shipped demo scenario's scheduled mix must change the simulated board, be seen by vision
(the observation then differs from the expected model and equals the simulator's ground
truth), be recovered from by the replanner, and the goal must hold in the simulator at the end.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from vgp.exec.camera import capture
from vgp.model.mixed_pieces import MixedPiecesScenario
from vgp.model.plan import Action, parse_action
from vgp.model.port import PortScenario, load_port
from vgp.model.yamlio import load_yaml
from vgp.planning import load_scenario
from vgp.replan.disturb import Disturbance, load_events
from vgp.replan.domain import adapter_for
from vgp.replan.learning import Learner
from vgp.replan.loop import run_episode
from vgp.replan.replanner import Replanner
from vgp.replan.sim_world import SimWorld, port_state_from, resolve_unread
from vgp.replan.world import MixedState, State, StepReport
from vgp.vision.observe import CellObservation, Observation, read_board

ROOT = Path(__file__).resolve().parents[2]
DEMO_RUN = ROOT / "problems" / "mixed_pieces" / "demo_run.yaml"


@dataclass
class Recorder:
    """A world that passes every call to a :class:`SimWorld` and keeps, per observation, what
    vision returned next to the simulator's ground truth."""

    world: SimWorld
    seen: list[tuple[State, State]] = field(default_factory=list)

    def disturb(self, index: int, action: Action) -> list[str]:
        return self.world.disturb(index, action)

    def execute(self, index: int, action: Action) -> StepReport:
        return self.world.execute(index, action)

    def observe(self) -> State:
        obs = self.world.observe()
        self.seen.append((obs, self.world.truth()))
        return obs

    def close(self) -> None:
        self.world.close()


def test_demo_run_scenario_is_the_demo_board_with_a_mix() -> None:
    sc = load_scenario(str(DEMO_RUN))
    demo = load_scenario(str(ROOT / "problems" / "mixed_pieces" / "demo.yaml"))
    assert isinstance(sc, MixedPiecesScenario) and isinstance(demo, MixedPiecesScenario)
    assert (sc.initial, sc.goal, sc.arm) == (demo.initial, demo.goal, demo.arm)
    events = load_events(DEMO_RUN, sc)
    assert [(d.kind, d.count) for d in events] == [("mix", 4)]


def test_scheduled_mix_is_seen_by_vision_recovered_and_the_goal_reached() -> None:
    sc = load_scenario(str(DEMO_RUN))
    assert isinstance(sc, MixedPiecesScenario)
    events = load_events(DEMO_RUN, sc)
    at = events[0].at_step
    adapter = adapter_for(sc)
    rec = Recorder(SimWorld(sc, events, seed=0))
    try:
        report = run_episode(adapter, rec, Replanner(adapter, "learned", None,
                                                     Learner.fresh(adapter.domain, 0)),
                             store=False)
        goal_in_sim = rec.world.goal_reached()
    finally:
        rec.close()
    lines = {line.step - 1: line for line in report.lines}  # by steps done before it
    # The mix moved blocks in MuJoCo before step `at` (0-based, as the scenario counts) ...
    assert lines[at].events and "mixed" in lines[at].events[0], lines[at]
    assert any("->" in e for e in rec.world.events)
    # ... vision saw it (the observation is off the expected model, so the monitor replanned)
    assert lines[at].dm > 0 and lines[at].decision in ("repair", "replan", "planbase")
    assert all(line.dm == 0 for step, line in lines.items() if step < at)
    # ... and every observation, that one included, is what the simulator holds.
    wrong = [(i, o, t) for i, (o, t) in enumerate(rec.seen) if o != t]
    assert not wrong, wrong[:2]
    assert report.success and report.final_state_matches_goal, report.reason
    assert goal_in_sim
    assert sum(report.replans.values()) >= 1
    # Per-step timings were kept for every observation after a step.
    assert len(rec.world.timings) == len(rec.seen)
    assert all(t.render_s > 0 and t.vision_s > 0 for t in rec.world.timings)


def _mixed_world(grid: tuple[tuple[str | None, ...], ...]) -> SimWorld:
    sc = MixedPiecesScenario(len(grid), len(grid[0]), 0.05, (0, 0), grid, grid)
    return SimWorld(sc)


def _run(world: SimWorld, *steps: str) -> list[StepReport]:
    return [world.execute(i, parse_action(s)) for i, s in enumerate(steps)]


def test_held_block_is_not_read_in_the_cell_under_it() -> None:
    world = _mixed_world((("A", None, "X"), (None, None, None)))
    try:
        assert all(r.ok for r in _run(world, "(move-arm c-0-0 c-0-2)", "(pick x c-0-2)",
                                      "(move-arm c-0-2 c-1-1)"))
        obs = world.observe()
        assert obs == MixedState((("A", None, None), (None, None, None)), (1, 1), "X")
        assert obs == world.truth()
        # Control: drawn, the block hanging over c-1-1 is read as if it stood there.
        sim = world.sim
        plain = read_board(capture(sim, 480, 480), sim.layout, world.recogniser)
        assert plain.cells[1][1].token != "."
    finally:
        world.close()


def test_a_place_onto_an_occupied_cell_is_refused_before_the_descent() -> None:
    world = _mixed_world((("A", "V", None),))
    try:
        reports = _run(world, "(pick a c-0-0)", "(move-arm c-0-0 c-0-1)")
        assert all(r.ok for r in reports)
        before = world.sim.body_poses()
        refused = world.execute(2, parse_action("(place a c-0-1)"))
        assert not refused.ok and "occupied" in refused.message and refused.travel_mm == 0
        assert world.sim.body_poses() == before
        assert world.observe() == MixedState(((None, "V", None),), (0, 1), "A")
        placed = world.execute(3, parse_action("(move-arm c-0-1 c-0-2)"))
        assert placed.ok and world.execute(4, parse_action("(place a c-0-2)")).ok
        assert world.observe() == MixedState(((None, "V", "A"),), (0, 2), None)
    finally:
        world.close()


def test_scheduled_moves_happen_at_once_and_drift_starts() -> None:
    """A swap is two simultaneous moves (each block found before either moves); a drift event
    sets the simulator's joint drift rates from the seeded generator."""
    grid = (("A", "X", None),)
    sc = MixedPiecesScenario(1, 3, 0.05, (0, 0), grid, grid)
    events = [Disturbance(0, "swap", cell=(0, 0), to=(0, 1)), Disturbance(1, "drift", rate=0.01)]
    world = SimWorld(sc, events, seed=3)
    try:
        notes = world.disturb(0, parse_action("(move-arm c-0-0 c-0-2)"))
        assert notes and "swapped" in notes[0]
        assert world.truth() == MixedState((("X", "A", None),), (0, 0), None)
        assert not np.any(world.sim.drift_rate_rad_s)
        assert world.disturb(1, parse_action("(move-arm c-0-0 c-0-2)"))
        assert np.count_nonzero(world.sim.drift_rate_rad_s) == 6
    finally:
        world.close()


def _cell(r: int, c: int, token: str, candidate: str | None = None) -> CellObservation:
    occupied = token != "."
    letter = token if token not in (".", "?") else None
    return CellObservation(r, c, occupied, None, letter, candidate or letter,
                           0.2 if token == "?" else 0.99, True, token == "?")


def _obs(rows: list[str], candidates: dict[tuple[int, int], str] | None = None) -> Observation:
    cand = candidates or {}
    cells = tuple(tuple(_cell(r, c, t, cand.get((r, c))) for c, t in enumerate(row.split()))
                  for r, row in enumerate(rows))
    return Observation(cells, None, 0.0)  # type: ignore[arg-type]  # no fit needed here


def test_unread_cells_are_decided_by_letter_conservation() -> None:
    initial = (("A", "A", "X"), (None, "V", None))
    # The prediction has an A in c-0-1; vision cannot read it: the owed A goes there.
    grid, guesses = resolve_unread(_obs(["A ? X", ". V ."]), initial, initial, None)
    assert grid == initial and guesses == ("c-0-1=A",)
    # A block moved into an unread cell the prediction had empty: the network's candidate
    # wins when its letter is owed; the cell the block left is read empty.
    grid, guesses = resolve_unread(_obs(["A A .", ". V ?"], {(1, 2): "X"}), initial, initial,
                                   None)
    assert grid == (("A", "A", None), (None, "V", "X")) and guesses == ("c-1-2=X",)
    # A wrong candidate: the only owed letter is used instead.
    grid, _ = resolve_unread(_obs(["A A .", ". V ?"], {(1, 2): "Y"}), initial, initial, None)
    assert grid[1][2] == "X"
    # The held letter is not owed by the board.
    grid, _ = resolve_unread(_obs(["A ? .", ". V ."], {(0, 1): "X"}), initial, initial, "X")
    assert grid[0][1] == "A"


SMALL_PORT = ROOT / "problems" / "port" / "small.yaml"


@pytest.fixture(scope="module")
def port() -> PortScenario:
    return load_port(load_yaml(SMALL_PORT))


def test_port_observation_moves_seen_tops_and_keeps_hidden_containers(port: PortScenario
                                                                      ) -> None:
    from vgp.model.port import Cell

    world = SimWorld(port, [Disturbance(0, "misplace", label="E", to=(2, 1, 4))])
    try:
        assert world.disturb(0, parse_action("(return-small c b1t1c2 b1t2c2)"))
        obs = world.observe()
        assert isinstance(obs, type(port.initial))
        assert obs.positions["E"] == Cell(2, 1, 4)
        assert obs == world.truth()  # E was uncovered: nothing hidden changed
        vision = world.last_observation
        assert vision is not None
        # A container under a top is where the prediction has it, whatever is read.
        state, _ = port_state_from(vision, port.initial, port)  # type: ignore[arg-type]
        assert state.positions["A"] == port.initial.positions["A"]
    finally:
        world.close()


def test_port_unread_top_gets_the_container_that_left_another_stack(port: PortScenario
                                                                     ) -> None:
    """E is put onto C (small.yaml: E on D in bay 2, column 2) and its top is not read: the
    stack it left is lower than predicted, the one it reached higher, so E is found there."""
    from vgp.model.port import Cell, Size
    from vgp.vision.observe import PortObservation, StackObservation

    def stack(bay: int, col: int, h: int, top: str | None, partner: int | None = None
              ) -> StackObservation:
        return StackObservation(bay, col, h, 0.1 * h, top, None, None, 1.0 if top else 0.0,
                                (Size.LARGE if partner else Size.SMALL) if h else None, True,
                                partner)

    seen = {(1, 1): stack(1, 1, 2, "B"), (1, 2): stack(1, 2, 2, None),
            (1, 3): stack(1, 3, 1, "L", 4), (1, 4): stack(1, 4, 1, "L", 3),
            (2, 1): stack(2, 1, 0, None), (2, 2): stack(2, 2, 1, "D"),
            (2, 3): stack(2, 3, 0, None), (2, 4): stack(2, 4, 0, None)}
    obs = PortObservation(seen, 2, 4, 3, None, 0.0)  # type: ignore[arg-type]
    state, guesses = port_state_from(obs, port.initial, port)
    assert state.positions["E"] == Cell(1, 2, 2) and guesses == ("b1c2",)
    assert {n: a for n, a in state.positions.items() if n != "E"} == {
        n: a for n, a in port.initial.positions.items() if n != "E"}
    # The large L (b1 c3-c4) now stands on b2 c3-c4, neither half read nor seen as one top.
    moved = dict(seen)
    moved.update({(1, 2): stack(1, 2, 1, "C"), (1, 3): stack(1, 3, 0, None),
                  (1, 4): stack(1, 4, 0, None), (2, 2): stack(2, 2, 2, "E"),
                  (2, 3): stack(2, 3, 1, None), (2, 4): stack(2, 4, 1, None)})
    obs_l = PortObservation(moved, 2, 4, 3, None, 0.0)  # type: ignore[arg-type]
    state, guesses = port_state_from(obs_l, port.initial, port)
    assert state.positions["L"] == Cell(2, 1, 3) and guesses == ("b2c3",)
    # Nothing seen explains where E went (the raised stack is read as D): the prediction.
    seen[(1, 2)] = stack(1, 2, 2, "D")
    state, guesses = port_state_from(obs, port.initial, port)
    assert state == port.initial and "inconsistent" in guesses


def test_port_transfer_to_a_taken_place_is_refused_before_the_arm_moves(port: PortScenario
                                                                         ) -> None:
    world = SimWorld(port)
    try:
        before = world.sim.body_poses()
        rep = world.execute(0, parse_action("(relocate-small e b2t2c2 b2t3c2 b1t1c2 b1t0c2)"))
        assert not rep.ok and "refused" in rep.message and "overlaps" in rep.message
        assert world.sim.held is None and world.sim.body_poses() == before
        assert world.observe() == port.initial
    finally:
        world.close()


def test_vgp_run_films_the_demo(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                capsys: pytest.CaptureFixture[str]) -> None:
    """``make demo``'s command: the loop in MuJoCo, a video of both cameras and what vision
    read, and a JSON report."""
    import json

    import imageio_ffmpeg

    from vgp.cli import main

    monkeypatch.setenv("VGP_DATA_DIR", str(tmp_path / "data"))
    video = tmp_path / "demo.mp4"
    assert main(["run", str(DEMO_RUN), "--video", str(video), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["success"] and out["final_state_matches_goal"]
    assert sum(out["replans"].values()) >= 1
    reader = imageio_ffmpeg.read_frames(str(video))
    meta = next(reader)
    reader.close()
    # H.264 in yuv420p, which browsers play; three 480 x 360 panels under 24 px labels
    assert meta["codec"] == "h264" and meta["pix_fmt"].startswith("yuv420p"), meta
    assert meta["size"] == (3 * 480, 360 + 24)
    frames = imageio_ffmpeg.count_frames_and_secs(str(video))[0]
    assert frames > 100 and out["video"] == str(video) and out["video_frames"] == frames


def test_perturbed_camera_still_reads_the_true_board() -> None:
    """Seeded camera error, light, blur and noise on every frame (re-read when unsure)."""
    from vgp.replan.sim_world import SimWorldOptions

    grid = (("A", None, "X", "K"), (None, "V", None, "T"), ("Y", None, "A", None))
    sc = MixedPiecesScenario(3, 4, 0.05, (0, 0), grid, grid)
    world = SimWorld(sc, seed=5, options=SimWorldOptions(perturb=True))
    try:
        for _ in range(3):
            assert world.observe() == world.truth()
        assert len(world.timings) == 3 and all(t.index == -1 for t in world.timings)
    finally:
        world.close()
