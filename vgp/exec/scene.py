"""The MuJoCo scene of a mixed-pieces scenario, built in code with ``MjSpec``.

The arm (assets/arm.xml) stands on the table, the board in front of it (geometry in
:mod:`vgp.world.layout`). Each block is a free box whose top face carries its letter (black
blocks with white letters, white blocks with black letters), painted at build time from the
glyph atlas of :mod:`vgp.world.glyphs` (vision's clean glyphs, so the rendered letters are
those the recogniser was trained on) into a cube texture.
Block materials have no specular highlight: the top camera looks straight down the light.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import mujoco
import numpy as np
from numpy.typing import NDArray

from vgp.exec.robot import ARM_XML, GRIPPER_BODY, add_contact_sensors
from vgp.model.mixed_pieces import Grid, grid_cells, letter_colour
from vgp.world.glyphs import FACE_LEVELS, GLYPH_PX, Colour, face_texture
from vgp.world.layout import TOP_CAMERA_FOVY_DEG, BoardLayout, top_camera_height

__all__ = [
    "PERSPECTIVE_CAMERA",
    "TOP_CAMERA",
    "BlockInfo",
    "Scene",
    "board_image",
    "build_scene",
    "build_spec",
    "letter_face",
    "plain_face",
    "top_face",
]

TOP_CAMERA = "top"
PERSPECTIVE_CAMERA = "perspective"
BLOCK_PREFIX = "block_"
WELD_PREFIX = "grasp_"
MAX_RENDER_PX = 1280  # offscreen buffer; larger renders are refused by MuJoCo

# Cube-texture faces in MuJoCo's order; a box's +z face is "front" (index 4), measured.
_TOP_FACE = 4

#: Board texture colour (RGB): warm tan, what ``vgp.vision.board.DetectConfig`` looks for
#: (hue 4..32, saturated); ``vgp.vision.observe.BOARD_GREY`` is its grey level as rendered.
BOARD_RGB = (196, 170, 128)
BOARD_LINE_RGB = (60, 45, 30)


@dataclass(frozen=True)
class BlockInfo:
    name: str  # MuJoCo body name
    letter: str  # upper case
    weld: str  # equality that grasps it
    half_m: tuple[float, float, float] = (0.02, 0.02, 0.02)  # cube half extents

    @property
    def label(self) -> str:
        return self.letter


@dataclass(frozen=True)
class Scene:
    model: mujoco.MjModel
    layout: BoardLayout
    blocks: tuple[BlockInfo, ...]


FloatArray = NDArray[np.float64]
ByteImage = NDArray[np.uint8]


def top_face(symbol: str, colour: str) -> ByteImage:
    """A block's or container's top face texture (``GLYPH_PX`` square): ``symbol`` (a letter,
    or ``"blank"``) on a ``colour`` ("black" | "white") face, upright as the top camera sees
    it."""
    img = face_texture(symbol, Colour(colour))
    # The +z face's texture rows run along -y and columns along +x (measured); the top camera
    # has image-up = +x and image-right = -y, so turn the letter a quarter clockwise.
    return np.ascontiguousarray(np.rot90(img, k=-1))


def plain_face(colour: str, px: int = GLYPH_PX) -> ByteImage:
    """A side face: the top face's background colour, no symbol."""
    face, _ = FACE_LEVELS[Colour(colour)]
    return np.full((px, px, 3), np.uint8(face), np.uint8)


def letter_face(letter: str) -> ByteImage:
    """The top face of a block: its letter on the paper's colour, upright as the top camera
    sees it."""
    return top_face(letter.upper(), letter_colour(letter))


def _cube_texture(letter: str) -> ByteImage:
    """Six stacked faces: the letter on top, the block colour elsewhere."""
    faces = [plain_face(letter_colour(letter))] * 6
    faces[_TOP_FACE] = letter_face(letter)
    return np.concatenate(faces, axis=0)


def board_image(rows: int, cols: int, px_per_cell: int = 64, border: bool = True) -> ByteImage:
    """The board's texture: light cells separated by dark grid lines, with a dark border
    (``border``) or without one (the outer cells then reach the edge in the light colour)."""
    h, w = rows * px_per_cell, cols * px_per_cell
    img = np.empty((h, w, 3), dtype=np.uint8)
    img[:] = BOARD_RGB
    line = max(2, px_per_cell // 24)
    first, last = (0, 1) if border else (1, 0)
    for r in range(first, rows + last):
        y = min(r * px_per_cell, h - 1)
        cv2.line(img, (0, y), (w - 1, y), BOARD_LINE_RGB, line)
    for c in range(first, cols + last):
        x = min(c * px_per_cell, w - 1)
        cv2.line(img, (x, 0), (x, h - 1), BOARD_LINE_RGB, line)
    return img


def _quat_from_matrix(rot: FloatArray) -> list[float]:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rot, dtype=float).reshape(9))
    return [float(v) for v in quat]


def look_at(eye: FloatArray, target: FloatArray, up: FloatArray) -> list[float]:
    """Camera quaternion looking from ``eye`` at ``target`` (MuJoCo cameras look along -z)."""
    back = eye - target
    back /= np.linalg.norm(back)
    right = np.cross(up, back)
    right /= np.linalg.norm(right)
    cam_up = np.cross(back, right)
    return _quat_from_matrix(np.column_stack([right, cam_up, back]))


def block_name(index: int, letter: str) -> str:
    return f"{BLOCK_PREFIX}{index:02d}_{letter.upper()}"


def build_spec(
    grid: Grid, cell_size_m: float, layout: BoardLayout | None = None
) -> tuple[mujoco.MjSpec, BoardLayout, tuple[BlockInfo, ...]]:
    """The scene as an editable spec (arm + table + board + blocks in ``grid``'s cells)."""
    rows, cols = len(grid), len(grid[0])
    lay = layout or BoardLayout.for_board(rows, cols, cell_size_m)
    spec = mujoco.MjSpec.from_file(str(ARM_XML))
    spec.modelname = "vgp_mixed_pieces"
    # Resting boxes dominate the cost (NOTES.md: 7x real time with 20 boxes, 70-130x asleep).
    spec.option.enableflags |= int(mujoco.mjtEnableBit.mjENBL_SLEEP)
    # Keep a diverged state instead of MuJoCo's silent reset, so the step can report it.
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
    spec.visual.global_.offwidth = MAX_RENDER_PX
    spec.visual.global_.offheight = MAX_RENDER_PX
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.5, 0.5, 0.5]
    spec.stat.center = [lay.centre_x_m / 2, 0.0, 0.3]
    spec.stat.extent = 1.2

    world = spec.worldbody
    world.add_light(name="sun", pos=[lay.centre_x_m, 0.0, 2.0], dir=[0, 0, -1],
                    diffuse=[0.5, 0.5, 0.5], castshadow=False)

    # Table: visual slab whose top is z = 0; the collision surface is the board plane.
    table_half = [max(0.7, lay.centre_x_m + lay.depth_m), max(0.6, lay.width_m), 0.02]
    spec.add_material(name="table", rgba=[0.45, 0.47, 0.5, 1])
    world.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX, size=table_half,
                   pos=[table_half[0] - 0.3, 0.0, -0.02], material="table",
                   contype=0, conaffinity=0)
    # A plane's texture columns run along its x (our rows) and its rows along y (our columns).
    board = np.ascontiguousarray(board_image(rows, cols).transpose(1, 0, 2))
    tex = spec.add_texture(name="board", type=mujoco.mjtTexture.mjTEXTURE_2D,
                           width=board.shape[1], height=board.shape[0], nchannel=3)
    tex.data = board.tobytes()
    mat = spec.add_material(name="board", texrepeat=[1, 1], texuniform=False, specular=0.0)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "board"
    world.add_geom(name="board", type=mujoco.mjtGeom.mjGEOM_PLANE,
                   size=[lay.depth_m / 2, lay.width_m / 2, 0.01],
                   pos=[lay.centre_x_m, lay.centre_y_m, lay.top_z_m], material="board")

    blocks: list[BlockInfo] = []
    letters = sorted({tok for _, tok in grid_cells(grid)})
    for letter in letters:
        data = _cube_texture(letter)
        t = spec.add_texture(name=f"letter_{letter}", type=mujoco.mjtTexture.mjTEXTURE_CUBE,
                             width=GLYPH_PX, height=6 * GLYPH_PX, nchannel=3)
        t.data = data.tobytes()
        m = spec.add_material(name=f"letter_{letter}", specular=0.0)
        m.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = f"letter_{letter}"
    half = lay.block_size_m / 2
    for i, (cell, letter) in enumerate(sorted(grid_cells(grid))):
        x, y = lay.cell_xy(cell)
        name = block_name(i, letter)
        body = world.add_body(name=name, pos=[x, y, lay.block_rest_z()])
        body.add_freejoint(name=f"{name}_free")
        # ~40 g: a wooden cube of 4 cm; friction high enough to stop sliding on release.
        body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=[half, half, half],
                      mass=0.04, material=f"letter_{letter}", friction=[0.8, 0.01, 0.001])
        weld = f"{WELD_PREFIX}{name}"
        eq = spec.add_equality(name=weld, type=mujoco.mjtEq.mjEQ_WELD,
                               objtype=mujoco.mjtObj.mjOBJ_BODY, name1=GRIPPER_BODY, name2=name,
                               active=False, solref=[0.01, 1.0])
        # Anchor at the block's centre, identity relpose, torquescale 1. MjSpec's default data
        # is a joint equality's polycoef (anchor 0 1 0 for a weld); the gripper writes the
        # current relative pose into eq_data when it switches the weld on.
        weld_data = [0.0] * len(eq.data)
        weld_data[6] = weld_data[10] = 1.0
        eq.data = weld_data
        blocks.append(BlockInfo(name, letter, weld, (half, half, half)))

    centre = np.array([lay.centre_x_m, lay.centre_y_m, lay.top_z_m])
    world.add_camera(name=TOP_CAMERA, pos=[centre[0], centre[1], top_camera_height(lay)],
                     quat=look_at(np.array([centre[0], centre[1], 1.0]), centre,
                                   np.array([1.0, 0.0, 0.0])),
                     fovy=TOP_CAMERA_FOVY_DEG)
    # From the far front-right corner, so the board, the blocks' letters and the arm show.
    eye = centre + np.array([0.3 + lay.depth_m / 2, -0.35 - lay.width_m / 2, 0.4])
    world.add_camera(name=PERSPECTIVE_CAMERA, pos=list(eye),
                     quat=look_at(eye, centre - np.array([0.15, 0.0, -0.05]),
                                   np.array([0.0, 0.0, 1.0])), fovy=50.0)
    add_contact_sensors(spec, (b.name for b in blocks))
    return spec, lay, tuple(blocks)


def build_scene(grid: Grid, cell_size_m: float, layout: BoardLayout | None = None) -> Scene:
    """Compile the scene for a scenario state (``scenario.initial`` usually)."""
    spec, lay, blocks = build_spec(grid, cell_size_m, layout)
    return Scene(spec.compile(), lay, blocks)
