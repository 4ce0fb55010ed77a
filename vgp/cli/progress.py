"""Progress on long jobs: a rich bar on stderr when it is a terminal, nothing extra when the
output is piped or ``--json``; ``--quiet`` silences the progress lines too."""

from __future__ import annotations

import argparse
import sys
import time
from types import TracebackType
from typing import Any


def add_quiet(p: argparse.ArgumentParser, what: str | None = None) -> None:
    p.add_argument("-q", "--quiet", action="store_true",
                   help=f"no progress on stderr: neither the bar nor {what}" if what else
                   "no progress bar on stderr")


def on_terminal(args: argparse.Namespace) -> bool:
    """Whether a live display is wanted: stderr is a terminal, no --json, no --quiet."""
    return (sys.stderr.isatty() and not getattr(args, "json", False)
            and not getattr(args, "quiet", False))


class Bar:
    """A job of ``total`` units (None: not known ahead). On a terminal, a rich bar whose
    :meth:`log` lines scroll above it; elsewhere :meth:`log` writes plain lines (none with
    ``quiet``) and there is no bar; ``enabled=False``: no bar anywhere."""

    def __init__(self, args: argparse.Namespace, total: int | None, description: str,
                 enabled: bool = True) -> None:
        self.live = enabled and on_terminal(args)
        self.quiet = bool(getattr(args, "quiet", False))
        self._progress: Any = None
        if self.live:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self._progress = Progress(
                TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                TimeElapsedColumn(), TimeRemainingColumn(), console=Console(stderr=True),
                transient=True, redirect_stdout=False, redirect_stderr=False)
            self._task = self._progress.add_task(description, total=total)

    def __enter__(self) -> Bar:
        if self._progress is not None:
            self._progress.start()
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self._progress is not None:
            self._progress.stop()

    def log(self, text: str) -> None:
        if self._progress is not None:
            self._progress.console.print(text, markup=False, highlight=False)
        elif not self.quiet:
            sys.stderr.write(text + "\n")
            sys.stderr.flush()

    def print(self, text: str) -> None:
        """A line of the job's output (a benchmark's row): on stdout, above the bar when both
        share the terminal."""
        if self._progress is not None and sys.stdout.isatty():
            self._progress.console.print(text, markup=False, highlight=False)
        else:
            sys.stdout.write(text + "\n")
            sys.stdout.flush()

    def advance(self, description: str | None = None) -> None:
        if self._progress is not None:
            kwargs = {} if description is None else {"description": description}
            self._progress.update(self._task, advance=1, **kwargs)


def video_bar(args: argparse.Namespace, frames: Any) -> Bar:
    """A bar counting the video's frames as ``frames`` (a :class:`vgp.exec.video.Frames`, or
    None: no video, no bar) writes them; how many there will be is not known ahead."""
    bar = Bar(args, None, "video", enabled=frames is not None)
    if frames is not None and bar.live:
        frames.on_frame = lambda n: bar.advance(f"video: {n / frames.fps:.1f} s written")
    return bar


class CostLines:
    """Fast Downward's style for anytime runs: one ``[t=…s] best cost …`` line on stderr per
    better plan, from the command's start."""

    def __init__(self, started: float) -> None:
        self.started = started

    def __call__(self, cost: float) -> None:
        sys.stderr.write(f"[t={time.monotonic() - self.started:.3f}s] best cost {cost:g}\n")
        sys.stderr.flush()
