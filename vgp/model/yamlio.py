"""YAML loading that keeps line and column numbers, so errors can point at the spot."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from vgp.errors import InputError
from vgp.files import read_text


@dataclass(frozen=True)
class Located:
    """A top-level YAML value with the 1-based position of the value in its file."""

    value: Any
    line: int
    col: int


class YamlDoc:
    """A YAML mapping read from a file, with a located error for any of its keys."""

    def __init__(self, path: Path, data: dict[str, Any], marks: dict[str, tuple[int, int]],
                 node: yaml.MappingNode | None = None) -> None:
        self.path = path
        self.data = data
        self._marks = marks
        self.node = node  # the composed document: positions of nested items, no second read

    def __contains__(self, key: str) -> bool:
        return key in self.data

    def get(self, key: str, default: Any = None) -> Any:
        return self.data.get(key, default)

    def position(self, key: str) -> tuple[int, int]:
        return self._marks.get(key, (1, 1))

    def error(self, key: str | None, message: str, line_offset: int = 0) -> InputError:
        """An error at ``key``'s value; ``line_offset`` counts lines into a block scalar."""
        if key is None or key not in self._marks:
            return InputError(message, self.path, 1, 1)
        line, col = self._marks[key]
        if line_offset:
            # A block scalar (``|``) starts on the line after its indicator.
            return InputError(message, self.path, line + line_offset, None)
        return InputError(message, self.path, line, col)

    def positive_number(self, key: str, maximum: float, unit: str,
                        default: float | None = None) -> float:
        """``key``'s value as a finite number in (0, maximum]; ``default`` when absent, or
        required when ``default`` is None. NaN and infinities (``.nan``, ``.inf``) are refused:
        they pass a ``> 0`` test and break the integer costs later."""
        value = self.require(key) if default is None else self.get(key, default)
        if (isinstance(value, bool) or not isinstance(value, int | float)
                or not math.isfinite(value) or not 0 < value <= maximum):
            raise self.error(key, f"'{key}' must be a positive number of {unit}, at most "
                             f"{maximum:g}, not {value!r}")
        return float(value)

    def require(self, key: str) -> Any:
        if key not in self.data:
            raise InputError(f"missing key '{key}'", self.path, 1, 1)
        return self.data[key]


# [m] the widest cell a scenario may have: far beyond any arm's reach, and it keeps the
# integer travel costs (mm) of any board that fits in memory well inside exact float range.
MAX_CELL_SIZE = 100.0

MAX_YAML_DEPTH = 64  # nested collections; the shipped scenarios nest 3 deep


if yaml.__with_libyaml__:
    from yaml._yaml import CParser
    from yaml.composer import Composer
    from yaml.constructor import SafeConstructor
    from yaml.resolver import Resolver

    class _Base(Composer, CParser, SafeConstructor, Resolver):
        """libyaml's parser (C: a 200x200 board's block scalars in 5 ms, not 0.3-0.6 s in
        PyYAML's Python scanner) under PyYAML's Python composer, so that the nesting limit
        below is checked as each node is entered."""

        def __init__(self, stream: str) -> None:
            CParser.__init__(self, stream)
            SafeConstructor.__init__(self)
            Resolver.__init__(self)
            Composer.__init__(self)
else:  # a PyYAML built without libyaml
    _Base = yaml.SafeLoader  # type: ignore[misc,assignment]


class _Loader(_Base):
    """PyYAML's safe loader with a nesting limit checked as each node is entered, before the
    composer recurses (500 nested lists overflow Python's stack)."""

    depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        self.depth += 1
        if self.depth > MAX_YAML_DEPTH:
            event: Any = self.peek_event()
            mark = event.start_mark
            raise yaml.MarkedYAMLError(problem=f"nested deeper than {MAX_YAML_DEPTH} levels",
                                       problem_mark=mark)
        try:
            return super().compose_node(parent, index)
        finally:
            self.depth -= 1


def _duplicate_keys(root: yaml.Node, loader: _Loader, path: Path) -> None:
    """Refuse a key given twice in any mapping (PyYAML keeps the last one without a word)."""
    seen_nodes: set[int] = set()
    todo = [root]
    while todo:
        node = todo.pop()
        if id(node) in seen_nodes:  # an alias: its node was checked where it was anchored
            continue
        seen_nodes.add(id(node))
        if isinstance(node, yaml.MappingNode):
            first: dict[Any, int] = {}
            for key, value in node.value:
                todo += [key, value]
                if not isinstance(key, yaml.ScalarNode) or key.tag == "tag:yaml.org,2002:merge":
                    continue
                try:
                    ident: Any = loader.construct_object(key, deep=True)
                    hash(ident)
                except (yaml.YAMLError, TypeError):
                    ident = (key.tag, key.value)
                line = key.start_mark.line + 1
                if ident in first:
                    raise InputError(f"duplicate key '{key.value}' (first on line "
                                     f"{first[ident]})", path, line, key.start_mark.column + 1)
                first[ident] = line
        elif isinstance(node, yaml.SequenceNode):
            todo += node.value


def _looks_like_pddl(text: str) -> bool:
    return re.match(r"\s*(;[^\n]*\n\s*)*\(\s*define\b", text, re.IGNORECASE) is not None


def load_yaml(path: str | Path) -> YamlDoc:
    """Read a YAML mapping, raising :class:`InputError` with a position on any problem."""
    p = Path(path)
    text = read_text(p)
    if _looks_like_pddl(text):
        raise InputError("this is a PDDL file, not a YAML scenario (PDDL is given as a domain "
                         "and a problem file together)", p, 1, 1)
    loader: _Loader | None = None
    try:
        loader = _Loader(text)  # checks every character up front
        node = loader.get_single_node()
        if node is not None:
            _duplicate_keys(node, loader, p)
        data = loader.construct_document(node) if node is not None else None
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        line = mark.line + 1 if mark else None
        col = mark.column + 1 if mark else None
        raise InputError(f"malformed YAML: {e.problem or e.context}", p, line, col) from None
    except yaml.reader.ReaderError as e:  # a character YAML does not allow, e.g. a control one
        at = text[: e.position]
        line, col = at.count("\n") + 1, e.position - (at.rfind("\n") + 1) + 1
        code = e.character if isinstance(e.character, int) else ord(e.character)
        raise InputError(f"malformed YAML: character {code:#06x} is not allowed", p, line,
                         col) from None
    except yaml.YAMLError as e:
        raise InputError(f"malformed YAML: {' '.join(str(e).split())}", p) from None
    finally:
        if loader is not None:
            loader.dispose()
    if not isinstance(data, dict) or not isinstance(node, yaml.MappingNode):
        raise InputError("expected a YAML mapping at the top level", p, 1, 1)
    marks: dict[str, tuple[int, int]] = {}
    for key_node, value_node in node.value:
        mark = value_node.start_mark
        marks[str(key_node.value)] = (mark.line + 1, mark.column + 1)
    return YamlDoc(p, data, marks, node)
