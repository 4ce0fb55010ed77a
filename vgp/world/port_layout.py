"""Port geometry in the world (paper Fig. 1) and the letters the containers wear.

The arm's base stands on the table top (z = 0); the port lies in front of it. Bays run along
+x, away from the arm, so the ship (``ship_at``, bay 0 by default) is the row nearest to the
base; columns run along -y, so a camera behind the arm looking along +x sees each bay as the
scenario draws it (column 1 on the left); tiers stack up along +z, one cell apart, as the
travel cost model counts them. A small container is a box of 0.8 x 0.8 cells by one tier, a
large one 0.8 x 1.8 cells (two columns), so neighbours keep a fifth of a cell between them.

The ship is a row of deck slots, each two cells wide so a large container fits (one cell when
the scenario has no large container, as the BRP instances: twice as many slots within the arm's
reach), centred on the ship's column; a container leaving the port takes the first free slot,
one coming in frees its slot. Slots are assigned here, not by the planner, for whom the ship is
a place, not a grid.

Labels: as the paper's blocks, containers carry one of the 12 letters on their top face (A V S
K P F on black, X Y Z T U W on white), so the one recogniser reads both domains. Scenario names
are free (A, B, C ... from ``generate_port``, c1 ... from the BRP instances), so
:func:`container_labels` assigns the printed letter deterministically: a container named by one
of the 12 letters wears that letter; the others, in natural name order (c2 before c10), take
the letters no container is named by in ``LABEL_ORDER`` (black and white by turns: A X V Y S Z
K T P U F W); past 12 containers the letters repeat in that order. Vision maps a letter read
back to the container by this map and the top's size (small or large); a letter worn by two
containers of one size identifies neither (:func:`containers_by_label`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from vgp.model.mixed_pieces import LETTERS
from vgp.model.port import Cell, Container, PortScenario, Size
from vgp.world.camera import GridGeometry

FOOTPRINT_FRACTION = 0.8  # container footprint per cell, so stacks keep a gap between them
NEAREST_ROW_M = 0.32  # the row nearest to the base: comfortably outside its footprint
# The arm's suction tool (vgp/exec/assets/arm.xml): the slim stem and the cup reach this far
# below the gripper's adapter (30 mm in radius, the next stack's face is 30 mm from the tool
# axis at 50 mm cells of 40 mm containers); every wider part of the arm is higher still.
TOOL_SLIM_M = 0.06
TOOL_CLEARANCE_M = 0.02  # adapter above the tallest neighbour at the deepest reach
_DIGITS_RE = re.compile(r"(\d+)")
#: The 12 letters, black and white by turns, in the order free labels are handed out.
LABEL_ORDER: tuple[str, ...] = tuple(
    x for pair in zip(LETTERS[:6], LETTERS[6:], strict=True) for x in pair)


def _natural(name: str) -> tuple[tuple[int, int | str], ...]:
    return tuple((1, int(p)) if p.isdigit() else (0, p) for p in _DIGITS_RE.split(name.lower()))


def container_labels(names: Iterable[str]) -> dict[str, str]:
    """The letter printed on each container's top face, by container name (module docstring):
    its own name when that is one of the 12 letters, else the next free letter."""
    ordered = sorted(set(names), key=_natural)
    labels = {n: n.upper() for n in ordered if n.upper() in LETTERS}
    free = [x for x in LABEL_ORDER if x not in labels.values()]
    rest = [n for n in ordered if n not in labels]
    for k, n in enumerate(rest):
        labels[n] = free[k] if k < len(free) else LABEL_ORDER[(k - len(free)) % len(LABEL_ORDER)]
    return {n: labels[n] for n in ordered}


def containers_by_label(containers: Iterable[Container]) -> dict[tuple[str, Size], str]:
    """(letter, size) -> the one container that wears the letter at that size; pairs worn by
    more than one container are left out (a reading of them names no container)."""
    cs = list(containers)
    labels = container_labels(c.name for c in cs)
    seen: dict[tuple[str, Size], list[str]] = {}
    for c in cs:
        seen.setdefault((labels[c.name], c.size), []).append(c.name)
    return {k: v[0] for k, v in seen.items() if len(v) == 1}


@dataclass(frozen=True)
class PortLayout:
    """Where the port's cells and the ship's slots are in the world, and the containers' sizes."""

    depth: int
    width: int
    max_height: int
    pitch_m: float  # cell edge: between bays, columns and tiers
    ship_at: Cell
    ship_slots: int
    x0_m: float  # x of bay 0
    y1_m: float  # y of column 1
    floor_z_m: float = 0.001  # just above the table top, which is drawn at z = 0
    slot_cells: int = 2  # deck slot width in cells: 2 fits a large container
    # Slots stacked per deck position: 1, or max_height when nothing is ever taken from the
    # ship (the BRP: 36 retrievals in a row of slots reach 0.9 m sideways, out of reach).
    deck_tiers: int = 1

    @classmethod
    def for_scenario(cls, scenario: PortScenario, ship_slots: int | None = None) -> PortLayout:
        """A layout whose nearest row is ``NEAREST_ROW_M`` out, port columns centred on y = 0.

        ``ship_slots`` defaults to the ship's containers plus every return and retrieval; the
        slots are one cell wide when no container is large.
        """
        s = scenario
        slots = ship_slots if ship_slots is not None else (
            len(s.initial.ship) + len(s.returns) + len(s.retrievals))
        nearest_bay = min(1, s.ship_at.bay)
        x0 = NEAREST_ROW_M - nearest_bay * s.cell_size
        y1 = (s.width - 1) / 2 * s.cell_size
        slot_cells = 2 if any(c.size is Size.LARGE for c in s.containers) else 1
        # Stacking on the deck only when no container starts there: one taken from the ship
        # must not lie under another.
        tiers = 1 if s.initial.ship or slot_cells > 1 else s.max_height
        return cls(s.depth, s.width, s.max_height, s.cell_size, s.ship_at, max(1, slots), x0, y1,
                   slot_cells=slot_cells, deck_tiers=tiers)

    # ---- sizes -----------------------------------------------------------------------------

    def half_extents(self, size: Size) -> tuple[float, float, float]:
        """Box half extents (x, y, z) [m] of a container."""
        f = FOOTPRINT_FRACTION * self.pitch_m
        wide = f + (self.pitch_m if size is Size.LARGE else 0.0)
        return f / 2, wide / 2, self.pitch_m / 2

    @property
    def box_height_m(self) -> float:
        return self.pitch_m

    # ---- positions -------------------------------------------------------------------------

    def x_of(self, bay: float) -> float:
        return self.x0_m + bay * self.pitch_m

    def y_of(self, column: float) -> float:
        return self.y1_m - (column - 1) * self.pitch_m

    def z_bottom(self, tier: float) -> float:
        """Height of the bottom face of a container standing in ``tier`` (tier 1: the floor)."""
        return self.floor_z_m + (tier - 1) * self.pitch_m

    def centre(self, size: Size, anchor: Cell) -> tuple[float, float, float]:
        """World centre of a container whose (left) cell is ``anchor``."""
        column = anchor.column + (0.5 if size is Size.LARGE else 0.0)
        return (self.x_of(anchor.bay), self.y_of(column),
                self.z_bottom(anchor.tier) + self.box_height_m / 2)

    def slot_xy(self, slot: int) -> tuple[float, float]:
        """Centre of ship slot ``slot``: a row of slots centred on the ship's column (on its
        two columns for two-cell slots)."""
        if not 0 <= slot < self.ship_slots:
            raise ValueError(f"ship slot {slot} does not exist (0..{self.ship_slots - 1})")
        k, pos = self.slot_cells, slot // self.deck_tiers
        column = self.ship_at.column + (k - 1) / 2 + k * (pos - (self.deck_positions - 1) / 2)
        return self.x_of(self.ship_at.bay), self.y_of(column)

    def slot_centre(self, slot: int) -> tuple[float, float, float]:
        x, y = self.slot_xy(slot)
        tier = self.ship_at.tier + slot % self.deck_tiers
        return x, y, self.z_bottom(tier) + self.box_height_m / 2

    @property
    def deck_positions(self) -> int:
        """Slot positions along the deck (each holds ``deck_tiers`` slots, bottom first)."""
        return -(-self.ship_slots // self.deck_tiers)

    @property
    def top_tier(self) -> int:
        """The highest tier a container can stand in, in the port or on the deck."""
        return max(self.max_height, self.ship_at.tier + self.deck_tiers - 1)

    @property
    def slot_half_width_m(self) -> float:
        return self.slot_cells * self.pitch_m / 2

    @property
    def deck_top_m(self) -> float:
        return self.z_bottom(self.ship_at.tier)

    def safe_height_m(self, clearance_m: float) -> float:
        """Tool height for transfers: a carried container clears the tallest stack and deck."""
        return self.z_bottom(self.top_tier + 1) + self.box_height_m + clearance_m

    def tool_extension_m(self) -> float:
        """How much the tool's slim stem must be lengthened so the cup reaches the top of a
        tier-1 container next to a stack of ``max_height`` (or the deck) with the adapter
        and the wrist ``TOOL_CLEARANCE_M`` above that stack (issue 19: the wrist flange
        passed through the next stack)."""
        depth = (self.top_tier - 1) * self.box_height_m
        return max(0.0, depth + TOOL_CLEARANCE_M - TOOL_SLIM_M)

    def base_height_m(self) -> float:
        """The arm's base stands on a pedestal as high as the tool is lengthened: the joints
        then take, for every tool position, the posture they take with the short tool, so
        the longer tool costs no reach."""
        return self.tool_extension_m()

    def port_centre_xy(self) -> tuple[float, float]:
        return self.x_of((1 + self.depth) / 2), self.y_of((1 + self.width) / 2)

    def floor_xy(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) [m] of the port floor: its cells."""
        p = self.pitch_m
        return (self.x_of(1) - p / 2, self.x_of(self.depth) + p / 2,
                self.y_of(self.width) - p / 2, self.y_of(1) + p / 2)

    def deck_xy(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) [m] of the ship's deck: its row of slots."""
        sx = self.x_of(self.ship_at.bay)
        sy = (self.slot_xy(0)[1] + self.slot_xy(self.ship_slots - 1)[1]) / 2
        half_y = self.deck_positions * self.slot_half_width_m
        return sx - self.pitch_m / 2, sx + self.pitch_m / 2, sy - half_y, sy + half_y

    def extent_xy(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) [m] of the port's cells and the ship's slots."""
        xs = [self.x_of(1) - self.pitch_m / 2, self.x_of(self.depth) + self.pitch_m / 2]
        ys = [self.y_of(1) + self.pitch_m / 2, self.y_of(self.width) - self.pitch_m / 2]
        for k in (0, self.ship_slots - 1):
            x, y = self.slot_xy(k)
            xs += [x - self.pitch_m / 2, x + self.pitch_m / 2]
            ys += [y - self.slot_half_width_m, y + self.slot_half_width_m]
        return min(xs), max(xs), min(ys), max(ys)

    # ---- reading positions back ------------------------------------------------------------

    def nearest_anchor(self, size: Size, centre_m: Sequence[float]) -> tuple[Cell, float]:
        """The (left) cell a container centred at ``centre_m`` stands in, and its distance
        from that cell's nominal centre [m]; the cell may lie outside the grid."""
        x, y, z = (float(v) for v in centre_m)
        bay = round((x - self.x0_m) / self.pitch_m)
        column_f = (self.y1_m - y) / self.pitch_m + 1 - (0.5 if size is Size.LARGE else 0.0)
        tier = round((z - self.box_height_m / 2 - self.floor_z_m) / self.pitch_m) + 1
        anchor = Cell(bay, tier, round(column_f))
        return anchor, math.dist((x, y, z), self.centre(size, anchor))

    def in_port(self, size: Size, anchor: Cell) -> bool:
        last = anchor.column + (1 if size is Size.LARGE else 0)
        return (1 <= anchor.bay <= self.depth and 1 <= anchor.tier <= self.max_height
                and anchor.column >= 1 and last <= self.width)

    def slot_at(self, centre_m: Sequence[float]) -> int | None:
        """The ship slot whose footprint holds the point ``centre_m`` (x, y; with z, the slot
        of that tier in a stacked deck position, else its bottom slot), if any."""
        x, y = float(centre_m[0]), float(centre_m[1])
        for k in range(0, self.ship_slots, self.deck_tiers):
            sx, sy = self.slot_xy(k)
            if abs(x - sx) < self.pitch_m / 2 and abs(y - sy) < self.slot_half_width_m:
                if len(centre_m) < 3:
                    return k
                tier = round((float(centre_m[2]) - self.slot_centre(k)[2]) / self.pitch_m)
                return min(k + max(0, tier), self.ship_slots - 1, k + self.deck_tiers - 1)
        return None

def port_geometry(layout: PortLayout) -> GridGeometry:
    """The port floor as a grid: row 0 is the far bay (``depth``), row ``depth - 1`` bay 1;
    column ``k`` is the scenario's column ``k + 1``."""
    p = layout.pitch_m
    return GridGeometry(layout.depth, layout.width, p,
                        (layout.x_of(layout.depth) + p / 2, layout.y_of(1) + p / 2),
                        layout.floor_z_m)
