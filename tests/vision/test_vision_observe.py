"""The vision pipeline on real MuJoCo renders, checked against the simulator's ground truth."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

from vgp.exec.camera import Perturbation, capture
from vgp.exec.port_sim import PortSimulation
from vgp.exec.sim import Simulation
from vgp.model.mixed_pieces import LETTERS, Grid, MixedPiecesScenario, generate
from vgp.model.port import PortScenario, PortState, load_port
from vgp.model.yamlio import load_yaml
from vgp.vision import VisionError
from vgp.vision.board import BoardNotFound, find_board
from vgp.vision.cells import LetterRecogniser
from vgp.vision.compare import compare, compare_port
from vgp.vision.letters import clean_glyph
from vgp.vision.observe import Observation, PortObservation, annotate, observe
from vgp.world.glyphs import Colour, shade
from vgp.world.layout import board_geometry
from vgp.world.port_layout import PortLayout

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def rec() -> LetterRecogniser:
    return LetterRecogniser.load()


def _scenario(grid: Grid) -> MixedPiecesScenario:
    return MixedPiecesScenario(len(grid), len(grid[0]), 0.05, (0, 0), grid, grid)


def _look(sim: Simulation | PortSimulation, sc: MixedPiecesScenario | PortScenario,
          rec: LetterRecogniser, p: Perturbation | None = None,
          rng: np.random.Generator | None = None) -> Observation | PortObservation:
    """The simulated top camera's 640 x 640 frame of ``sim`` now, read by vision."""
    return observe(capture(sim, perturbation=p, rng=rng), sc, sim.layout, recogniser=rec)


def _observe(grid: Grid, rec: LetterRecogniser, p: Perturbation | None = None
             ) -> tuple[Observation, Simulation]:
    sc = _scenario(grid)
    sim = Simulation.from_scenario(sc)
    obs = _look(sim, sc, rec, p, np.random.default_rng(1))
    assert isinstance(obs, Observation)
    return obs, sim


def test_empty_board(rec: LetterRecogniser) -> None:
    grid: Grid = ((None,) * 6,) * 5
    obs, sim = _observe(grid, rec)
    assert obs.grid == sim.world_state().grid == grid
    assert obs.text() == "\n".join([" ".join(["."] * 6)] * 5) + "\n"
    assert not obs.flagged and compare(grid, obs).same
    sim.close()


def test_full_board_every_letter_both_colours(rec: LetterRecogniser) -> None:
    """64 blocks; the 12 letters (6 black, 6 white) each appear several times."""
    grid = tuple(tuple(LETTERS[(r * 8 + c * 5) % 12] for c in range(8)) for r in range(8))
    assert {x for row in grid for x in row} == set(LETTERS)  # each letter, both colours
    obs, sim = _observe(grid, rec)
    assert obs.grid == sim.world_state().grid
    for row in obs.cells:
        for c in row:
            want = "black" if grid[c.row][c.col] in "AVSKPF" else "white"
            assert c.colour == want and c.confidence > 0.8
    assert compare(grid, obs).dm == 0
    sim.close()


def test_perturbed_camera_light_noise(rec: LetterRecogniser) -> None:
    sc = generate(8, 8, 30, 12, seed=5)
    p = Perturbation(camera_shift_m=(0.006, -0.004, 0.01), camera_turn_deg=(0.4, -0.3, 0.8),
                     light_gain=0.65, light_tint=(1.05, 1.0, 0.93), ambient_gain=0.7,
                     light_dir_deg=(15, -10), blur_sigma_px=0.9, noise_sigma=5.0,
                     depth_noise_m=0.001)
    obs, sim = _observe(sc.initial, rec, p)
    assert obs.fit.from_image
    assert obs.grid == sim.world_state().grid
    assert obs.frame is not None and obs.frame.true_pose is not None
    true_px = obs.frame.true_pose.project(board_geometry(sim.layout).corners(),
                                          obs.frame.intrinsics)
    assert np.abs(obs.fit.corners_px - true_px).max() < 2.0
    sim.close()


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_camera_error_of_two_degrees_and_centimetres(rec: LetterRecogniser, sign: float) -> None:
    """The issue's "a few degrees and centimetres": 2 cm and 2 deg on every axis at once, with
    dim, tinted, tilted light, blur and noise; the board stays in view and is read exactly."""
    sc = generate(8, 8, 40, 12, seed=11)
    p = Perturbation(camera_shift_m=(0.02 * sign, -0.02 * sign, 0.02),
                     camera_turn_deg=(2.0 * sign, 2.0, -2.0 * sign), light_gain=0.65,
                     light_tint=(0.95, 1.0, 1.05), ambient_gain=0.7, light_dir_deg=(20, -20),
                     blur_sigma_px=1.0, noise_sigma=5.0, depth_noise_m=0.001)
    obs, sim = _observe(sc.initial, rec, p)
    assert obs.fit.from_image and not obs.unknown
    assert obs.grid == sim.world_state().grid
    assert obs.frame is not None and obs.frame.true_pose is not None
    true_px = obs.frame.true_pose.project(board_geometry(sim.layout).corners(),
                                          obs.frame.intrinsics)
    assert np.abs(obs.fit.corners_px - true_px).max() < 1.5
    sim.close()


@pytest.mark.parametrize("perturbed", [False, True])
def test_small_boards_with_blocks_on_the_edge(rec: LetterRecogniser, perturbed: bool) -> None:
    """A camera close over a small board sees the blocks on edge and corner cells lean over
    the board's edge and hide its corners (``vgp observe`` on the contract's 3x3 scenario
    used to fail: "the board's sides cannot be fitted"); a 2x4 board of 4 cm cells under
    camera error is read at the block tops, where the pose from four corners alone is
    degrees off (depth fixes its tilt)."""
    grid: Grid = ((None, None, "A"), (None, "V", None), (None, None, "A"))
    narrow: Grid = (("V", None, "X", None), ("F", "W", None, "T"))
    p = Perturbation(camera_shift_m=(-0.014, 0.013, 0.009), camera_turn_deg=(1.6, 1.7, 1.1),
                     light_gain=0.87, ambient_gain=1.15, blur_sigma_px=0.8, noise_sigma=1.0
                     ) if perturbed else None
    for g, cell in [(grid, 0.05), (narrow, 0.04)]:
        sc = MixedPiecesScenario(len(g), len(g[0]), cell, (0, 0), g, g)
        sim = Simulation.from_scenario(sc)
        obs = _look(sim, sc, rec, p, np.random.default_rng(3))
        assert isinstance(obs, Observation) and obs.fit.from_image
        assert obs.grid == sim.world_state().grid == g and not obs.unknown
        assert obs.frame is not None and obs.frame.true_pose is not None
        assert obs.fit.pose.angle_to(obs.frame.true_pose) < 0.2
        sim.close()


def test_misplaced_block_is_not_read_as_placed(rec: LetterRecogniser) -> None:
    grid: Grid = ((None, "A", None, None), (None, "X", None, None), (None, None, "K", None),
                  (None,) * 4)
    sc = _scenario(grid)
    sim = Simulation.from_scenario(sc)
    x_block = next(b for b in sim.blocks if b.letter == "X")
    sim.move_block(x_block.name, (1, 1), offset_m=(0.0, -0.45 * 0.05))  # half-way to (1, 2)
    truth = sim.world_state()
    assert truth.misplaced
    obs = _look(sim, sc, rec)
    assert isinstance(obs, Observation)
    assert obs.grid[0][1] == "A" and obs.grid[2][2] == "K"
    assert obs.grid[1][1] != "X" or obs.cells[1][1].flagged
    assert set(obs.unknown) & {(1, 1), (1, 2)}
    cmp = compare(grid, obs)
    assert cmp.dm > 0 and ("on", "x", "c-1-1") in cmp.delete
    sim.close()


def test_unknown_symbol_is_rejected(rec: LetterRecogniser) -> None:
    grid: Grid = (("A", None, None, None), (None, "Y", None, None), (None,) * 4, (None,) * 4)
    sc = _scenario(grid)
    sim = Simulation.from_scenario(sc)
    m = sim.model
    tex = m.texture("letter_Y").id
    adr, w, n = int(m.tex_adr[tex]), int(m.tex_width[tex]), int(m.tex_nchannel[tex])
    face = np.ascontiguousarray(np.rot90(shade(clean_glyph("star", w), Colour.WHITE), k=-1))
    data = m.tex_data[adr : adr + 6 * w * w * n].reshape(6 * w, w, n)
    data[4 * w : 5 * w] = face  # the +z face of the cube texture
    obs = _look(sim, sc, rec)
    assert isinstance(obs, Observation)
    assert obs.cells[1][1].occupied and obs.cells[1][1].letter is None
    assert obs.cells[1][1].token == "?" and obs.grid[0][0] == "A"
    cmp = compare(grid, obs)
    assert [d.kind for d in cmp.differences] == ["unreadable"]
    sim.close()


def test_board_found_without_a_prior_and_annotated(rec: LetterRecogniser) -> None:
    sc = generate(4, 4, 6, 4, seed=2)
    sim = Simulation.from_scenario(sc)
    frame = capture(sim, 480, 480)
    geom = board_geometry(sim.layout)
    fit = find_board(frame.rgb, geom, frame.intrinsics, None)
    assert frame.true_pose is not None
    true_px = frame.true_pose.project(geom.corners(), frame.intrinsics)
    assert np.abs(fit.corners_px - true_px).max() < 1.5
    with pytest.raises(BoardNotFound):
        find_board(np.full_like(frame.rgb, 128), geom, frame.intrinsics, frame.nominal_pose)
    obs = observe(frame, sc, sim.layout, recogniser=rec)
    img = annotate(obs)
    assert img.shape == frame.rgb.shape and not np.array_equal(img, frame.rgb)
    port = load_port(load_yaml(ROOT / "problems" / "port" / "small.yaml"))
    with pytest.raises(VisionError, match="BoardLayout"):
        observe(frame, sc, PortLayout.for_scenario(port), recogniser=rec)
    with pytest.raises(VisionError, match="PortLayout"):
        observe(frame, port, sim.layout, recogniser=rec)
    sim.close()


PORT_YAML = """domain: port
name: letters
cost: travel
cell_size: 0.08
depth: 2
width: 3
max_height: 3
containers: {A: small, X: small, K: small, T: small, V: small, Z: large}
ship: []
bays: |
  A . .
  X K .
  T V .

  . . .
  . . .
  Z Z .
retrieve: [A]
"""


def test_port_stacks_of_different_heights(tmp_path: Path, rec: LetterRecogniser) -> None:
    path = tmp_path / "letters.yaml"
    path.write_text(PORT_YAML)
    sc = load_port(load_yaml(path))
    sim = PortSimulation(sc)
    obs = _look(sim, sc, rec)
    assert isinstance(obs, PortObservation)
    assert obs.heights() == sim.stack_heights()
    assert {k: v for k, v in obs.heights().items() if v} == \
        {(1, 1): 3, (1, 2): 2, (2, 1): 1, (2, 2): 1}
    assert obs.stacks[(2, 1)].partner == 2
    assert "Z Z" in obs.text()
    sim.close()


def test_port_top_labels(tmp_path: Path, rec: LetterRecogniser) -> None:
    """The A on top of a 3-high stack, K on 2, the large Z: the camera frames the tallest
    stack's top (it used to be cut off by the image border and read as V)."""
    path = tmp_path / "letters.yaml"
    path.write_text(PORT_YAML)
    sc = load_port(load_yaml(path))
    sim = PortSimulation(sc)
    obs = _look(sim, sc, rec)
    assert isinstance(obs, PortObservation)
    assert obs.fit.source == "depth"
    assert obs.tops() == {(1, 1): "A", (1, 2): "K", (2, 1): "Z", (2, 2): "Z"}
    assert all(obs.stacks[k].confidence > 0.9 for k in obs.tops())
    assert compare_port(sc, sim.world_state().state, obs).dm == 0
    sim.close()


def test_port_scenario_file_heights(rec: LetterRecogniser) -> None:
    sc = load_port(load_yaml(ROOT / "problems" / "port" / "small.yaml"))
    sim = PortSimulation(sc)
    obs = _look(sim, sc, rec, Perturbation(
        camera_shift_m=(0.005, 0.005, 0.0), light_gain=0.8, noise_sigma=3.0,
        depth_noise_m=0.001))
    assert isinstance(obs, PortObservation)
    assert obs.heights() == sim.stack_heights()
    assert compare_port(sc, sim.world_state().state, obs).dm == 0
    sim.close()


def test_observe_command(tmp_path: Path) -> None:
    from vgp.cli import main

    png = tmp_path / "out.png"
    demo = str(ROOT / "problems" / "mixed_pieces" / "demo.yaml")
    assert main(["observe", demo, "--png", str(png), "--json"]) == 0
    assert png.stat().st_size > 1000


def test_observe_command_output_and_light_import(tmp_path: Path) -> None:
    demo = str(ROOT / "problems" / "mixed_pieces" / "demo.yaml")
    out = subprocess.run([sys.executable, "-m", "vgp.cli", "observe", demo, "--json"],
                         capture_output=True, text=True, check=True, cwd=ROOT)
    data = json.loads(out.stdout)
    assert data["observed"]["grid"] == data["truth"]["grid"]
    assert data["comparison"]["dm"] == 0
    probe = ("import sys, vgp.cli.observe; "
             "print('mujoco' in sys.modules or 'cv2' in sys.modules)")
    light = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                           check=True, cwd=ROOT)
    assert light.stdout.strip() == "False"


def test_port_under_camera_error_names_containers_by_their_letters(rec: LetterRecogniser
                                                                   ) -> None:
    """small.yaml names its containers A B C D E L M: they wear A X V Y S Z K
    (``container_labels``); read back under 2 cm / 2 deg of camera error, the tops are the
    scenario's names and the comparison with the simulator's state is exact."""
    from vgp.world.port_layout import container_labels

    sc = load_port(load_yaml(ROOT / "problems" / "port" / "small.yaml"))
    sim = PortSimulation(sc)
    p = Perturbation(camera_shift_m=(-0.02, 0.02, 0.02), camera_turn_deg=(2.0, -2.0, 2.0),
                     light_gain=0.7, noise_sigma=4.0, depth_noise_m=0.001)
    obs = _look(sim, sc, rec, p)
    assert isinstance(obs, PortObservation) and obs.fit.source == "depth"
    ws = sim.world_state()
    assert obs.heights() == sim.stack_heights(ws)
    labels = container_labels(c.name for c in sc.containers)
    assert obs.tops() == {(1, 1): "B", (1, 2): "C", (1, 3): "L", (1, 4): "L", (2, 2): "E"}
    assert obs.stacks[(1, 1)].letter == labels["B"] == "X"
    assert compare_port(sc, ws.state, obs).dm == 0
    sim.close()


def test_port_brp_containers_c1_to_c9(rec: LetterRecogniser) -> None:
    """The BRP instance's c1 ... c9 wear the first nine letters of ``LABEL_ORDER``; a stack
    five high (the tallest the camera must frame) is read with its top."""
    sc = load_port(load_yaml(ROOT / "problems" / "port" / "brp_3x3.yaml"))
    sim = PortSimulation(sc)
    obs = _look(sim, sc, rec)
    assert isinstance(obs, PortObservation)
    assert obs.heights() == {(1, 1): 3, (1, 2): 3, (1, 3): 3}
    assert obs.tops() == {(1, 1): "c1", (1, 2): "c5", (1, 3): "c4"}
    assert compare_port(sc, sim.world_state().state, obs).dm == 0
    sim.close()


def test_port_wrong_top_is_a_difference(tmp_path: Path, rec: LetterRecogniser) -> None:
    """Expecting A and K swapped (the camera reads A on the 3-high stack, K on the 2-high
    one): dm counts both tops, the atoms say where each container was seen instead."""
    path = tmp_path / "letters.yaml"
    path.write_text(PORT_YAML)
    sc = load_port(load_yaml(path))
    sim = PortSimulation(sc)
    obs = _look(sim, sc, rec)
    assert isinstance(obs, PortObservation)
    state = sim.world_state().state
    pos = dict(state.positions)
    pos["A"], pos["K"] = pos["K"], pos["A"]
    cmp = compare_port(sc, PortState.make(pos, state.ship), obs)
    assert [d.kind for d in cmp.differences] == ["top", "top"] and cmp.dm == 2
    assert {("small-at", "a", "b1t3c1"), ("small-at", "k", "b1t2c2")} <= set(cmp.add)
    assert {("small-at", "a", "b1t2c2"), ("small-at", "k", "b1t3c1")} <= set(cmp.delete)
    sim.close()
