"""Progress: lines and bars on a terminal's stderr only; nothing extra when piped or --json;
--quiet silences them."""

from __future__ import annotations

import io
import itertools
import re
import sys

import pytest

from tests.conftest import ROOT
from vgp.cli import main

DEMO = str(ROOT / "problems/mixed_pieces/demo.yaml")
SMALL = ["--rows", "4", "--cols", "4", "--blocks", "5", "--labels", "2", "--improve", "0"]
COST = re.compile(r"^\[t=(\d+\.\d+)s\] best cost (\d+)$", re.M)


class Terminal(io.StringIO):
    """A stderr that says it is a terminal (pytest's capture is not one)."""

    def isatty(self) -> bool:
        return True

    def take(self) -> str:
        text = self.getvalue()
        self.seek(0)
        self.truncate()
        return text


def terminal(monkeypatch: pytest.MonkeyPatch) -> Terminal:
    """Called in the test body: capsys sets its own stderr again as each test phase starts."""
    tty = Terminal()
    monkeypatch.setattr(sys, "stderr", tty)
    return tty


def _anytime(capsys: pytest.CaptureFixture[str], *extra: str) -> tuple[str, str]:
    assert main(["solve", DEMO, "--anytime-budget", "400", *extra]) == 0
    out = capsys.readouterr()
    err = sys.stderr.take() if isinstance(sys.stderr, Terminal) else out.err
    return out.out, err


def test_anytime_on_a_terminal_prints_fd_style_cost_lines(
        capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    terminal(monkeypatch)
    out, err = _anytime(capsys)
    found = [(float(t), int(c)) for t, c in COST.findall(err)]
    assert len(found) >= 2, err  # the first plan's cost, then at least one better
    times, costs = zip(*found, strict=True)
    assert list(times) == sorted(times) and all(a > b for a, b in itertools.pairwise(costs))
    # the last line is the plan's cost, with its lower bound where one is known
    assert re.fullmatch(rf"; cost = {costs[-1]:g}( \(lower bound \d+, gap [\d.]+%\))?",
                        out.splitlines()[-1])
    assert not COST.search(_anytime(capsys, "--json")[1])
    _, quiet = _anytime(capsys, "--quiet")
    assert quiet == ""  # neither lines nor the summary


def test_anytime_piped_prints_no_cost_lines(capsys: pytest.CaptureFixture[str]) -> None:
    _, err = _anytime(capsys)
    assert not COST.search(err) and err.startswith("; gps:")


def test_experiment_bar_on_a_terminal_and_quiet(monkeypatch: pytest.MonkeyPatch) -> None:
    tty = terminal(monkeypatch)
    argv = ["experiment", "--episodes", "1", "--symbolic", "--domain", "mixed_pieces",
            "--policies", "learned,replan", *SMALL]
    assert main(argv) == 0
    err = tty.take()
    assert err.count("episode 1/1") == 2  # the lines scroll above the (transient) bar
    assert "\x1b[" in err and "episodes" in err  # ... drawn by rich
    assert main([*argv, "--quiet"]) == 0
    assert tty.take() == ""


def test_experiment_piped_keeps_its_plain_lines(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["experiment", "--episodes", "1", "--symbolic", "--domain", "mixed_pieces",
            "--policies", "learned", *SMALL]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert err.splitlines()[0].startswith("episode 1/1 mixed_pieces learned")
    assert "\x1b[" not in err  # no terminal control codes in a pipe


def test_run_quiet_drops_the_monitor_lines(tmp_path: object,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    run = ["run", str(ROOT / "problems/mixed_pieces/demo_run.yaml"), "--symbolic", "--db",
           f"{tmp_path}/p.sqlite"]
    assert main([*run, "--quiet"]) == 0
    out = capsys.readouterr()
    assert out.err == "" and out.out.startswith("success")


def test_vision_train_bar_on_a_terminal_only(tmp_path: object, monkeypatch: pytest.MonkeyPatch,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["vision", "train", "--per-class", "15", "--test-boards", "1", "-o",
            f"{tmp_path}/m.npz"]
    assert main(argv) == 0
    assert capsys.readouterr().err == ""  # piped: nothing
    tty = terminal(monkeypatch)
    assert main(argv) == 0
    err = tty.take()
    assert "epoch 60, loss" in err and "\x1b[" in err
    assert main([*argv, "--quiet"]) == 0
    assert tty.take() == ""
