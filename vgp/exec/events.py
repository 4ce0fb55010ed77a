"""Seeded exogenous events: the world changing behind the plan's back (paper §4's reason for
execution monitoring). Between steps a block may be moved, swapped or removed, or a port
container knocked a cell aside; during a loaded transfer the vacuum may fail; the joint encoders
drift, the offset growing with time (the paper's "timely accumulating mechanical errors").

The schedule draws from one ``numpy`` generator seeded once, and chooses among blocks in name
order, so the same seed and plan give the same events and the same final poses.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from vgp.exec.motion import ActionLike
from vgp.exec.physics import ArmSimulation
from vgp.exec.port_moves import cell_token, port_move
from vgp.exec.port_sim import PortSimulation
from vgp.exec.sim import Simulation
from vgp.model.mixed_pieces import Cell, cell_name
from vgp.model.port import Cell as PortCell


@dataclass(frozen=True)
class EventConfig:
    """Probabilities per step boundary (move, swap, remove) or per loaded transfer (vacuum)."""

    p_move: float = 0.0
    p_swap: float = 0.0
    p_remove: float = 0.0
    p_vacuum_loss: float = 0.0
    drift_rad_s: float = 0.0  # standard deviation of each joint's offset drift rate
    move_offset_m: float = 0.0  # a moved block lands up to this far off its cell centre

    def __post_init__(self) -> None:
        for name in ("p_move", "p_swap", "p_remove", "p_vacuum_loss"):
            p = getattr(self, name)
            if not 0.0 <= p <= 1.0:
                raise ValueError(f"{name} must be a probability in [0, 1], got {p}")
        if self.drift_rad_s < 0 or self.move_offset_m < 0:
            raise ValueError("drift_rad_s and move_offset_m must not be negative")


class EventKind(Enum):
    MOVE = "move"
    SWAP = "swap"
    REMOVE = "remove"
    KNOCK = "knock"
    VACUUM_LOSS = "vacuum-loss"
    DRIFT = "drift"


@dataclass(frozen=True)
class Event:
    before_step: int  # the plan step it happened before (or during, for vacuum loss)
    kind: EventKind
    description: str


def _start_drift(sim: ArmSimulation, rng: np.random.Generator, sigma: float) -> list[Event]:
    if sigma <= 0:
        return []
    rate = rng.normal(0.0, sigma, size=sim.drift_rate_rad_s.shape)
    sim.set_drift(rate)
    return [Event(0, EventKind.DRIFT, "joint drift [mrad/s]: "
                  + ", ".join(f"{1000 * r:+.2f}" for r in rate))]


class ExogenousEvents:
    """Applies a seeded random schedule of :class:`EventConfig` events to a simulation."""

    def __init__(self, config: EventConfig, seed: int) -> None:
        self.config = config
        self.rng = np.random.default_rng(seed)

    def start(self, sim: Simulation) -> list[Event]:
        """Draw the drift rates (fixed for the run, so the offset grows linearly)."""
        return _start_drift(sim, self.rng, self.config.drift_rad_s)

    def _board_blocks(self, sim: Simulation) -> list[tuple[str, str, Cell]]:
        """(body, letter, cell) of the blocks standing on the board, in name order."""
        out = []
        held = sim.held.body.name if sim.held is not None else None
        for b in sim.blocks:
            if b.name == held:
                continue
            p = sim.block_position(b.name)
            cell, _ = sim.layout.nearest_cell(float(p[0]), float(p[1]))
            if cell is not None:
                out.append((b.name, b.letter, cell))
        return out

    def before_step(self, sim: Simulation, index: int, action: ActionLike) -> list[Event]:
        """Sample and apply the events that happen just before step ``index``."""
        cfg, rng = self.config, self.rng
        events: list[Event] = []
        # Draw every die each time so one event's outcome does not shift the others' stream.
        roll_move, roll_swap, roll_remove, roll_vac = rng.random(4)
        if roll_move < cfg.p_move:
            blocks = self._board_blocks(sim)
            taken = {c for _, _, c in blocks}
            empty = [c for c in ((r, k) for r in range(sim.layout.rows)
                                 for k in range(sim.layout.cols)) if c not in taken]
            if blocks and empty:
                name, letter, src = blocks[int(rng.integers(len(blocks)))]
                dst = empty[int(rng.integers(len(empty)))]
                off = rng.uniform(-cfg.move_offset_m, cfg.move_offset_m, size=2)
                sim.move_block(name, dst, (float(off[0]), float(off[1])))
                events.append(Event(index, EventKind.MOVE,
                                    f"{letter} moved from {cell_name(src)} to {cell_name(dst)}"))
        if roll_swap < cfg.p_swap:
            blocks = self._board_blocks(sim)
            pairs = [(a, b) for i, a in enumerate(blocks) for b in blocks[i + 1 :] if a[1] != b[1]]
            if pairs:
                a, b = pairs[int(rng.integers(len(pairs)))]
                sim.swap_blocks(a[0], b[0])
                what = f"{a[1]} at {cell_name(a[2])} swapped with {b[1]} at {cell_name(b[2])}"
                events.append(Event(index, EventKind.SWAP, what))
        if roll_remove < cfg.p_remove:
            blocks = self._board_blocks(sim)
            if blocks:
                name, letter, src = blocks[int(rng.integers(len(blocks)))]
                sim.remove_block(name)
                what = f"{letter} removed from {cell_name(src)}"
                events.append(Event(index, EventKind.REMOVE, what))
        if roll_vac < cfg.p_vacuum_loss and sim.held is not None and action.name == "move-arm":
            at = float(rng.uniform(0.2, 0.8))
            sim.schedule_vacuum_loss(at)
            events.append(Event(index, EventKind.VACUUM_LOSS,
                                f"vacuum fails {100 * at:.0f} % into the transfer with "
                                f"{sim.held.body.label}"))
        if any(e.kind is not EventKind.VACUUM_LOSS for e in events):
            sim.settle(0.05)
        return events


@dataclass(frozen=True)
class PortEventConfig:
    """Port events: per step boundary a container is knocked a cell aside (``p_knock``), per
    loaded transfer the vacuum fails (``p_vacuum_loss``); joints drift as for mixed pieces."""

    p_knock: float = 0.0
    p_vacuum_loss: float = 0.0
    drift_rad_s: float = 0.0

    def __post_init__(self) -> None:
        for name in ("p_knock", "p_vacuum_loss"):
            p = getattr(self, name)
            if not 0.0 <= p <= 1.0:
                raise ValueError(f"{name} must be a probability in [0, 1], got {p}")
        if self.drift_rad_s < 0:
            raise ValueError("drift_rad_s must not be negative")


_NEIGHBOURS = ((1, 0), (-1, 0), (0, 1), (0, -1))  # (bay, column) steps


class PortEvents:
    """Applies a seeded random schedule of :class:`PortEventConfig` events to a port."""

    def __init__(self, config: PortEventConfig, seed: int) -> None:
        self.config = config
        self.rng = np.random.default_rng(seed)

    def start(self, sim: PortSimulation) -> list[Event]:
        return _start_drift(sim, self.rng, self.config.drift_rad_s)

    @staticmethod
    def knock_options(sim: PortSimulation) -> list[tuple[str, PortCell, PortCell]]:
        """(container, from, to) for every uncovered container that can be pushed one cell
        along the depth or the width onto a flat support, in name order."""
        ws = sim.world_state()
        sc, heights = sim.scenario, sim.stack_heights(ws)
        filled = {x for n, a in ws.state.placed for x in sc.container(n).cells(a)}
        out = []
        for name, anchor in ws.state.placed:
            c = sc.container(name)
            cells = c.cells(anchor)
            if any(x.over() in filled for x in cells):
                continue
            own = {(x.bay, x.column) for x in cells}
            for db, dw in _NEIGHBOURS:
                target = [(x.bay + db, x.column + dw) for x in cells]
                if not all(t in heights for t in target):
                    continue
                # The pushed container's own cells no longer support it.
                levels = {heights[t] - (1 if t in own else 0) for t in target}
                if len(levels) != 1:
                    continue
                tier = levels.pop() + 1
                if tier > sc.max_height:
                    continue
                out.append((name, anchor, PortCell(anchor.bay + db, tier, anchor.column + dw)))
        return sorted(out)

    def before_step(self, sim: PortSimulation, index: int, action: ActionLike) -> list[Event]:
        """Sample and apply the events that happen just before step ``index``."""
        cfg, rng = self.config, self.rng
        events: list[Event] = []
        roll_knock, roll_vac = rng.random(2)
        if roll_knock < cfg.p_knock:
            options = self.knock_options(sim)
            if options:
                name, src, dst = options[int(rng.integers(len(options)))]
                sim.knock(name, dst)
                sim.settle(0.1)
                events.append(Event(index, EventKind.KNOCK, f"{name} knocked from "
                                    f"{cell_token(src)} to {cell_token(dst)}"))
        if roll_vac < cfg.p_vacuum_loss and port_move(sim.scenario, action.name,
                                                      action.args).moves:
            at = float(rng.uniform(0.2, 0.8))
            sim.schedule_vacuum_loss(at)
            events.append(Event(index, EventKind.VACUUM_LOSS, f"vacuum fails {100 * at:.0f} % "
                                f"into the transfer of step {index}"))
        return events
