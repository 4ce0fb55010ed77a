"""dm, the matching behind it, and heights from a synthetic depth image."""

from __future__ import annotations

import itertools
from dataclasses import replace
from pathlib import Path

import numpy as np

from vgp.model.mixed_pieces import Grid
from vgp.model.port import Size, load_port
from vgp.model.yamlio import load_yaml
from vgp.vision.board import world_points
from vgp.vision.compare import assignment, compare, compare_port
from vgp.vision.observe import PortObservation, StackObservation, stack_heights
from vgp.world.camera import CameraPose, GridGeometry, Intrinsics


def _g(*rows: str) -> Grid:
    return tuple(tuple(None if ch == "." else ch for ch in r) for r in rows)


def test_assignment_matches_brute_force() -> None:
    rng = np.random.default_rng(0)
    for n in range(1, 6):
        for _ in range(20):
            cost = rng.uniform(0, 10, (n, n))
            col = assignment(cost)
            best = min(sum(cost[i, p[i]] for i in range(n))
                       for p in itertools.permutations(range(n)))
            assert sorted(col.tolist()) == list(range(n))
            assert abs(sum(cost[i, col[i]] for i in range(n)) - best) < 1e-9


def test_same_state_is_zero() -> None:
    g = _g("A.X", ".V.")
    c = compare(g, g)
    assert c.dm == 0 and c.same and not c.differences


def test_moved_block_costs_its_distance() -> None:
    c = compare(_g("A..", "..."), _g("...", "..A"))
    assert abs(c.dm - np.hypot(1, 2)) < 1e-9
    assert [d.kind for d in c.differences] == ["moved"]
    assert ("on", "a", "c-0-0") in c.delete and ("empty", "c-0-0") in c.add
    assert ("on", "a", "c-1-2") in c.add and ("empty", "c-1-2") in c.delete


def test_same_letters_are_interchangeable() -> None:
    # Two A's swap cells: nothing moved as far as the task is concerned.
    assert compare(_g("A.A"), _g("A.A")).dm == 0
    c = compare(_g("AA.."), _g(".AA."))
    assert c.dm == 2.0  # either both A's one cell, or one of them two


def test_swap_of_different_letters() -> None:
    c = compare(_g("AX"), _g("XA"))
    assert c.dm == 2.0 and len(c.differences) == 2


def test_appeared_and_vanished_blocks_pay_the_penalty() -> None:
    c = compare(_g("A...."), _g("....."))
    assert c.dm == 2.0 and c.differences[0].kind == "missing"
    c = compare(_g("....."), _g("....K"))
    assert c.dm == 2.0 and c.differences[0].kind == "extra"
    # Far away: cheaper as vanish + appear (4) than as a move of 7 cells.
    c = compare(_g("A......."), _g(".......A"))
    assert c.dm == 4.0


def test_synthetic_depth_gives_stack_heights() -> None:
    """A camera 1 m above a 3x2 floor of 0.1 m cells; stacks rendered as flat tops."""
    geom = GridGeometry(2, 3, 0.1, (0.1, 0.15), 0.0)
    intr = Intrinsics.from_fovy(40.0, 200, 200)
    # Camera straight down at (0, 0, 1): image right = -y, image down = -x.
    rot = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    pose = CameraPose(rot, -rot @ np.array([0.0, 0.0, 1.0]))
    heights = np.array([[2, 0, 1], [3, 1, 0]])  # tiers, row 0 = far bay
    vv, uu = np.mgrid[0:200, 0:200]
    # Cast each pixel's ray onto the floor, then onto its cell's top (flat tops, no walls).
    ray = np.stack([(uu - intr.cx) / intr.fx, (vv - intr.cy) / intr.fy, np.ones_like(uu)], -1)
    world_dir = ray @ rot  # R^T per pixel
    depth = np.full((200, 200), 1.0)
    for _ in range(3):  # fixed point: the top under the ray's current hit
        p = pose.centre + world_dir * depth[..., None]
        u, v = geom.cell_of(p[..., 0], p[..., 1])
        inside = (u >= 0) & (u < 3) & (v >= 0) & (v < 2)
        top = np.where(inside, heights[np.clip(v.astype(int), 0, 1),
                                       np.clip(u.astype(int), 0, 2)] * 0.1, 0.0)
        depth = (1.0 - top) / -world_dir[..., 2]
    pts = world_points(depth.astype(np.float32), pose, intr)
    hm = stack_heights(pts, geom, 0.1, 4)
    assert hm.tiers.tolist() == heights.tolist()


PORT_13 = """domain: port
name: thirteen
cost: travel
cell_size: 0.05
depth: 1
width: 4
max_height: 4
containers: {c1: small, c2: small, c3: small, c4: small, c5: small, c6: small, c7: small,
             c8: small, c9: small, c10: small, c11: small, c12: small, c13: small}
ship: []
bays: |
  c13 .   .   .
  c9  c10 c11 c12
  c5  c6  c7  c8
  c1  c2  c3  c4
retrieve: [c1]
"""


def test_port_letter_worn_twice_compares_by_the_letter(tmp_path: Path) -> None:
    """13 containers: c1 and c13 both wear A. A stack whose top reads A names neither (top
    None) but agrees with an expected c13; a top reading X where c12 (W) is expected differs."""
    from vgp.world.port_layout import container_labels

    path = tmp_path / "p13.yaml"
    path.write_text(PORT_13)
    sc = load_port(load_yaml(path))
    labels = container_labels(c.name for c in sc.containers)
    assert labels["c1"] == labels["c13"] == "A" and labels["c12"] == "W"

    def stack(column: int, height: int, letter: str) -> StackObservation:
        colour = "black" if letter in "AVSKPF" else "white"
        return StackObservation(1, column, height, 0.05 * height, None, letter, colour, 1.0,
                                Size.SMALL)

    stacks = {(1, 1): stack(1, 4, "A"), (1, 2): stack(2, 3, labels["c10"]),
              (1, 3): stack(3, 3, labels["c11"]), (1, 4): stack(4, 3, "W")}
    obs = PortObservation(stacks, 1, 4, 4, None, 0.0)  # type: ignore[arg-type]
    assert compare_port(sc, sc.initial, obs).dm == 0
    stacks[(1, 4)] = stack(4, 3, "X")
    cmp = compare_port(sc, sc.initial, replace(obs, stacks=stacks))
    assert cmp.dm == 1 and [d.kind for d in cmp.differences] == ["top"]
