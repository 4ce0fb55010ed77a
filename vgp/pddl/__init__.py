"""Reading PDDL: vgp's own reader of the subset it plans (:mod:`vgp.pddl.reader`, the default)
and unified-planning's (for Fast Downward, the UP engine and ``--validate up``), with every
error one ``file:line:col: message``."""

from __future__ import annotations

import re
import warnings
from functools import cache
from pathlib import Path
from typing import Any

from vgp.errors import InputError
from vgp.files import read_text

_POS_RES = [
    re.compile(r"\(line:\s*(\d+),\s*col:\s*(\d+)\)"),
    re.compile(r"line:\s*(\d+),\s*col:?\s*(\d+)"),
]


def quiet_up() -> Any:
    """Import unified-planning's shortcuts with its banner and warnings off."""
    warnings.filterwarnings("ignore", module="unified_planning")
    import unified_planning.shortcuts as shortcuts

    shortcuts.get_environment().credits_stream = None
    shortcuts.get_environment().error_used_name = False
    return shortcuts


def _clean(message: str) -> str:
    text = message.replace("\n", " ")
    text = re.sub(r"\.?\s*From\s+line:?\s*\d+.*$", "", text)  # the span; the location says it
    for rx in _POS_RES:
        text = rx.sub("", text)
    text = re.sub(r"\s*\(at char \d+\),?", "", text)
    text = re.sub(r"\s*(Error from|found at)\s+(to\s+line:?\s*\d+,?\s*col:?\s*\d+\.?)?", " ", text)
    text = re.sub(r"\s+to\s*$", "", text.strip())
    text = re.sub(r"UP\w*Error\((['\"])(.*)\1\)", r"\2", text).strip(" .,")
    for rx, template in _REWRITES:
        m = rx.search(text)
        if m:
            return template.format(*m.groups())
    return text or "invalid PDDL"


_REWRITES = [
    (re.compile(r"Not able to handle: (\(([^\s()]+).*\))"),
     "undeclared predicate or function '{1}' in {0}"),
    (re.compile(r"fluent: (\S+) has arity (\d+) but (\d+) parameters"),
     "wrong number of arguments: '{0}' takes {1}, got {2}"),
    (re.compile(r"Undefined parameter's type: ([^\s.]+)"), "undeclared type '{0}'"),
    (re.compile(r"Found invalid expression: (.*)"), "'{0}' is not valid here"),
    (re.compile(r"The expression '(.*)' is not well-formed"),
     "an argument's type does not fit in '{0}'"),
]

# Failures of the reader's own code on input it did not expect: their text is about its
# internals ('str' object has no attribute 'value'), so the user gets ours instead.
_INTERNAL = (AttributeError, TypeError, KeyError, IndexError, AssertionError, RecursionError)


def located(path: Path, exc: BaseException) -> InputError:
    if isinstance(exc, KeyError) and exc.args and isinstance(exc.args[0], str):
        return InputError(f"undeclared name '{exc.args[0]}'", path)
    if isinstance(exc, RecursionError):  # nesting is bounded before: what is left are cycles
        return InputError("the types form a cycle (a type is its own ancestor)", path)
    if isinstance(exc, _INTERNAL):
        return InputError("invalid PDDL that the reader cannot locate: check the names, "
                          "types, arguments and the :metric's expression", path)
    message = str(exc)
    for rx in _POS_RES:
        m = rx.search(message)
        if m:
            return InputError(_clean(message), path, int(m.group(1)), int(m.group(2)))
    return InputError(_clean(message), path)


MAX_PDDL_DEPTH = 32  # nested parentheses; unified-planning's reader overflows Python's stack near
# 45, and no domain or problem vgp ships or writes goes past 5

_HEADER_RE = re.compile(r"\(\s*define\s*\(\s*(domain|problem)\s+([^\s()]+)", re.IGNORECASE)
_FOR_DOMAIN_RE = re.compile(r"\(\s*:domain\s+([^\s()]+)", re.IGNORECASE)


def _position(text: str, index: int) -> tuple[int, int]:
    line = text.count("\n", 0, index) + 1
    return line, index - (text.rfind("\n", 0, index) + 1) + 1


def _code(text: str) -> str:
    """``text`` with its ``;`` comments blanked (same length, so indices still locate)."""
    return re.sub(r";[^\n]*", lambda m: " " * len(m[0]), text)


def check_nesting(text: str, path: Path, limit: int = MAX_PDDL_DEPTH) -> None:
    """Refuse PDDL nested deeper than ``limit`` before the reader recurses into it."""
    depth = 0
    for m in re.finditer(r"[()]", _code(text)):
        depth += 1 if m[0] == "(" else -1
        if depth > limit:
            raise InputError(f"parentheses nested deeper than {limit} levels", path,
                             *_position(text, m.start()))


MAX_PDDL_NUMBER = 1e15  # beyond, a cost or value loses precision as a float; IPC's are small
_NUMBER_RE = re.compile(r"(?<![\w.-])[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?(?![\w.])")


def check_numbers(text: str, path: Path) -> None:
    """Refuse a number too large to compute with (10^400 overflows a float) where it stands."""
    for m in _NUMBER_RE.finditer(_code(text)):
        if abs(float(m[0])) > MAX_PDDL_NUMBER:
            raise InputError(f"the number {m[0][:20]}{'...' if len(m[0]) > 20 else ''} is too "
                             f"large: vgp reads numbers up to {MAX_PDDL_NUMBER:.0e} in magnitude",
                             path, *_position(text, m.start()))


def _header(text: str, path: Path, want: str) -> str:
    """The name a ``(define (domain|problem NAME)`` declares; a file of the other kind is
    refused with a hint, since a swapped pair is the common mistake."""
    code = _code(text)
    m = _HEADER_RE.search(code)
    if m is None:
        raise InputError(f"not a PDDL {want}: expected '(define ({want} NAME) ...)'", path, 1, 1)
    if m[1].lower() != want:
        hint = ("give the domain file first, then the problem file" if want == "domain"
                else "give the problem file after the domain file")
        raise InputError(f"this is a PDDL {m[1].lower()}, not a {want}: {hint}", path,
                         *_position(text, m.start()))
    return m[2].lower()


def read_pddl(path: Path, want: str) -> tuple[str, str]:
    """The checked text of a PDDL file and the name it declares."""
    text = read_text(path)
    name = _header(text, path, want)
    check_nesting(text, path)
    check_numbers(text, path)
    return text, name


@cache
def _parse_domain_cached(path: str, text: str) -> Any:
    quiet_up()
    from unified_planning.io import PDDLReader

    try:
        return PDDLReader().parse_problem_string(text)
    except Exception as e:  # the reader raises many unrelated types; all are bad input
        raise located(Path(path), e) from None


def parse_domain(path: str | Path) -> Any:
    """The domain as a unified-planning problem without objects (cached per file content)."""
    p = Path(path)
    text, _ = read_pddl(p, "domain")
    return _parse_domain_cached(str(p), text)


def parse_problem(domain: str | Path, problem: str | Path) -> Any:
    """Parse a domain and problem pair; an error names the file it is in."""
    d, p = Path(domain), Path(problem)
    domain_text, domain_name = read_pddl(d, "domain")
    problem_text, _ = read_pddl(p, "problem")
    return parse_problem_text(d, domain_text, domain_name, problem_text, p)


def parse_problem_text(domain: Path, domain_text: str, domain_name: str, problem_text: str,
                       problem: Path) -> Any:
    """Parse a problem's text against a domain already read; errors are located in ``problem``."""
    _parse_domain_cached(str(domain), domain_text)  # domain errors are reported against it
    check_domain_name(domain, domain_name, problem_text, problem)
    from unified_planning.io import PDDLReader

    try:
        return PDDLReader().parse_problem_string(domain_text, problem_text)
    except Exception as e:
        raise located(problem, e) from None


def check_domain_name(domain: Path, domain_name: str, problem_text: str, problem: Path) -> None:
    """Refuse a problem whose ``(:domain NAME)`` is not the domain's name."""
    m = _FOR_DOMAIN_RE.search(_code(problem_text))
    if m is not None and m[1].lower() != domain_name:
        raise InputError(f"the problem is for domain '{m[1].lower()}', but {domain} defines "
                         f"'{domain_name}'", problem, *_position(problem_text, m.start(1)))
