"""The MuJoCo scene of a port scenario (paper Fig. 1), built in code with ``MjSpec``.

The arm (assets/arm.xml) stands on the table; the port floor, a grid of depth x width cells,
lies in front of it, the ship's deck (a row of slots) between the two (geometry in
:mod:`vgp.world.port_layout`). Containers are free boxes whose top face carries one of the
paper's 12 letters (black with a white letter for A V S K P F, white with a black one for X Y Z
T U W), the letter :func:`vgp.world.port_layout.container_labels` assigns to the container's
name, drawn with the glyphs of :mod:`vgp.world.glyphs` as the mixed-pieces blocks
(:func:`vgp.exec.scene.top_face`).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import mujoco
import numpy as np

from vgp.exec.robot import (
    ARM_XML,
    BASE_BODY,
    GRIPPER_BODY,
    add_contact_sensors,
    lengthen_tool,
)
from vgp.exec.scene import (
    MAX_RENDER_PX,
    PERSPECTIVE_CAMERA,
    TOP_CAMERA,
    ByteImage,
    board_image,
    look_at,
    plain_face,
    top_face,
)
from vgp.model.mixed_pieces import letter_colour
from vgp.model.port import PortScenario, Size
from vgp.world.glyphs import GLYPH_PX
from vgp.world.layout import TOP_CAMERA_MARGIN, framing_distance
from vgp.world.port_layout import PortLayout, container_labels

__all__ = [
    "CONTAINER_PREFIX",
    "PERSPECTIVE_CAMERA",
    "TOP_CAMERA",
    "ContainerInfo",
    "PortScene",
    "build_port_scene",
    "label_face",
    "port_top_camera_height",
]

CONTAINER_PREFIX = "container_"
PORT_TOP_FOVY_DEG = 30.0
_TOP_FACE = 4  # a box's +z face in MuJoCo's cube-texture order (measured, vgp.exec.scene)
_SMALL_KG, _LARGE_KG = 0.1, 0.2


@dataclass(frozen=True)
class ContainerInfo:
    name: str  # MuJoCo body name
    container: str  # the scenario's name
    size: Size
    weld: str  # equality that grasps it
    half_m: tuple[float, float, float]
    letter: str = ""  # printed on the top face (``container_labels``)

    @property
    def label(self) -> str:
        """What the plan calls it: the scenario's name (the printed letter is ``letter``)."""
        return self.container


@dataclass(frozen=True)
class PortScene:
    model: mujoco.MjModel
    layout: PortLayout
    containers: tuple[ContainerInfo, ...]
    ship_slots: dict[str, int]  # initial slot of each container on the ship


def label_face(letter: str, aspect: float = 1.0) -> ByteImage:
    """A container's top face texture (``GLYPH_PX`` square): ``letter`` on its paper colour,
    upright as the top camera sees it.

    ``aspect`` is the face's width (world -y) over its height (world +x). The letter is drawn
    on a square of the face's height in the middle of the face (so a large container's letter
    is the size of a small one's), and the whole squeezed into the square image MuJoCo
    stretches over the face.
    """
    colour = letter_colour(letter)
    square = top_face(letter.upper(), colour)
    if aspect <= 1.0 + 1e-6:
        return square
    # In texture space (turned a quarter) the face's width runs along the image rows.
    px = GLYPH_PX
    h_px = round(px * aspect)
    wide = np.empty((h_px, px, 3), np.uint8)
    wide[:] = plain_face(colour, 1)[0, 0]
    top = (h_px - px) // 2
    wide[top : top + px] = square
    return np.asarray(cv2.resize(wide, (px, px), interpolation=cv2.INTER_AREA), np.uint8)


def _cube_texture(letter: str, aspect: float) -> ByteImage:
    plain = plain_face(letter_colour(letter)).copy()
    # A grey frame on the sides, so stacked containers of one colour stay apart in a side view.
    cv2.rectangle(plain, (0, 0), (GLYPH_PX - 1, GLYPH_PX - 1), (128, 128, 128), GLYPH_PX // 16)
    faces = [plain] * 6
    faces[_TOP_FACE] = label_face(letter, aspect)
    return np.concatenate(faces, axis=0)


#: The deck's colours (RGB): both a saturated blue, so the whole deck, its slot outlines
#: too, reads as deck to ``vgp.vision.register`` (hue 100..130 in OpenCV's units).
DECK_RGB = (30, 50, 110)
DECK_LINE_RGB = (90, 140, 235)


def _deck_image(slots: int, px: int = 64, slot_cells: int = 2) -> ByteImage:
    """The ship's deck: dark blue with light blue slot outlines (``slot_cells`` cells a
    slot)."""
    img = np.empty((px, slot_cells * px * slots, 3), dtype=np.uint8)
    img[:] = DECK_RGB
    for k in range(slots + 1):
        x = min(slot_cells * px * k, img.shape[1] - 1)
        cv2.line(img, (x, 0), (x, px - 1), DECK_LINE_RGB, max(2, px // 24))
    cv2.rectangle(img, (0, 0), (img.shape[1] - 1, px - 1), DECK_LINE_RGB, max(2, px // 24))
    return img


def port_top_camera_height(layout: PortLayout, margin: float = TOP_CAMERA_MARGIN) -> float:
    """Height of the top camera: the port and the ship, at the height of the tallest stack
    possible, fill at most ``1 / margin`` of the square image and stay in view under the
    camera error ``TOP_CAMERA_TOLERANCE`` (:func:`vgp.world.layout.framing_distance`)."""
    x0, x1, y0, y1 = layout.extent_xy()
    half = max(x1 - x0, y1 - y0) / 2
    top_m = layout.z_bottom(layout.top_tier + 1)
    return top_m + framing_distance(half, PORT_TOP_FOVY_DEG, margin)


def _add_texture(spec: mujoco.MjSpec, name: str, img: ByteImage, cube: bool) -> None:
    kind = mujoco.mjtTexture.mjTEXTURE_CUBE if cube else mujoco.mjtTexture.mjTEXTURE_2D
    tex = spec.add_texture(name=name, type=kind, width=img.shape[1], height=img.shape[0],
                           nchannel=3)
    tex.data = np.ascontiguousarray(img).tobytes()
    mat = spec.add_material(name=name, texrepeat=[1, 1], texuniform=False,
                            specular=0.0)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = name


def build_port_scene(
    scenario: PortScenario, layout: PortLayout | None = None
) -> PortScene:
    """Compile the scene of ``scenario.initial``: containers in their cells and ship slots."""
    lay = layout or PortLayout.for_scenario(scenario)
    if len(scenario.initial.ship) > lay.ship_slots:
        raise ValueError(f"{len(scenario.initial.ship)} containers on the ship, "
                         f"{lay.ship_slots} deck slots")
    spec = mujoco.MjSpec.from_file(str(ARM_XML))
    spec.modelname = "vgp_port"
    lengthen_tool(spec, lay.tool_extension_m())
    pedestal = lay.base_height_m()
    if pedestal > 0:
        spec.body(BASE_BODY).pos = [0.0, 0.0, pedestal]
        # In the arm's geom group, so the top view that hides the arm hides it too.
        spec.worldbody.add_geom(name="pedestal", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                                size=[0.08, pedestal / 2], pos=[0.0, 0.0, pedestal / 2],
                                rgba=[0.2, 0.2, 0.2, 1], contype=0, conaffinity=0, group=1)
    spec.option.enableflags |= int(mujoco.mjtEnableBit.mjENBL_SLEEP)
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
    spec.visual.global_.offwidth = MAX_RENDER_PX
    spec.visual.global_.offheight = MAX_RENDER_PX
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.5, 0.5, 0.5]
    cx, cy = lay.port_centre_xy()
    spec.stat.center = [cx / 2, 0.0, 0.3]
    spec.stat.extent = 1.2
    world = spec.worldbody
    world.add_light(name="sun", pos=[cx, 0.0, 2.0], dir=[0, 0, -1], diffuse=[0.5, 0.5, 0.5],
                    castshadow=False)

    x0, x1, y0, y1 = lay.extent_xy()
    table_half = [max(0.7, (x1 + 0.3) / 2 + 0.1), max(0.6, (y1 - y0) / 2 + 0.2), 0.02]
    spec.add_material(name="table", rgba=[0.45, 0.47, 0.5, 1])
    world.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX, size=table_half,
                   pos=[table_half[0] - 0.3, 0.0, -0.02], material="table",
                   contype=0, conaffinity=0)
    p = lay.pitch_m
    # The floor plane collides everywhere (MuJoCo planes are infinite); its size is the drawing.
    # No dark border: the floor's light edge meets the table and the deck crisply, for the
    # vision's footprint registration (``vgp.vision.register``).
    floor = np.ascontiguousarray(
        board_image(lay.depth, lay.width, border=False).transpose(1, 0, 2))
    _add_texture(spec, "port_floor", floor, cube=False)
    world.add_geom(name="port_floor", type=mujoco.mjtGeom.mjGEOM_PLANE,
                   size=[lay.depth * p / 2, lay.width * p / 2, 0.01],
                   pos=[cx, cy, lay.floor_z_m], material="port_floor")
    deck = np.ascontiguousarray(
        _deck_image(lay.deck_positions, slot_cells=lay.slot_cells).transpose(1, 0, 2))
    dx0, dx1, dy0, dy1 = lay.deck_xy()
    deck_half_y = (dy1 - dy0) / 2
    _add_texture(spec, "ship_deck", deck, cube=False)
    sx, sy = (dx0 + dx1) / 2, (dy0 + dy1) / 2
    # The deck is drawn as a plane just above its top; a deck above the floor (ship_at tier
    # > 1) also gets a solid box to stand on.
    world.add_geom(name="ship_deck", type=mujoco.mjtGeom.mjGEOM_PLANE,
                   size=[p / 2, deck_half_y, 0.01],
                   pos=[sx, sy, lay.deck_top_m + 0.0005], material="ship_deck",
                   contype=0, conaffinity=0)
    if lay.deck_top_m > lay.floor_z_m + 1e-9:
        half_z = (lay.deck_top_m - lay.floor_z_m) / 2
        world.add_geom(name="ship_hull", type=mujoco.mjtGeom.mjGEOM_BOX,
                       size=[p / 2, deck_half_y, half_z],
                       pos=[sx, sy, lay.floor_z_m + half_z], rgba=[0.15, 0.2, 0.35, 1])

    containers: list[ContainerInfo] = []
    by_name = {c.name: c for c in scenario.containers}
    ship_slots = {name: k for k, name in enumerate(scenario.initial.ship)}
    positions = scenario.initial.positions
    letters = container_labels(c.name for c in scenario.containers)
    for c in sorted(scenario.containers, key=lambda c: c.name):
        half = lay.half_extents(c.size)
        _add_texture(spec, f"label_{c.name}", _cube_texture(letters[c.name], half[1] / half[0]),
                     cube=True)
        if c.name in positions:
            centre = lay.centre(c.size, positions[c.name])
        else:
            centre = lay.slot_centre(ship_slots[c.name])
        name = f"{CONTAINER_PREFIX}{c.name}"
        body = world.add_body(name=name, pos=list(centre))
        body.add_freejoint(name=f"{name}_free")
        body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=list(half),
                      mass=_LARGE_KG if c.size is Size.LARGE else _SMALL_KG,
                      material=f"label_{c.name}", friction=[0.8, 0.01, 0.001])
        weld = f"grasp_{name}"
        eq = spec.add_equality(name=weld, type=mujoco.mjtEq.mjEQ_WELD,
                               objtype=mujoco.mjtObj.mjOBJ_BODY, name1=GRIPPER_BODY, name2=name,
                               active=False, solref=[0.01, 1.0])
        weld_data = [0.0] * len(eq.data)  # anchor 0, identity relpose, torquescale 1
        weld_data[6] = weld_data[10] = 1.0
        eq.data = weld_data
        containers.append(ContainerInfo(name, by_name[c.name].name, c.size, weld, half,
                                        letters[c.name]))

    top_z = port_top_camera_height(lay)
    mx, my = (x0 + x1) / 2, (y0 + y1) / 2
    world.add_camera(name=TOP_CAMERA, pos=[mx, my, top_z],
                     quat=look_at(np.array([mx, my, 1.0]), np.array([mx, my, 0.0]),
                                   np.array([1.0, 0.0, 0.0])),
                     fovy=PORT_TOP_FOVY_DEG)
    # From the far front-right corner, so the stacks, the labels, the ship and the arm show.
    stack_mid = lay.z_bottom(1 + lay.max_height / 2)
    target = np.array([(x0 + x1) / 2 - 0.05, my, stack_mid])
    eye = np.array([x1 + 0.3, y0 - 0.3, lay.safe_height_m(0.0) + 0.1])
    world.add_camera(name=PERSPECTIVE_CAMERA, pos=list(eye),
                     quat=look_at(eye, target, np.array([0.0, 0.0, 1.0])), fovy=50.0)
    add_contact_sensors(spec, (c.name for c in containers))
    return PortScene(spec.compile(), lay, tuple(containers), ship_slots)

