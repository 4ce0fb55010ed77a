"""The exception hierarchy: one root, subclasses that carry their data."""

from __future__ import annotations

import unicodedata
from pathlib import Path


def one_line(text: str) -> str:
    """``text`` with every line break and control character escaped (``\\x0c``), so that a
    message quoting the user's bytes stays the one line a message must be."""
    return "".join(
        c if c == "\t" or unicodedata.category(c) not in ("Cc", "Zl", "Zp")
        else ascii(c)[1:-1]
        for c in text
    )


class VgpError(Exception):
    """Root of every error vgp raises on purpose."""


class InputError(VgpError):
    """Bad user input: a file that cannot be read, parsed or understood.

    Rendered as ``file:line:col: message`` (line and column when known, 1-based).
    """

    def __init__(
        self,
        message: str,
        path: str | Path | None = None,
        line: int | None = None,
        col: int | None = None,
    ) -> None:
        self.message = message
        self.path = str(path) if path is not None else None
        self.line = line
        self.col = col
        super().__init__(self.location_message())

    def location_message(self) -> str:
        parts = [p for p in (self.path, self.line, self.col) if p is not None]
        prefix = ":".join(str(p) for p in parts)
        return one_line(f"{prefix}: {self.message}" if prefix else self.message)


class PlanningError(VgpError):
    """The planner was asked something it cannot do (unsupported PDDL feature, ...)."""

