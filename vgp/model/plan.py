"""Plans as data: ground actions in IPC form."""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from vgp.errors import InputError
from vgp.files import read_text


@dataclass(frozen=True, order=True)
class Action:
    """A ground action, e.g. ``(pick a c-0-1)``; names are lower-case as PDDL readers make them."""

    name: str
    args: tuple[str, ...] = ()

    def __str__(self) -> str:
        return "(" + " ".join((self.name, *self.args)) + ")"


_ACTION_RE = re.compile(r"^\s*\(\s*([^\s()]+)((?:\s+[^\s()]+)*)\s*\)\s*$")


def parse_action(text: str) -> Action:
    m = _ACTION_RE.match(text)
    if not m:
        raise ValueError(f"not an action: {text!r}")
    return Action(m.group(1).lower(), tuple(a.lower() for a in m.group(2).split()))


def format_plan(actions: Sequence[Action], cost: int | None, note: str | None = None) -> str:
    """IPC plan text (Fast Downward's writer): one action a line and a ``; cost = N`` footer,
    ``note`` in parentheses after it (as Fast Downward's ``(unit cost)``)."""
    lines = [str(a) for a in actions]
    if cost is not None:
        lines.append(f"; cost = {cost}" + (f" ({note})" if note else ""))
    return "\n".join(lines) + "\n"


def read_plan(path: str | Path) -> list[Action]:
    """Read an IPC plan file; ``;`` starts a comment."""
    p = Path(path)
    lines = read_text(p).splitlines()
    return parse_plan_lines(lines, p)


def parse_plan_lines(lines: Iterable[str], path: str | Path | None = None) -> list[Action]:
    actions: list[Action] = []
    for i, raw in enumerate(lines, start=1):
        text = raw.split(";", 1)[0].strip()
        if not text:
            continue
        try:
            actions.append(parse_action(text))
        except ValueError:
            col = len(raw) - len(raw.lstrip()) + 1
            raise InputError(f"expected '(action arg ...)', got {text!r}", path, i, col) from None
    return actions
