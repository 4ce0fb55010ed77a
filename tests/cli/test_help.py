"""Every ``--help`` helps: each argument of each subcommand is explained, and each option with
a default says what it is."""

from __future__ import annotations

import argparse
from collections.abc import Iterator

import pytest

from vgp.cli import build_parser
from vgp.cli.common import Parser


def _parsers(p: argparse.ArgumentParser) -> Iterator[argparse.ArgumentParser]:
    yield p
    for action in p._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in dict.fromkeys(action.choices.values()):  # aliases: once
                yield from _parsers(sub)


PARSERS = list(_parsers(build_parser()))
SILENT = (argparse._HelpAction, argparse._VersionAction, argparse._SubParsersAction)


def _arguments(p: argparse.ArgumentParser) -> list[argparse.Action]:
    return [a for a in p._actions if not isinstance(a, SILENT)]


@pytest.mark.parametrize("parser", PARSERS, ids=lambda p: p.prog)
def test_every_argument_has_help(parser: argparse.ArgumentParser) -> None:
    bare = [a.dest for a in _arguments(parser) if not (a.help or "").strip()]
    assert not bare, f"{parser.prog}: no help for {bare}"


@pytest.mark.parametrize("parser", PARSERS, ids=lambda p: p.prog)
def test_every_default_is_shown(parser: argparse.ArgumentParser) -> None:
    formatter = parser._get_formatter()
    hidden = []
    for a in _arguments(parser):
        if a.default in (None, False, argparse.SUPPRESS) or not a.option_strings:
            continue
        if "default" not in formatter._expand_help(a).lower():
            hidden.append(a.dest)
    assert not hidden, f"{parser.prog}: defaults not shown for {hidden}"


def test_help_text_is_plain_and_shows_defaults(capsys: pytest.CaptureFixture[str]) -> None:
    for parser in PARSERS:
        assert isinstance(parser, Parser)
        text = parser.format_help()
        assert "``" not in text, parser.prog  # docstring markup is no help text
    generate = next(p for p in PARSERS if p.prog.endswith("generate mixed_pieces"))
    assert "(default: 4)" in generate.format_help()  # --rows
