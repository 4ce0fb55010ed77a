"""The same command with the same seed (or budget) twice gives the same answer (issue 15
class 7): identical JSON apart from the clock readings, which are named ``*_wall_s`` /
``*_wall_ms`` (or ``wall_s``; ``vgp solve``'s whole-command ``time_s``, a name the
command-line contract fixes) and dropped here by that name, and the same monitor lines.

Each run is a process of its own, so string hashing (``PYTHONHASHSEED``) differs between the
two as it would between two users' runs."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
MIXED_RUN = ROOT / "problems" / "mixed_pieces" / "demo_run.yaml"
MIXED = ROOT / "problems" / "mixed_pieces" / "tiny.yaml"
PORT = ROOT / "problems" / "port" / "small.yaml"


CLOCK_NAMES = {"time_s"}  # vgp solve's whole-command time


def without_wall_times(value: Any) -> Any:
    """``value`` with every field named as a clock reading dropped, at any depth."""
    if isinstance(value, dict):
        return {k: without_wall_times(v) for k, v in value.items()
                if "wall" not in k.split("_") and k not in CLOCK_NAMES}
    if isinstance(value, list):
        return [without_wall_times(v) for v in value]
    return value


def vgp(*args: str | Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    env.pop("PYTHONHASHSEED", None)
    return subprocess.run([sys.executable, "-m", "vgp.cli", *map(str, args)], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=900)


def twice(*args: str | Path, db: Path | None = None) -> list[subprocess.CompletedProcess[str]]:
    """Two runs; ``db``: a plan base made afresh for each (learned values persist in it)."""
    runs = []
    for _ in range(2):
        if db is not None:
            for p in db.parent.glob(db.name + "*"):
                p.unlink()
        run = vgp(*args, *(("--db", db) if db is not None else ()))
        assert run.returncode in (0, 1), run.stderr
        runs.append(run)
    return runs


def test_the_filter_drops_clock_readings_by_name_only() -> None:
    data = {"wall_s": 1.0, "time_s": 2.0, "decision_wall_ms_max": 3.0, "cost": 4,
            "planning_time_s": 5.0, "walls": 6, "nested": [{"planning_wall_s": 7.0, "x": 8}]}
    assert without_wall_times(data) == {"cost": 4, "planning_time_s": 5.0, "walls": 6,
                                        "nested": [{"x": 8}]}


def test_solve_with_an_anytime_budget(tmp_path: Path) -> None:
    for scenario in (MIXED, PORT):
        a, b = twice("solve", scenario, "--anytime-budget", "300", "--json")
        first, second = json.loads(a.stdout), json.loads(b.stdout)
        assert first["status"] == "solved" and "time_s" in first
        assert without_wall_times(first) == without_wall_times(second)


def test_run_symbolic_with_a_seed(tmp_path: Path) -> None:
    # Mixed pieces with --json, the port as text: the monitor lines (stderr) every time.
    a, b = twice("run", MIXED_RUN, "--symbolic", "--seed", "3", "--events", "0.3", "--json",
                 db=tmp_path / "mixed.sqlite")
    first, second = json.loads(a.stdout), json.loads(b.stdout)
    assert sum(first["replans"].values()) >= 3  # decisions were made, and learned from
    assert a.stderr == b.stderr and a.stderr.count("\n") >= 20
    assert first["monitor"] == a.stderr.splitlines()
    assert without_wall_times(first) == without_wall_times(second)
    assert first["planning_wall_s"] > 0 and first["threshold"] == second["threshold"]
    a, b = twice("run", PORT, "--symbolic", "--seed", "5", "--events", "0.4",
                 db=tmp_path / "port.sqlite")
    assert " -> " in a.stderr  # a decision
    assert a.stderr == b.stderr and a.stdout == b.stdout


def test_experiment_with_a_seed() -> None:
    # The reproducer: its learned thresholds were 1.1202 in one run and 1.1284 in the next.
    a, b = twice("experiment", "--symbolic", "--seed", "4", "--episodes", "3", "--json")
    first, second = json.loads(a.stdout), json.loads(b.stdout)
    assert first["learned"]["threshold"].keys() == {"mixed_pieces", "port"}
    assert without_wall_times(first) == without_wall_times(second)
    assert a.stderr == b.stderr  # the progress lines: modelled planning times only
    assert "decision_wall_ms_median" in first["learned"]
