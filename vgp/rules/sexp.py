"""S-expressions with positions: the rule files' surface syntax (PDDL style).

A tiny reader rather than a parser library: atoms, strings, lists and ``;`` comments. Every
node keeps its 1-based line and column so that every later check can point at the spot.
Names are lower-cased, as the PDDL reader does, so rules and domains agree on spelling.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from vgp.errors import InputError
from vgp.files import read_text

# Nested lists a rule file may hold: the rule compiler recurses once per level (500 overflow
# Python's stack), and the shipped rule files nest at most 9 deep.
MAX_DEPTH = 100


@dataclass(frozen=True)
class Pos:
    line: int
    col: int


@dataclass(frozen=True)
class Sym:
    """A symbol: a name, a ``?variable``, a ``:keyword`` or an operator like ``<=``."""

    text: str
    pos: Pos


@dataclass(frozen=True)
class Num:
    value: float
    pos: Pos


@dataclass(frozen=True)
class Str:
    value: str
    pos: Pos


@dataclass(frozen=True)
class SList:
    items: tuple[Node, ...]
    pos: Pos

    def head(self) -> str | None:
        """The leading symbol, if any: what the list is."""
        if self.items and isinstance(self.items[0], Sym):
            return self.items[0].text
        return None


Node = Sym | Num | Str | SList


def describe(node: Node) -> str:
    """A short rendering of ``node`` for messages."""
    if isinstance(node, Sym):
        return node.text
    if isinstance(node, Num):
        return f"{node.value:g}"
    if isinstance(node, Str):
        return repr(node.value)
    inner = " ".join(describe(n) for n in node.items)
    return f"({inner})" if len(inner) < 60 else f"({inner[:57]}...)"


def _number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def read(text: str, path: str | Path | None = None) -> list[Node]:
    """Every top-level expression of ``text``; ``InputError`` with the position on bad syntax."""
    out: list[Node] = []
    stack: list[tuple[Pos, list[Node]]] = []
    i, n = 0, len(text)
    line, col = 1, 1

    def emit(node: Node) -> None:
        (stack[-1][1] if stack else out).append(node)

    while i < n:
        ch = text[i]
        if ch == "\n":
            i, line, col = i + 1, line + 1, 1
            continue
        if ch in " \t\r\f":
            i, col = i + 1, col + 1
            continue
        if ch == ";":
            while i < n and text[i] != "\n":
                i += 1
            continue
        pos = Pos(line, col)
        if ch == "(":
            if len(stack) >= MAX_DEPTH:
                raise InputError(f"parentheses nested deeper than {MAX_DEPTH} levels", path,
                                 line, col)
            stack.append((pos, []))
            i, col = i + 1, col + 1
            continue
        if ch == ")":
            if not stack:
                raise InputError("unexpected ')' with no '(' open", path, line, col)
            start, items = stack.pop()
            emit(SList(tuple(items), start))
            i, col = i + 1, col + 1
            continue
        if ch == '"':
            j = i + 1
            buf: list[str] = []
            while j < n and text[j] != '"':
                if text[j] == "\n":
                    raise InputError("unterminated string", path, pos.line, pos.col)
                buf.append(text[j])
                j += 1
            if j >= n:
                raise InputError("unterminated string", path, pos.line, pos.col)
            emit(Str("".join(buf), pos))
            col += j + 1 - i
            i = j + 1
            continue
        j = i
        while j < n and text[j] not in ' \t\r\f\n();"':
            j += 1
        token = text[i:j]
        value = _number(token)
        emit(Num(value, pos) if value is not None and token[0] in "+-.0123456789"
             else Sym(token.lower(), pos))
        col += j - i
        i = j
    if stack:
        start = stack[-1][0]
        raise InputError("'(' is never closed", path, start.line, start.col)
    return out


def read_file(path: str | Path) -> list[Node]:
    p = Path(path)
    return read(read_text(p), p)
