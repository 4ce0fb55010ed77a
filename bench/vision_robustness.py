"""Vision robustness: renders of the project's own scenes under the conditions a real cell sees.

    nice -n 5 .venv/bin/python bench/vision_robustness.py [--n 50] [--port-n 20] [--seed 16]
        [--only yaw45,tint-warm] [--size 640] [--model a.npz --model b.npz]

Each mixed-pieces frame is a random 8x8 board (``generate``, 0..64 blocks) built by
``vgp.exec``; the blocks are then turned and pushed off their cell centres as the condition
says (each block's pose is drawn until it overlaps no block already placed, up to 30 tries,
else the block is left out: a real board cannot hold interpenetrating blocks), the scene is
rendered from the top camera under the condition's light, tint, blur, noise and camera error,
and ``read_board`` reads it (with each ``--model`` given: every model reads the same
frames, one row each, so a retrained network is compared on equal terms). Every condition
also has the mild bench perturbation (camera <= 5 mm / 0.5 deg, light x0.9-1.1, blur <= 0.5
px, noise <= 2) unless it sets that itself.

Per condition the table gives: frames, cells right (token ``letter``/``.`` equal to the
simulator's ``world_state()``), cells read ``?``, cells *confidently wrong* (a letter or ``.``
that is not the truth: the one error the replanner cannot see), boards read exactly, and the
processing time per frame in CPU time (``time.process_time``; board finding, rectification,
reading; rendering excluded), median and p95. A frame whose board is not found counts all
its cells as ``?``; ``lost`` says how many.

Fonts: the scene's letters are painted in another OpenCV Hershey font than the shipped
glyph atlas's (SIMPLEX); DUPLEX, COMPLEX and TRIPLEX are among the training fonts, PLAIN,
COMPLEX_SMALL and ITALIC (SIMPLEX slanted) are not.

Port rows: ``generate_port`` bays of 6-8 columns, 3-4 bays, 5-6 tiers and many large
containers; a stack is right when its height from depth equals the simulator's, and its top
container is right when the name read is the simulator's (a top whose letter another
container half hides must read unknown, not wrong).
"""

from __future__ import annotations

import argparse
import math
import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import cv2
import mujoco
import numpy as np

import vgp.exec.scene as scene_module
from vgp.exec.camera import Perturbation, capture, release_renderers
from vgp.exec.port_sim import PortSimulation
from vgp.exec.sim import Simulation
from vgp.model.mixed_pieces import Grid, generate
from vgp.model.port import generate_port
from vgp.vision import letters as letters_module
from vgp.vision.board import BoardNotFound
from vgp.vision.cells import LetterRecogniser
from vgp.vision.compare import port_top_view
from vgp.vision.observe import PortObservation, read_board, read_port
from vgp.world.camera import Frame
from vgp.world.glyphs import Colour, shade
from vgp.world.layout import BoardLayout

Range = tuple[float, float]


@dataclass(frozen=True)
class Condition:
    """One row of the table: what is varied, each drawn uniformly per frame (per block for
    yaw and offset)."""

    name: str
    yaw_deg: float = 0.0  # block yaw in +-yaw_deg
    offset_cell: float = 0.0  # block centre up to this share of a cell from its cell centre
    light: Range = (0.9, 1.1)
    tint: Range = (1.0, 1.0)  # per channel, independently
    tint_fixed: tuple[float, float, float] | None = None
    blur_px: Range = (0.0, 0.5)
    noise: Range = (0.0, 2.0)
    shift_m: float = 0.005
    turn_deg: float = 0.5
    font: int | None = None  # cv2 Hershey font of the letters (None: the shipped atlas)
    italic: bool = False


WARM = (1.28, 1.0, 0.72)
COOL = (0.72, 1.0, 1.28)
_ALL = dict(yaw_deg=45.0, offset_cell=0.3, light=(0.3, 2.5), tint=(0.7, 1.3),
            blur_px=(0.0, 3.0), noise=(0.0, 30.0), shift_m=0.05 / math.sqrt(3),
            turn_deg=5.0 / math.sqrt(3))

CONDITIONS: tuple[Condition, ...] = (
    Condition("nominal"),
    Condition("yaw10", yaw_deg=10),
    Condition("yaw20", yaw_deg=20),
    Condition("yaw30", yaw_deg=30),
    Condition("yaw45", yaw_deg=45),
    Condition("offset0.2", offset_cell=0.2),
    Condition("offset0.3", offset_cell=0.3),
    Condition("light0.3", light=(0.3, 0.3)),
    Condition("light0.3-2.5", light=(0.3, 2.5)),
    Condition("tint-warm", tint_fixed=WARM),
    Condition("tint-cool", tint_fixed=COOL),
    Condition("tint0.7-1.3", tint=(0.7, 1.3)),
    Condition("blur3", blur_px=(3.0, 3.0)),
    Condition("noise30", noise=(30.0, 30.0)),
    # 5 cm / 5 deg in all: per axis 1/sqrt(3) of it, so the vector is at most that.
    Condition("camera5cm5deg", shift_m=0.05 / math.sqrt(3), turn_deg=5.0 / math.sqrt(3)),
    Condition("font-duplex", font=cv2.FONT_HERSHEY_DUPLEX),
    Condition("font-complex", font=cv2.FONT_HERSHEY_COMPLEX),
    Condition("font-triplex", font=cv2.FONT_HERSHEY_TRIPLEX),
    Condition("font-plain*", font=cv2.FONT_HERSHEY_PLAIN),
    Condition("font-complex-small*", font=cv2.FONT_HERSHEY_COMPLEX_SMALL),
    Condition("font-italic*", font=cv2.FONT_HERSHEY_SIMPLEX, italic=True),
    Condition("yaw45+offset0.3", yaw_deg=45, offset_cell=0.3),
    Condition("light+tint+blur+noise", light=(0.3, 2.5), tint=(0.7, 1.3), blur_px=(0, 3),
              noise=(0, 30)),
    Condition("all", **_ALL),  # type: ignore[arg-type]
    Condition("all+font-complex", font=cv2.FONT_HERSHEY_COMPLEX, **_ALL),  # type: ignore[arg-type]
)


def _u(rng: np.random.Generator, r: Range) -> float:
    return float(rng.uniform(*r)) if r[1] > r[0] else float(r[0])


def perturbation(c: Condition, rng: np.random.Generator) -> Perturbation:
    tint = c.tint_fixed or tuple(_u(rng, c.tint) for _ in range(3))
    return Perturbation(
        camera_shift_m=tuple(float(v) for v in rng.uniform(-c.shift_m, c.shift_m, 3)),  # type: ignore[arg-type]
        camera_turn_deg=tuple(float(v) for v in rng.uniform(-c.turn_deg, c.turn_deg, 3)),  # type: ignore[arg-type]
        light_gain=_u(rng, c.light), light_tint=tint,  # type: ignore[arg-type]
        ambient_gain=_u(rng, c.light), light_dir_deg=(float(rng.uniform(-20, 20)),
                                                      float(rng.uniform(-20, 20))),
        blur_sigma_px=_u(rng, c.blur_px), noise_sigma=_u(rng, c.noise), depth_noise_m=0.0005)


def font_face(font: int, italic: bool) -> Callable[[str, Colour], np.ndarray]:
    """A ``face_texture`` replacement drawing the letters in ``font`` (clean sizes)."""
    flag = cv2.FONT_ITALIC if italic else 0

    def face(symbol: str, colour: Colour) -> np.ndarray:
        saved = letters_module._FONTS
        letters_module._FONTS = (font | flag,)
        try:
            mask = letters_module.clean_glyph(symbol)
        finally:
            letters_module._FONTS = saved
        return shade(mask, colour)
    return face


@contextmanager
def scene_font(c: Condition) -> Iterator[None]:
    if c.font is None:
        yield
        return
    saved = scene_module.face_texture
    scene_module.face_texture = font_face(c.font, c.italic)  # type: ignore[assignment]
    try:
        yield
    finally:
        scene_module.face_texture = saved


def _footprint(x: float, y: float, yaw: float, half: float) -> np.ndarray:
    cs, sn = math.cos(yaw), math.sin(yaw)
    pts = [(x + cs * a - sn * b, y + sn * a + cs * b)
           for a, b in ((-half, -half), (half, -half), (half, half), (-half, half))]
    return np.array(pts, np.float32)


def pose_blocks(sim: Simulation, c: Condition, rng: np.random.Generator) -> int:
    """Turn and push the blocks as ``c`` says, no two overlapping; blocks that find no free
    pose are taken off the board (parked). Returns how many were parked."""
    if c.yaw_deg == 0 and c.offset_cell == 0:
        return 0
    lay = sim.layout
    half = lay.block_size_m / 2
    placed: list[np.ndarray] = []
    parked = 0
    scale = 1000.0  # intersectConvexConvex works in float32: millimetres
    for b in sim.blocks:
        p = sim.block_position(b.name)
        cell, _ = lay.nearest_cell(float(p[0]), float(p[1]))
        if cell is None:
            continue
        cx, cy = lay.cell_xy(cell)
        for _ in range(30):
            r = c.offset_cell * lay.cell_size_m * math.sqrt(float(rng.uniform()))
            a = float(rng.uniform(0, 2 * math.pi))
            yaw = math.radians(float(rng.uniform(-c.yaw_deg, c.yaw_deg)))
            x, y = cx + r * math.cos(a), cy + r * math.sin(a)
            fp = _footprint(x, y, yaw, half * 1.02) * scale
            if all(cv2.intersectConvexConvex(fp, q)[0] <= 0 for q in placed):
                placed.append(fp)
                sim.move_block(b.name, cell, (x - cx, y - cy), math.degrees(yaw))
                break
        else:
            sim.remove_block(b.name)
            parked += 1
    mujoco.mj_forward(sim.model, sim.data)
    return parked


@dataclass
class Row:
    name: str
    frames: int = 0
    cells: int = 0
    right: int = 0
    unknown: int = 0
    wrong: int = 0
    exact: int = 0
    lost: int = 0
    cpu: list[float] | None = None
    examples: list[str] | None = None

    def add_time(self, s: float) -> None:
        self.cpu = (self.cpu or []) + [s]

    def example(self, text: str) -> None:
        self.examples = (self.examples or [])
        if len(self.examples) < 6:
            self.examples.append(text)

    def line(self) -> str:
        cpu = np.array(self.cpu or [np.nan]) * 1000
        return (f"| {self.name} | {self.frames} | {100 * self.right / max(1, self.cells):.2f}% "
                f"| {100 * self.unknown / max(1, self.cells):.2f}% | {self.wrong} "
                f"({100 * self.wrong / max(1, self.cells):.2f}%) | {self.exact}/{self.frames} "
                f"| {self.lost} | {np.median(cpu):.1f} / {np.percentile(cpu, 95):.1f} |")


HEADER = ("| condition | frames | cells right | `?` | confidently wrong | boards exact | lost "
          "| CPU ms median / p95 |\n|---|---|---|---|---|---|---|---|")


def _score_mixed(row: Row, i: int, frame: Frame, layout: BoardLayout, truth: Grid,
                 rec: LetterRecogniser) -> None:
    """Read one frame with ``rec`` and count its cells into ``row``."""
    row.frames += 1
    c0 = time.process_time()
    try:
        obs = read_board(frame, layout, rec)
    except BoardNotFound as e:
        row.add_time(time.process_time() - c0)
        row.lost += 1
        row.cells += 64
        row.unknown += 64
        row.example(f"frame {i}: board not found: {str(e)[:90]}")
        return
    row.add_time(time.process_time() - c0)
    ok = True
    for orow, trow in zip(obs.cells, truth, strict=True):
        for cell, t in zip(orow, trow, strict=True):
            want = t or "."
            row.cells += 1
            if cell.token == want:
                row.right += 1
                continue
            ok = False
            if cell.token == "?":
                row.unknown += 1
            else:
                row.wrong += 1
                row.example(f"frame {i}: cell {cell.row},{cell.col} {want} read "
                            f"{cell.token} (confidence {cell.confidence:.2f})")
    row.exact += ok


def run_mixed(c: Condition, k: int, n: int, seed: int, size: int,
              recs: dict[str, LetterRecogniser], verbose: bool) -> list[Row]:
    """One row per recogniser; every recogniser reads the same rendered frames."""
    rows = {name: Row(c.name if len(recs) == 1 else f"{c.name} [{name}]") for name in recs}
    for i in range(n):
        rng = np.random.default_rng([seed, k, i])
        sc = generate(8, 8, int(rng.integers(0, 65)), int(rng.integers(1, 13)),
                      int(rng.integers(1 << 30)))
        with scene_font(c):
            sim = Simulation(sc.initial, sc.cell_size, sc.arm)
        pose_blocks(sim, c, rng)
        frame = capture(sim, size, size, perturbation(c, rng), rng)
        truth = sim.world_state().grid
        layout = sim.layout
        sim.close()
        for name, rec in recs.items():
            _score_mixed(rows[name], i, frame, layout, truth, rec)
    if verbose:
        for row in rows.values():
            for e in row.examples or []:
                print(f"    {row.name}: {e}")
    return list(rows.values())


@dataclass(frozen=True)
class PortCondition:
    name: str
    depth: Range  # bays (integers, inclusive)
    width: Range
    tiers: Range
    light: Range = (0.9, 1.1)


PORT_CONDITIONS = (
    PortCondition("port 3 bays x 6 cols x 5 tiers", (3, 3), (6, 6), (5, 5)),
    PortCondition("port 3-4 x 6-8 x 5-6", (3, 4), (6, 8), (5, 6)),
    PortCondition("port 3-4 x 6-8 x 5-6, light 0.5-2", (3, 4), (6, 8), (5, 6), (0.5, 2.0)),
)


def run_port(c: PortCondition, k: int, n: int, seed: int, size: int, rec: LetterRecogniser,
             verbose: bool) -> Row:
    row = Row(c.name)
    for i in range(n):
        rng = np.random.default_rng([seed, 100 + k, i])
        depth = int(rng.integers(c.depth[0], c.depth[1] + 1))
        width = int(rng.integers(c.width[0], c.width[1] + 1))
        tiers = int(rng.integers(c.tiers[0], c.tiers[1] + 1))
        cap = depth * width * tiers
        sc = None
        for _ in range(10):
            # At most 44 in port: generate_port names a 45th container R1, which it then
            # refuses as a PDDL-reserved name.
            in_port = int(rng.integers(min(cap // 4, 30), min(cap // 3, 44) + 1))
            try:
                sc = generate_port(int(rng.integers(1 << 30)), depth=depth, width=width,
                                   max_height=tiers, in_port=in_port, on_ship=1,
                                   large=int(rng.integers(in_port // 4, in_port // 3 + 1)),
                                   returns=0, retrievals=1, cell_size=0.06)
                break
            except Exception:  # a draw that does not fit: draw again
                continue
        if sc is None:
            continue
        sim = PortSimulation(sc)
        cond = Condition("port", light=c.light)
        frame = capture(sim, size, size, perturbation(cond, rng), rng)
        ws = sim.world_state()
        truth = sim.stack_heights(ws)
        top_truth = port_top_view(sc, ws.state)
        layout = sim.layout
        sim.close()
        row.frames += 1
        c0 = time.process_time()
        try:
            obs = read_port(frame, sc, layout, rec)
        except BoardNotFound as e:
            row.add_time(time.process_time() - c0)
            row.lost += 1
            row.cells += len(truth)
            row.unknown += len(truth)
            row.example(f"port {i}: not found: {str(e)[:90]}")
            continue
        row.add_time(time.process_time() - c0)
        assert isinstance(obs, PortObservation)
        ok = True
        for key, h in truth.items():
            st = obs.stacks[key]
            row.cells += 1
            got = st.height if st.seen else None
            top_ok = h == 0 or st.top in (None, top_truth[key].name)
            if got == h and top_ok:
                row.right += 1
                continue
            ok = False
            if got is None:
                row.unknown += 1
            else:
                row.wrong += 1
                row.example(f"port {i} ({depth}x{width}x{tiers}): stack {key} height {h} "
                            f"top {top_truth[key].name}, read {got} top {st.top}")
        row.exact += ok
    if verbose:
        for e in row.examples or []:
            print(f"    {c.name}: {e}")
    return row


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--n", type=int, default=50, help="frames per mixed-pieces condition "
                    "(default: %(default)s)")
    ap.add_argument("--port-n", type=int, default=20, help="frames per port condition "
                    "(default: %(default)s)")
    ap.add_argument("--seed", type=int, default=16, help="(default: %(default)s)")
    ap.add_argument("--size", type=int, default=640, help="image side [px] "
                    "(default: %(default)s)")
    ap.add_argument("--only", default="", help="comma-separated condition names "
                    "(default: all)")
    ap.add_argument("--quiet", action="store_true", help="no per-error examples")
    ap.add_argument("--model", type=Path, action="append", default=None,
                    help="letter model; repeat it to compare models on the same frames, one "
                    "row each (default: the shipped one)")
    args = ap.parse_args()
    only = {s for s in args.only.split(",") if s}
    recs = ({"shipped": LetterRecogniser.load()} if not args.model else
            {m.stem: LetterRecogniser.load(m) for m in args.model})
    rec = next(iter(recs.values()))  # the port rows: the first model
    t0 = time.perf_counter()
    print(f"vision robustness: seed {args.seed}, {args.size}x{args.size} px, load "
          f"{os.getloadavg()[0]:.2f}", flush=True)
    rows: list[Row] = []
    for k, c in enumerate(CONDITIONS):
        if not only or c.name in only:
            got = run_mixed(c, k, args.n, args.seed, args.size, recs, not args.quiet)
            rows.extend(got)
            for r in got:
                print(r.line(), flush=True)
    for k, pc in enumerate(PORT_CONDITIONS):
        if args.port_n and (not only or pc.name in only or "port" in only):
            rows.append(run_port(pc, k, args.port_n, args.seed, args.size, rec,
                                 not args.quiet))
            print(rows[-1].line(), flush=True)
    release_renderers()
    print("\n" + HEADER)
    for r in rows:
        print(r.line())
    print(f"\n(* a font the letter network was not trained on; port rows count stacks: right = "
          f"height and top; total {time.perf_counter() - t0:.0f} s wall, load "
          f"{os.getloadavg()[0]:.2f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
