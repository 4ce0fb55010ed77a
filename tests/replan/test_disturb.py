"""Disturbances: parsing the scenario's ``events`` with positions, seeded resolution, effects."""

from __future__ import annotations

import random
from collections import Counter
from pathlib import Path

import pytest

from vgp.errors import InputError
from vgp.model.mixed_pieces import grid_cells
from vgp.model.port import generate_port
from vgp.planning import load_scenario
from vgp.replan.disturb import Disturbance, Schedule, apply_moves, load_events, resolve
from vgp.replan.domain import MixedAdapter, PortAdapter
from vgp.replan.world import MixedState

ROOT = Path(__file__).resolve().parents[2]
MIXED = """domain: mixed_pieces
arm: [0, 0]
initial: |
  A . X .
  . V . A
goal: |
  . X . A
  A . V .
"""


def _write(tmp_path: Path, text: str, name: str = "s.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_events_parse(tmp_path: Path) -> None:
    p = _write(tmp_path, MIXED + "events:\n  - {at_step: 3, mix: 4}\n"
               "  - {at_step: 0, drift: 0.002}\n  - {at_step: 2, move: [1, 1], to: [0, 3]}\n"
               "  - at_step: 5\n    swap: [0, 0]\n    to: [0, 2]\n")
    events = load_events(p, load_scenario(p))
    assert [(d.at_step, d.kind) for d in events] == [(3, "mix"), (0, "drift"), (2, "move"),
                                                      (5, "swap")]
    assert events[0].count == 4 and events[1].rate == 0.002
    assert events[2].cell == (1, 1) and events[2].to == (0, 3)
    assert events[3].cell == (0, 0) and events[3].to == (0, 2)
    assert Schedule("mixed_pieces", events).drift == 0.002


@pytest.mark.parametrize(("events", "line", "col", "message"), [
    ("  - {at_step: 3, mixx: 4}\n", 10, 18, "unknown event key 'mixx'"),
    ("  - {mix: 4}\n", 10, 5, "an event needs 'at_step'"),
    ("  - {at_step: -1, mix: 4}\n", 10, 15, "at_step must be a whole number >= 0"),
    ("  - {at_step: 1, mix: 0}\n", 10, 23, "mix must be a number of blocks >= 1"),
    ("  - {at_step: 1, mix: 1}\n  - {at_step: 2, move: [5, 0]}\n", 11, 24,
     "move: cell [5, 0] is outside the 2x4 board"),
    ("  - {at_step: 1, misplace: A}\n", 10, 28, "'misplace' is not a mixed_pieces event"),
    ("  - {at_step: 1, mix: 2, drift: 0.1}\n", 10, 5, "exactly one kind"),
    ("  - {at_step: 1, swap: [0, 0]}\n", 10, 24, "swap needs 'to'"),
    ("  - {at_step: 1, drift: 0.1, to: [0, 0]}\n", 10, 34, "'to' does not go with 'drift'"),
    ("  - 3\n", 10, 5, "an event is a mapping"),
])
def test_event_errors_have_positions(tmp_path: Path, events: str, line: int, col: int,
                                     message: str) -> None:
    p = _write(tmp_path, MIXED + "events:\n" + events)
    with pytest.raises(InputError) as err:
        load_events(p, load_scenario(p))
    assert (err.value.line, err.value.col) == (line, col), err.value.location_message()
    assert message in err.value.message
    assert err.value.location_message().startswith(f"{p}:{line}:{col}: ")


def test_events_must_be_a_list(tmp_path: Path) -> None:
    p = _write(tmp_path, MIXED + "events: 3\n")
    with pytest.raises(InputError, match="events must be a list") as err:
        load_events(p, load_scenario(p))
    assert (err.value.line, err.value.col) == (9, 9)


def test_port_scenario_accepts_events(tmp_path: Path) -> None:
    text = (ROOT / "problems/port/small.yaml").read_text(encoding="utf-8")
    p = _write(tmp_path, text + "events:\n  - {at_step: 2, misplace: C, to: [2, 1, 4]}\n"
               "  - {at_step: 1, misplace: NOPE}\n")
    sc = load_scenario(p)  # the loader's unknown-key check lets 'events' through
    with pytest.raises(InputError, match="unknown container 'NOPE'") as err:
        load_events(p, sc)
    assert err.value.line == text.count("\n") + 3
    p.write_text(text + "events:\n  - {at_step: 2, misplace: C, to: [2, 1, 4]}\n")
    (d,) = load_events(p, sc)
    assert (d.kind, d.label, d.to) == ("misplace", "C", (2, 1, 4))


def test_mix_is_seeded_and_keeps_letters() -> None:
    sc = load_scenario(ROOT / "problems/mixed_pieces/demo.yaml")
    ad = MixedAdapter(sc)  # type: ignore[arg-type]
    s = ad.initial()
    d = Disturbance(0, "mix", count=4)
    a = resolve(d, sc, s, random.Random(7))
    b = resolve(d, sc, s, random.Random(7))
    assert a == b and a.moves
    after = apply_moves(s, a.moves)
    assert isinstance(after, MixedState)
    assert Counter(t for _, t in grid_cells(after.grid)) == Counter(
        t for _, t in grid_cells(s.grid))
    assert after.grid != s.grid
    assert ad.dm(s, after) > 0


def test_move_swap_and_skips() -> None:
    sc = load_scenario(ROOT / "problems/mixed_pieces/demo.yaml")
    s = MixedAdapter(sc).initial()  # type: ignore[arg-type]
    rng = random.Random(0)
    moved = resolve(Disturbance(0, "move", cell=(0, 0), to=(0, 1)), sc, s, rng)
    assert isinstance(moved.moves[0].label, str)
    grid = apply_moves(s, moved.moves).grid  # type: ignore[union-attr]
    assert grid[0][0] is None and grid[0][1] == "A"
    assert not resolve(Disturbance(0, "move", cell=(0, 1)), sc, s, rng).moves
    assert "skipped" in resolve(Disturbance(0, "move", cell=(0, 0), to=(0, 2)), sc, s, rng).note
    swapped = apply_moves(s, resolve(Disturbance(0, "swap", cell=(0, 0), to=(0, 2)), sc, s,
                                     rng).moves)
    assert swapped.grid[0][0] == "X" and swapped.grid[0][2] == "A"  # type: ignore[union-attr]
    drift = resolve(Disturbance(0, "drift", rate=0.01), sc, s, rng)
    assert not drift.moves and "simulation only" in drift.note


def test_misplace_keeps_the_port_valid() -> None:
    sc = generate_port(3)
    ad = PortAdapter(sc)
    s = ad.initial()
    for seed in range(10):
        r = resolve(Disturbance(0, "misplace"), sc, s, random.Random(seed))
        assert len(r.moves) == 1
        after = apply_moves(s, r.moves)
        assert after != s
        assert not list(sc.state_problems(after))  # type: ignore[arg-type]
        assert ad.dm(s, after) > 0
        back = ad.direct_repair(after, s)
        assert back is not None and ad.run(after, back)[0][-1] == s


def test_random_schedule_depends_on_seed_and_step_only() -> None:
    a = Schedule("mixed_pieces", rate=0.5, seed=3)
    b = Schedule("mixed_pieces", rate=0.5, seed=3)
    steps = range(40)
    drawn = [a.due(k) for k in steps]
    assert [b.due(k) for k in reversed(steps)][::-1] == drawn
    assert 5 < sum(bool(d) for d in drawn) < 35
    assert {d.kind for ds in drawn for d in ds} <= {"move", "swap", "mix"}
    assert [Schedule("mixed_pieces", rate=0.5, seed=4).due(k) for k in steps] != drawn
    assert all(d.kind == "misplace" for k in steps for d in Schedule("port", (), 1.0).due(k))
    with pytest.raises(InputError):
        Schedule("port", (), 1.5)


def test_mix_note_names_every_block_drawn() -> None:
    """``N blocks mixed`` lists N blocks: those moved with their cells, those that stayed."""
    sc = load_scenario(ROOT / "problems/mixed_pieces/demo.yaml")
    s = MixedAdapter(sc).initial()  # type: ignore[arg-type]
    stays = 0
    for seed in range(40):
        r = resolve(Disturbance(0, "mix", count=4), sc, s, random.Random(seed))
        head, _, rest = r.note.partition(": ")
        moved, _, stayed = rest.partition("; stayed: ")
        named = (len(moved.split(", ")) if r.moves else 0) + (
            len(stayed.split(", ")) if stayed else 0)
        assert head == "4 blocks mixed" and named == 4, r.note
        assert len(r.moves) == (moved.count("->") if r.moves else 0)
        stays += bool(stayed)
    assert stays > 0  # some draw leaves a block in its cell
