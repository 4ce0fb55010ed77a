"""bench/brp.py and bench/planners.py run their instances through the campaign runner: the
same rows in sequence and on Ray, a progress bar on a terminal only."""

from __future__ import annotations

import subprocess
import sys

import pytest

from tests.cli.test_progress import Terminal
from tests.conftest import ROOT

BRP = [sys.executable, str(ROOT / "bench" / "brp.py"), "--classes", "3x3", "--instances", "3",
       "--planners", "rules,minmax", "--time-limit", "20"]


def _rows(out: str) -> list[list[str]]:
    """The per-instance rows without their time columns (instance, planner, status, reloc,
    first, opt)."""
    return [ln.split()[:6] for ln in out.splitlines() if ln.startswith("data")]


def _summary(out: str) -> list[list[str]]:
    """The summary's class rows up to the gap to the optima (class, planner, solved, mean
    relocations, mean optimum, gap)."""
    return [ln.split()[:6] for ln in out.splitlines() if ln.startswith("3x3 ")]


def test_brp_rows_the_same_in_sequence_and_on_ray() -> None:
    pytest.importorskip("ray")
    seq = subprocess.run(BRP, capture_output=True, text=True, cwd=ROOT, timeout=600)
    par = subprocess.run([*BRP, "--workers", "2"], capture_output=True, text=True, cwd=ROOT,
                         timeout=600)
    assert seq.returncode == 0 and par.returncode == 0, seq.stderr + par.stderr
    # Rows print as instances finish (on Ray, in any order); the summary is in class order.
    assert len(_rows(seq.stdout)) == 6 and sorted(_rows(par.stdout)) == sorted(_rows(seq.stdout))
    assert _summary(par.stdout) == _summary(seq.stdout) and len(_summary(seq.stdout)) == 2
    assert "\x1b[" not in seq.stdout + seq.stderr  # piped: no bar, no control codes


def test_bench_bar_on_a_terminal_only(monkeypatch: pytest.MonkeyPatch,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    import bench.brp

    argv = BRP[2:]
    tty = Terminal()
    monkeypatch.setattr(sys, "stderr", tty)
    assert bench.brp.main(argv) == 0
    err = tty.take()
    assert "\x1b[" in err and "instances" in err  # rich's bar on the terminal's stderr
    assert len(_rows(capsys.readouterr().out)) == 6  # the rows stay on (piped) stdout
    assert bench.brp.main([*argv, "--quiet"]) == 0
    assert tty.take() == ""
    assert _rows(capsys.readouterr().out) == []  # --quiet: the summary only
