"""What a command's time limit and the machine's memory allow, decided before the work starts.

A command's clock starts after start-up (:func:`start_clock`: the interpreter and the imports,
unified-planning's above all, the same seconds for every input) and covers everything after:
loading, grounding, search, improvement, validation, writing. What would not fit is refused
up front (:func:`check_scenario`, :func:`check_pddl_files`) with the size it would need; the
estimates are cheap (a few multiplications) and deliberately low, so that only inputs that
cannot fit are refused and the stages' own deadlines bound the rest.

The constants are seconds or bytes per unit of size, measured on the development machine
(idle); a slower machine gets fewer refusals and more time-outs, never a wrong answer."""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from vgp.errors import InputError
from vgp.files import check_file as check_input_file

if TYPE_CHECKING:
    from vgp.planning.inputs import Scenario

MEMORY_CAP_BYTES = 4 * 10**9  # what one command may build; the larger inputs are refused
# A port's problem holds its (move-cost from to) table: one entry per pair of slots.
PORT_ENTRY_S = 5e-6
PORT_ENTRY_BYTES = 250  # a dict entry, its key tuples and its value
# A board loads, becomes a task and is sized in time linear in its cells.
BOARD_CELL_S = 2e-5
BOARD_CELL_BYTES = 2000  # the cell's facts, names, distance offsets and indexes
# ... and the planner's set-up in time linear in its blocks: their facts built and indexed (a
# 200x200 board's 10,000 blocks: 0.7 s quiet, of which the lifted planner's indexes 0.5 s).
BOARD_BLOCK_S = 5e-5
# vgp's PDDL reader: seconds per byte of PDDL text (domains/port.pddl, 10.6 kB: 30-45 ms on a
# loaded machine; unified-planning's took 0.5-1.5 s); vgp's rule reader per byte of rules,
# uncached (port.rules, 16.9 kB: 0.35-0.48 s loaded; from the cache 20 ms).
PDDL_READ_S_PER_BYTE = 4e-6
RULES_READ_S_PER_BYTE = 3e-5
# YAML scenarios: seconds per byte read and checked (libyaml's parser: a 300x300 board's
# 360 kB in 0.08 s; PyYAML's Python one took 1.5 s).
YAML_S_PER_BYTE = 2e-7
# unified-planning's validation of a ground plan: it reads the domain and the problem (cost
# table cut to the plan's entries), then steps through the plan.
VALIDATE_S_PER_DOMAIN_BYTE = 1e-4
VALIDATE_S_PER_ELEMENT = 4e-3  # per object, initial fact, goal and cost entry
VALIDATE_S_PER_STEP = 6e-3
# Validation may take this share of the limit; where its estimate is larger, the plan is
# checked by vgp's task-level replay instead (and the outcome says so).
VALIDATE_SHARE = 0.5


# Set to 1, a command exits 0 where its clock would start: what a benchmark times then is the
# command's start-up (the interpreter, its imports, its arguments), the part a limit excludes.
EXIT_AT_CLOCK = "VGP_EXIT_AT_CLOCK"


def start_clock(up: bool = False) -> float:
    """Import what the command needs (unified-planning only where it will be used: ``up``),
    then return the clock's start (``time.monotonic()``): start-up is not the input's time."""
    if up:
        from vgp.pddl import quiet_up

        quiet_up()
    if os.environ.get(EXIT_AT_CLOCK) == "1":
        sys.stdout.flush()
        raise SystemExit(0)
    return time.monotonic()


def cut_to(limit: float | None, deadline: float | None) -> float | None:
    """``limit`` [s] cut to what is left until ``deadline`` (``time.monotonic()``; None:
    no deadline), at least a millisecond, so that a call still ends in its own timeout."""
    if deadline is None:
        return limit
    left = max(deadline - time.monotonic(), 1e-3)
    return left if limit is None else min(limit, left)


def _refuse(what: str, seconds: float, nbytes: float, time_limit: float | None,
            path: Path | None) -> None:
    """An InputError when ``seconds`` exceed the limit or ``nbytes`` the memory cap."""
    if nbytes > MEMORY_CAP_BYTES:
        raise InputError(f"{what}: it needs about {_size(nbytes)} of memory; the cap is "
                         f"{_size(MEMORY_CAP_BYTES)}", path)
    if time_limit is not None and seconds > time_limit:
        raise InputError(f"{what}: it needs about {seconds:.3g} s to load; the time limit is "
                         f"{time_limit:g} s", path)


def scenario_size(sc: Scenario) -> tuple[str, float, float]:
    """What loading ``sc`` into a planning problem costs: (a description of its size,
    seconds, bytes)."""
    # A scenario's class is loaded with it: the other kind's module is not imported for this.
    port, boards = sys.modules.get("vgp.model.port"), sys.modules.get("vgp.model.mixed_pieces")
    if port is not None and isinstance(sc, port.PortScenario):
        slots = sc.depth * sc.width * sc.max_height
        entries = slots * slots
        return (f"a port of {sc.depth} bays x {sc.max_height} tiers x {sc.width} columns has "
                f"{slots:,} slots and a move-cost table of {entries:.3g} entries",
                entries * PORT_ENTRY_S, entries * PORT_ENTRY_BYTES)
    if boards is not None and isinstance(sc, boards.MixedPiecesScenario):
        cells = sc.rows * sc.cols
        blocks = sum(x is not None for row in sc.initial for x in row)
        with_blocks = f" and {blocks:,} blocks" if blocks else ""
        return (f"a {sc.rows}x{sc.cols} board has {cells:,} cells{with_blocks}",
                cells * BOARD_CELL_S + blocks * BOARD_BLOCK_S, cells * BOARD_CELL_BYTES)
    return ("the scenario", 0.0, 0.0)


def check_scenario(sc: Scenario, time_limit: float | None, domain: Path | None = None
                   ) -> None:
    """Refuse ``sc`` (InputError, exit 2) where building its problem (and reading its PDDL
    ``domain``) would exceed the time limit or the memory cap."""
    what, seconds, nbytes = scenario_size(sc)
    if domain is not None and domain.is_file():
        seconds += domain.stat().st_size * PDDL_READ_S_PER_BYTE
    _refuse(what, seconds, nbytes, time_limit, sc.path)


def check_file(path: str | Path, time_limit: float | None) -> None:
    """Refuse a scenario file whose reading alone would exceed the time limit (after the
    reader's own checks: a regular file, within the size cap)."""
    p = check_input_file(path)
    size = p.stat().st_size
    if time_limit is not None and size * YAML_S_PER_BYTE > time_limit:
        raise InputError(f"a scenario of {size:,} bytes needs about "
                         f"{size * YAML_S_PER_BYTE:.3g} s to read; the time limit is "
                         f"{time_limit:g} s", p)


def check_rules(path: Path, time_limit: float, used: float) -> None:
    """Refuse a rule file whose reading would not fit in what ``used`` seconds leave of the
    time limit."""
    seconds = path.stat().st_size * RULES_READ_S_PER_BYTE if path.is_file() else 0.0
    if seconds > time_limit - used:
        raise InputError(f"reading the rule file needs about {seconds:.2g} s; loading took "
                         f"{used:.2g} s of the {time_limit:g} s time limit", path)


def check_pddl_files(paths: list[Path], time_limit: float | None) -> None:
    """Refuse a domain and problem whose reading alone would exceed the time limit (after the
    reader's own checks)."""
    sizes = [check_input_file(p).stat().st_size for p in paths]
    total = sum(sizes)
    seconds = total * PDDL_READ_S_PER_BYTE
    # The reader holds a few hundred bytes of objects per byte of text.
    _refuse(f"{total:,} bytes of PDDL", seconds, 300.0 * total, time_limit,
            paths[sizes.index(max(sizes))] if paths else None)


def validation_s(domain_bytes: int, elements: int, steps: int) -> float:
    """unified-planning's estimated seconds to validate a plan of ``steps`` actions."""
    return (VALIDATE_S_PER_DOMAIN_BYTE * domain_bytes + VALIDATE_S_PER_ELEMENT * elements
            + VALIDATE_S_PER_STEP * steps)


def validation_reserve(estimate: float, time_limit: float | None) -> float:
    """The seconds kept back from search for validation: the estimate where it fits in its
    share of the limit, else none (the replay checks the plan instead)."""
    if time_limit is None or math.isinf(time_limit):
        return 0.0
    return estimate if estimate <= VALIDATE_SHARE * time_limit else 0.0


# Writing a problem's PDDL text (a board's distance table: its formatted pieces joined).
EXPORT_S_PER_BYTE = 2e-8
EXPORT_CAP_BYTES = 10**9  # `vgp export-pddl --max-bytes`' default


def _size(n: float) -> str:
    return f"{n / 1e9:.3g} GB" if n >= 1e8 else f"{n / 1e6:.3g} MB"


def check_export(sc: Scenario, nbytes: int, entries: int, time_limit: float | None,
                 max_bytes: int) -> None:
    """Refuse to write ``nbytes`` of PDDL text (``entries`` function values) above
    ``max_bytes`` or where writing it would exceed ``time_limit`` [s]."""
    what = f"{scenario_size(sc)[0]}: its PDDL problem has {entries:,} function values"
    if nbytes > max_bytes:
        raise InputError(f"{what}, about {_size(nbytes)} of text; the cap is "
                         f"{_size(max_bytes)} (--max-bytes)", sc.path)
    seconds = nbytes * EXPORT_S_PER_BYTE
    if time_limit is not None and seconds > time_limit:
        raise InputError(f"{what}, about {_size(nbytes)}: it needs about {seconds:.3g} s to "
                         f"write; {time_limit:.3g} s of the time limit are left", sc.path)
