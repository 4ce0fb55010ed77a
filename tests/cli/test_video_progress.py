"""Progress while a video is written: a bar counting its seconds on a terminal's stderr,
nothing when piped or --json."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tests.cli.test_progress import terminal
from tests.conftest import ROOT
from vgp.cli import main

TINY = str(ROOT / "problems/mixed_pieces/tiny.yaml")
SECONDS = re.compile(r"video: (\d+\.\d) s written")


def test_execute_video_bar_on_a_terminal_only(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["execute", TINY, "--video", str(tmp_path / "v.mp4"), "--frame-size", "96x64",
            "--fps", "4"]
    assert main(argv) == 0
    piped = capsys.readouterr().err
    assert "video:" not in piped and "\x1b[" not in piped
    tty = terminal(monkeypatch)
    assert main(argv) == 0
    err = tty.take()
    seconds = [float(s) for s in SECONDS.findall(err)]
    assert seconds and "\x1b[" in err, err  # rich's bar, redrawn as frames are written
    assert seconds == sorted(seconds)
    out = capsys.readouterr().out
    frames = int(re.search(r"(\d+) frames", out).group(1))  # type: ignore[union-attr]
    assert seconds[-1] <= frames / 4
    assert main([*argv, "--json"]) == 0
    assert "video:" not in tty.take()
