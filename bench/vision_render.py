"""Vision on rendered MuJoCo scenes: cell states, letters, port stack heights, ms per frame.

    .venv/bin/python bench/vision_render.py [--n 1000] [--port-n 300] [--seed 2024]
        [--size 640] [--shift 0.02] [--turn 2.0] [--timing-repeats 0]

Each mixed-pieces frame is a random 8x8 board (0..64 blocks, random letters) built by
``vgp.exec``, rendered from the top camera with a random camera error (uniform within
``--shift`` metres and ``--turn`` degrees per axis: x, y and z of the position, rotation about
x, y and z), random light strength, tint, direction and ambient, blur and sensor noise on the
image and on depth. The truth is the simulator's ``world_state()``. A cell is right when its
token (letter, ``.`` or ``?``) equals the truth; the time is the processing only (board
finding, rectification, depth masking, reading), wall clock and this thread's CPU time,
rendering excluded. Port frames are random ports of ``generate_port`` scenarios; a stack is
right when its height from depth equals the simulator's, a top when the container read on it
(by its letter, ``vgp.world.port_layout.container_labels``) is the simulator's.

``--timing-repeats K`` re-times the processing of the first 50 frames K more times at the end
(the machine may be loaded: the load average is printed next to every timing). The process's
resident memory is printed every 100 frames: it must stay flat (one renderer at a time).
"""

from __future__ import annotations

import argparse
import os
import time
from collections import Counter

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from vgp.exec.camera import Perturbation, capture, release_renderers
from vgp.exec.port_sim import PortSimulation
from vgp.exec.sim import Simulation
from vgp.model.mixed_pieces import LETTERS, generate
from vgp.model.port import generate_port
from vgp.vision.board import BoardNotFound
from vgp.vision.cells import LetterRecogniser
from vgp.vision.compare import port_top_view
from vgp.vision.observe import PortObservation, observe, read_board
from vgp.world.camera import Frame
from vgp.world.layout import BoardLayout, board_geometry

TRUTH = (*LETTERS, ".")
READ = (*LETTERS, ".", "?")


def _rss_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def _load() -> str:
    return "load {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())


def _times(wall: list[float], cpu: list[float]) -> str:
    w, c = np.array(wall) * 1000, np.array(cpu) * 1000
    return (f"wall median {np.median(w):.2f}, mean {w.mean():.2f}, p95 "
            f"{np.percentile(w, 95):.2f}, max {w.max():.2f}; CPU median {np.median(c):.2f}, "
            f"mean {c.mean():.2f}, p95 {np.percentile(c, 95):.2f}")


def _mixed(args: argparse.Namespace, rec: LetterRecogniser) -> None:
    conf = np.zeros((len(TRUTH), len(READ)), np.int64)
    wall: list[float] = []
    cpu: list[float] = []
    render: list[float] = []
    pose_err: list[float] = []
    angle_err: list[float] = []
    kept: list[tuple[Frame, BoardLayout]] = []
    lost = 0
    unseen = flagged = 0
    print(f"mixed pieces start: rss {_rss_mb():.0f} MB, {_load()}", flush=True)
    for i in range(args.n):
        rng = np.random.default_rng([args.seed, i])
        n_blocks = int(rng.integers(0, 65))
        labels = int(rng.integers(1, 13))
        sc = generate(8, 8, n_blocks, labels, int(rng.integers(1 << 30)))
        sim = Simulation(sc.initial, sc.cell_size, sc.arm)
        p = Perturbation.random(rng, shift_m=args.shift, turn_deg=args.turn)
        t0 = time.perf_counter()
        frame = capture(sim, args.size, args.size, p, rng)
        render.append(time.perf_counter() - t0)
        truth = sim.world_state().grid
        layout = sim.layout
        sim.close()
        if len(kept) < 50:
            kept.append((frame, layout))
        t0, c0 = time.perf_counter(), time.thread_time()
        try:
            obs = read_board(frame, layout, rec)
        except BoardNotFound as e:
            lost += 1
            print(f"frame {i}: board not found: {e}")
            for row in truth:
                for tok in row:
                    conf[TRUTH.index(tok or "."), READ.index("?")] += 1
            continue
        wall.append(time.perf_counter() - t0)
        cpu.append(time.thread_time() - c0)
        if frame.true_pose is not None:
            # Where the block tops are read: the board's corners lifted to the block height.
            tops = board_geometry(layout).corners(layout.block_size_m)
            true_px = frame.true_pose.project(tops, frame.intrinsics)
            pose_err.append(float(np.abs(obs.fit.project(tops) - true_px).max()))
            angle_err.append(obs.fit.pose.angle_to(frame.true_pose))
        for row, trow in zip(obs.cells, truth, strict=True):
            for c, tok in zip(row, trow, strict=True):
                conf[TRUTH.index(tok or "."), READ.index(c.token)] += 1
                unseen += not c.seen
                flagged += c.flagged
                if c.token != (tok or "."):
                    print(f"frame {i}: cell {c.row},{c.col} is {tok or '.'}, read {c.token} "
                          f"(candidate {c.candidate}, confidence {c.confidence:.2f})")
        if (i + 1) % 100 == 0:
            print(f"  {i + 1} frames: rss {_rss_mb():.0f} MB, {_load()}, processing median "
                  f"{1000 * float(np.median(wall[-100:])):.2f} ms wall, "
                  f"{1000 * float(np.median(cpu[-100:])):.2f} ms CPU", flush=True)
    cells = int(conf.sum())
    right = int(sum(conf[k, READ.index(t)] for k, t in enumerate(TRUTH)))
    occ = conf[: len(LETTERS)]
    letters_right = int(sum(occ[k, k] for k in range(len(LETTERS))))
    wrong_letter = int(occ[:, : len(LETTERS)].sum() - letters_right)
    print(f"\nmixed pieces: {args.n} frames {args.size}x{args.size}, camera error <= "
          f"{args.shift * 100:.1f} cm / {args.turn:.1f} deg per axis")
    print(f"  board not found: {lost} frames; cells out of view: {unseen}; flagged: {flagged}")
    if pose_err:
        e = np.array(pose_err)
        a = np.array(angle_err)
        print(f"  block-top corners vs the true camera's projection [px]: median "
              f"{np.median(e):.2f}, p95 {np.percentile(e, 95):.2f}, max {e.max():.2f}; "
              f"camera angle error [deg]: median {np.median(a):.3f}, max {a.max():.3f}")
    print(f"  cell state (occupancy, colour, letter) right: {right}/{cells} = "
          f"{right / cells:.5f}")
    print(f"  letters right on occupied cells: {letters_right}/{int(occ.sum())} = "
          f"{letters_right / max(1, int(occ.sum())):.5f} (wrong letter accepted: "
          f"{wrong_letter}, read '?': {int(occ[:, -1].sum())}, read empty: "
          f"{int(occ[:, -2].sum())})")
    empty = conf[-1]
    print(f"  empty cells right: {int(empty[-2])}/{int(empty.sum())}")
    if wall:
        print(f"  processing per frame [ms]: {_times(wall, cpu)}; rendering median "
              f"{1000 * float(np.median(render)):.1f}; {_load()}")
    print("  confusion (rows: truth, columns: read)")
    print("      " + " ".join(f"{t:>4}" for t in READ))
    for k, t in enumerate(TRUTH):
        print(f"  {t:>3} " + " ".join(f"{v:>4}" for v in conf[k]))
    for rep in range(args.timing_repeats):
        w2: list[float] = []
        c2: list[float] = []
        for frame, layout in kept:
            t0, c0 = time.perf_counter(), time.thread_time()
            read_board(frame, layout, rec)
            w2.append(time.perf_counter() - t0)
            c2.append(time.thread_time() - c0)
        print(f"  re-timed {len(kept)} frames (pass {rep + 1}) [ms]: {_times(w2, c2)}; "
              f"{_load()}", flush=True)


def _port(args: argparse.Namespace, rec: LetterRecogniser) -> None:
    right = total = 0
    tops_right = tops_total = tops_unread = hidden_total = hidden_ok = 0
    errors: Counter[tuple[int, int]] = Counter()
    sources: Counter[str] = Counter()
    port_angle: list[float] = []
    port_shift: list[float] = []
    lost = skipped = 0
    wall: list[float] = []
    print(f"\nport start: rss {_rss_mb():.0f} MB, {_load()}", flush=True)
    for i in range(args.port_n):
        rng = np.random.default_rng([args.seed, 7, i])
        depth, width = int(rng.integers(1, 4)), int(rng.integers(2, 6))
        max_h = int(rng.integers(2, 5))
        cap = depth * width * max_h
        in_port = int(rng.integers(1, max(2, min(cap - 2, 12))))
        try:
            sc = generate_port(int(rng.integers(1 << 30)), depth=depth, width=width,
                               max_height=max_h, in_port=in_port, on_ship=1,
                               large=int(rng.integers(0, 2)), returns=0, retrievals=1,
                               cell_size=0.06 if width > 3 else 0.08)
        except Exception as e:  # a draw that does not fit: skip it
            skipped += 1
            print(f"port {i}: skipped ({e})")
            continue
        sim = PortSimulation(sc)
        p = Perturbation.random(rng, shift_m=args.shift, turn_deg=args.turn)
        frame = capture(sim, args.size, args.size, p, rng)
        ws = sim.world_state()
        truth = sim.stack_heights(ws)
        top_truth = port_top_view(sc, ws.state)
        # A top's letter shows when the container is the top of all its stacks.
        shown = {}
        for key, t in top_truth.items():
            anchor = ws.state.positions.get(t.name) if t.name else None
            cells = sc.container(t.name).cells(anchor) if t.name and anchor else ()
            shown[key] = all(top_truth[(c.bay, c.column)].name == t.name for c in cells)
        sim.close()
        t0 = time.perf_counter()
        try:
            obs = observe(frame, sc, sim.layout, recogniser=rec)
        except BoardNotFound as e:
            lost += 1
            total += len(truth)
            print(f"port {i}: board not found: {e}")
            continue
        wall.append(time.perf_counter() - t0)
        assert isinstance(obs, PortObservation)
        sources[obs.fit.source] += 1
        if frame.true_pose is not None:
            port_angle.append(obs.fit.pose.angle_to(frame.true_pose))
            port_shift.append(float(np.linalg.norm(obs.fit.pose.centre -
                                                   frame.true_pose.centre)))
        for key, h in truth.items():
            st = obs.stacks[key]
            got = st.height if st.seen else -1
            total += 1
            if got == h:
                right += 1
            else:
                errors[(h, got)] += 1
                print(f"port {i}: stack {key} height {h}, read {got}")
            if h > 0:
                want = top_truth[key].name
                if not shown[key]:
                    # The top is a large container half under another: its letter is
                    # (partly) hidden; it must not be read as some other container.
                    hidden_total += 1
                    hidden_ok += st.top in (None, want)
                    continue
                tops_total += 1
                if st.top == want:
                    tops_right += 1
                elif st.top is None:
                    tops_unread += 1
                    print(f"port {i}: stack {key} top {want} unread (letter {st.letter}, "
                          f"confidence {st.confidence:.2f})")
                else:
                    print(f"port {i}: stack {key} top {want}, read {st.top}")
        if (i + 1) % 100 == 0:
            print(f"  {i + 1} ports: rss {_rss_mb():.0f} MB, {_load()}", flush=True)
    print(f"\nport: {args.port_n} frames ({skipped} draws skipped), camera error <= "
          f"{args.shift * 100:.1f} cm / {args.turn:.1f} deg per axis; board not found: {lost}; "
          f"pose from: {dict(sources)}")
    if port_angle:
        print(f"  camera pose error: angle median {np.median(port_angle):.3f}, max "
              f"{max(port_angle):.3f} deg; position median {1000 * np.median(port_shift):.1f}, "
              f"max {1000 * max(port_shift):.1f} mm")
    print(f"  stack heights right: {right}/{total} = {right / max(1, total):.5f}")
    if errors:
        print("  errors (true height, observed; -1 unseen): " +
              ", ".join(f"{k}: {v}" for k, v in sorted(errors.items())))
    print(f"  top containers right: {tops_right}/{tops_total} = "
          f"{tops_right / max(1, tops_total):.5f} (unread {tops_unread}, wrong "
          f"{tops_total - tops_right - tops_unread}); tops whose letter another container "
          f"half hides, not misread: {hidden_ok}/{hidden_total}")
    if wall:
        w = np.array(wall) * 1000
        print(f"  processing per frame [ms]: wall median {np.median(w):.2f}, p95 "
              f"{np.percentile(w, 95):.2f}; {_load()}; rss {_rss_mb():.0f} MB")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--n", type=int, default=1000, help="mixed-pieces frames")
    ap.add_argument("--port-n", type=int, default=300, help="port frames")
    ap.add_argument("--seed", type=int, default=2024)
    ap.add_argument("--size", type=int, default=640)
    ap.add_argument("--shift", type=float, default=0.02, help="camera shift per axis [m]")
    ap.add_argument("--turn", type=float, default=2.0, help="camera turn per axis [deg]")
    ap.add_argument("--timing-repeats", type=int, default=0,
                    help="re-time the first 50 mixed frames this many times at the end")
    args = ap.parse_args()
    rec = LetterRecogniser.load()
    t0 = time.perf_counter()
    if args.n:
        _mixed(args, rec)
    if args.port_n:
        _port(args, rec)
    release_renderers()
    print(f"\ntotal {time.perf_counter() - t0:.0f} s; {_load()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
