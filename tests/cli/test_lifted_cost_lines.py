"""FD-style cost lines for anytime runs improved by the lifted branch and bound (the port's
rules declare a lower bound): on a terminal's stderr only, never with --json or piped."""

from __future__ import annotations

import itertools
import json
import re
import sys

import pytest

from tests.cli.test_progress import COST, Terminal, terminal
from tests.conftest import ROOT
from vgp.cli import main

PORT = str(ROOT / "problems/port/small.yaml")
# A node budget, not the clock: the same improvements on any machine.
ARGV = ["solve", PORT, "--anytime-budget", "50"]


def _err(capsys: pytest.CaptureFixture[str]) -> tuple[str, str]:
    out = capsys.readouterr()
    err = sys.stderr.take() if isinstance(sys.stderr, Terminal) else out.err
    return out.out, err


def test_port_anytime_prints_cost_lines_on_a_terminal(
        capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    assert main(ARGV) == 0
    _, piped = _err(capsys)
    assert not COST.search(piped)
    terminal(monkeypatch)
    assert main(ARGV) == 0
    out, err = _err(capsys)
    found = [(float(t), int(c)) for t, c in COST.findall(err)]
    assert len(found) >= 2, err  # the first plan's cost, then a cheaper one from the search
    times, costs = zip(*found, strict=True)
    assert list(times) == sorted(times) and all(a > b for a, b in itertools.pairwise(costs))
    # the last line is the plan's cost, with its lower bound where one is known
    assert re.fullmatch(rf"; cost = {costs[-1]:g}( \(lower bound \d+, gap [\d.]+%\))?",
                        out.splitlines()[-1])
    assert main([*ARGV, "--json"]) == 0
    out, err = _err(capsys)
    assert not COST.search(err) and json.loads(out)["cost"] == costs[-1]
